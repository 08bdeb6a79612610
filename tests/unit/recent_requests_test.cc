// RecentRequests: the outcome list of ControllerStatus.recent_request_*: most recently updated
// first, an update moves a listed request to the front, a new one evicts the least recently
// updated, and unknown ids (and id 0) are not listed.
#include "services/controller/recent_requests.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace quad::controller {
namespace {

constexpr auto kPending = static_cast<uint32_t>(contract::RequestResult::kPending);
constexpr auto kApplied = static_cast<uint32_t>(contract::RequestResult::kApplied);
constexpr auto kSuperseded = static_cast<uint32_t>(contract::RequestResult::kSuperseded);

TEST(RecentRequests, NewestFirstAndAnUpdateMovesARequestToTheFront) {
  RecentRequests r;
  EXPECT_EQ(r.resultOf(7), 0u);
  EXPECT_EQ(r.resultOf(0, 99), 99u);  // id 0 names no request, though unused entries hold it
  r.record(7, kPending);
  r.record(8, kPending);
  EXPECT_EQ(r.entries()[0].id, 8u);
  EXPECT_EQ(r.entries()[1].id, 7u);
  r.record(7, kSuperseded);  // 7 is updated and moves to the front
  EXPECT_EQ(r.entries()[0].id, 7u);
  EXPECT_EQ(r.entries()[0].result, kSuperseded);
  EXPECT_EQ(r.entries()[1].id, 8u);
  EXPECT_EQ(r.entries()[2].id, 0u);
  r.record(8, kApplied);
  EXPECT_EQ(r.resultOf(8), kApplied);
  EXPECT_EQ(r.resultOf(7), kSuperseded);
}

TEST(RecentRequests, ANewRequestEvictsTheLeastRecentlyUpdatedWhenFull) {
  RecentRequests r;
  for (uint64_t id = 1; id <= kRecentRequests; ++id) r.record(id, kPending);
  r.record(1, kApplied);  // 1 is now the most recent; 2 the least recent
  r.record(100, kPending);
  EXPECT_EQ(r.resultOf(2), 0u) << "evicted";
  EXPECT_EQ(r.resultOf(1), kApplied);
  EXPECT_EQ(r.resultOf(100), kPending);
  EXPECT_EQ(r.entries()[0].id, 100u);
  EXPECT_EQ(r.entries()[1].id, 1u);
  for (uint64_t id = 3; id <= kRecentRequests; ++id) EXPECT_EQ(r.resultOf(id), kPending) << id;
}

}  // namespace
}  // namespace quad::controller
