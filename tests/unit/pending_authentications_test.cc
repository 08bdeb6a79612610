// The participants a secure node discovered and has not seen authenticate:
// services/dds/pending_authentications.h (pure logic, bounded).

#include "services/dds/pending_authentications.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <thread>
#include <vector>

namespace {

using quad::services::PendingAuthentications;
using quad::services::WriterId;

WriterId participant(uint32_t n) {
  WriterId id{};
  id[0] = 0x01;
  id[1] = 0x0f;
  id[8] = static_cast<uint8_t>(n & 0xff);
  id[9] = static_cast<uint8_t>((n >> 8) & 0xff);
  id[15] = 0xc1;  // the participant entity id
  return id;
}

TEST(PendingAuthenticationsTest, OnlyAParticipantStillPendingLeftUnauthenticated) {
  PendingAuthentications p;
  p.discovered(participant(1));
  p.discovered(participant(2));
  p.discovered(participant(3));
  p.ended(participant(2));  // authorized
  EXPECT_TRUE(p.left(participant(1)));
  EXPECT_FALSE(p.left(participant(2)));
  EXPECT_FALSE(p.left(participant(4)));  // never discovered
  EXPECT_EQ(p.pending(), 1u);
  EXPECT_FALSE(p.left(participant(1)));  // told once, however often it is removed
}

TEST(PendingAuthenticationsTest, RediscoveryDoesNotCountTwice) {
  PendingAuthentications p;
  p.discovered(participant(7));
  p.discovered(participant(7));
  EXPECT_EQ(p.pending(), 1u);
  EXPECT_TRUE(p.left(participant(7)));
  EXPECT_FALSE(p.left(participant(7)));
}

TEST(PendingAuthenticationsTest, StaysBoundedAndCountsWhatItDidNotTrack) {
  PendingAuthentications p(3);
  for (uint32_t n = 0; n < 10; ++n) p.discovered(participant(n));
  EXPECT_EQ(p.pending(), 3u);
  EXPECT_EQ(p.untracked(), 7u);
  EXPECT_FALSE(p.left(participant(9)));  // not tracked: not counted as left
  p.ended(participant(0));               // a slot frees up
  p.discovered(participant(9));
  EXPECT_EQ(p.pending(), 3u);
  EXPECT_TRUE(p.left(participant(9)));
}

TEST(PendingAuthenticationsTest, ZeroCapacityIsRefused) {
  EXPECT_THROW(PendingAuthentications(0), std::invalid_argument);
}

TEST(PendingAuthenticationsTest, ThreadsOfDiscoveryAndRemovalAgree) {
  PendingAuthentications p(100000);
  constexpr uint32_t kPerThread = 2000;
  std::vector<std::thread> threads;
  std::vector<int> left(4, 0);
  for (uint32_t t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (uint32_t i = 0; i < kPerThread; ++i) {
        const WriterId id = participant(t * kPerThread + i);
        p.discovered(id);
        if (i % 2 == 0) p.ended(id);
        if (p.left(id)) ++left[t];
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int n : left) EXPECT_EQ(n, static_cast<int>(kPerThread / 2));
  EXPECT_EQ(p.pending(), 0u);
}

}  // namespace
