// Fast DDS's log, bounded per category and kind: services/dds/log_consumer.h.

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "services/dds/log_consumer.h"

namespace {

namespace dds = eprosima::fastdds::dds;
using quad::services::RateLimitedLogConsumer;

struct Captured {
  std::vector<std::string> messages;
};

class CapturingConsumer final : public dds::LogConsumer {
 public:
  explicit CapturingConsumer(Captured* out) : out_(out) {}
  void Consume(const dds::Log::Entry& entry) override { out_->messages.push_back(entry.message); }

 private:
  Captured* out_;
};

dds::Log::Entry entry(const char* category, dds::Log::Kind kind, const std::string& message) {
  dds::Log::Entry e;
  e.message = message;
  e.context = {"file.cpp", 1, "function", category};
  e.kind = kind;
  return e;
}

struct Fixture {
  Captured captured;
  int64_t now_ns = 0;
  RateLimitedLogConsumer consumer{std::make_unique<CapturingConsumer>(&captured), 3,
                                  1'000'000'000, [this] { return now_ns; }};
};

TEST(RateLimitedLogConsumerTest, PassesABurstPerSecondThenCountsAndTellsTheRest) {
  Fixture f;
  for (int i = 0; i < 100; ++i) {
    f.consumer.Consume(entry("RTPS_PDP", dds::Log::Kind::Warning, "full " + std::to_string(i)));
  }
  ASSERT_EQ(f.captured.messages.size(), 3u);
  EXPECT_EQ(f.captured.messages[2], "full 2");
  EXPECT_EQ(f.consumer.suppressed(), 97u);
  f.now_ns += 1'000'000'000;  // the next window
  f.consumer.Consume(entry("RTPS_PDP", dds::Log::Kind::Warning, "full again"));
  ASSERT_EQ(f.captured.messages.size(), 5u);
  EXPECT_EQ(f.captured.messages[3], "(97 more RTPS_PDP messages of this kind not logged)");
  EXPECT_EQ(f.captured.messages[4], "full again");
}

TEST(RateLimitedLogConsumerTest, EachCategoryAndKindHasItsOwnBudget) {
  Fixture f;
  for (int i = 0; i < 10; ++i) {
    f.consumer.Consume(entry("RTPS_PDP", dds::Log::Kind::Warning, "w"));
    f.consumer.Consume(entry("RTPS_PDP", dds::Log::Kind::Error, "e"));
    f.consumer.Consume(entry("SECURITY", dds::Log::Kind::Error, "s"));
  }
  EXPECT_EQ(f.captured.messages.size(), 9u);
  EXPECT_EQ(f.consumer.suppressed(), 21u);
}

TEST(RateLimitedLogConsumerTest, ManyCategoriesStayBounded) {
  Fixture f;
  std::vector<std::string> names;
  for (std::size_t i = 0; i < RateLimitedLogConsumer::kMaxKeys + 50; ++i) {
    names.push_back("CAT" + std::to_string(i));
  }
  for (int round = 0; round < 2; ++round) {
    for (const auto& n : names) f.consumer.Consume(entry(n.c_str(), dds::Log::Kind::Error, n));
  }
  // Each of the first kMaxKeys categories passes 2 (within its burst of 3); the other 50
  // categories share one budget of 3.
  EXPECT_EQ(f.captured.messages.size(), 2 * RateLimitedLogConsumer::kMaxKeys + 3);
  EXPECT_EQ(f.consumer.suppressed(), 2u * 50u - 3u);
}

TEST(RateLimitedLogConsumerTest, WhatWasNotToldIsToldAtTheEnd) {
  Captured captured;
  {
    RateLimitedLogConsumer consumer(std::make_unique<CapturingConsumer>(&captured), 1,
                                    1'000'000'000, [] { return int64_t{0}; });
    for (int i = 0; i < 4; ++i) consumer.Consume(entry("XMLPARSER", dds::Log::Kind::Error, "e"));
    consumer.Consume(entry("RTPS_PDP", dds::Log::Kind::Warning, "w"));
    EXPECT_EQ(captured.messages.size(), 2u);
  }
  ASSERT_EQ(captured.messages.size(), 3u);
  EXPECT_EQ(captured.messages[2], "(3 more XMLPARSER messages of this kind not logged)");
}

TEST(RateLimitedLogConsumerTest, NullCategoryAndBadArgumentsAreHandled) {
  Fixture f;
  f.consumer.Consume(entry(nullptr, dds::Log::Kind::Info, "no category"));
  EXPECT_EQ(f.captured.messages.size(), 1u);
  Captured c;
  EXPECT_THROW(RateLimitedLogConsumer(nullptr), std::invalid_argument);
  EXPECT_THROW(RateLimitedLogConsumer(std::make_unique<CapturingConsumer>(&c), 0),
               std::invalid_argument);
  EXPECT_THROW(RateLimitedLogConsumer(std::make_unique<CapturingConsumer>(&c), 1, 0),
               std::invalid_argument);
}

}  // namespace
