// The token bucket and the log rate limiter of services/runtime/rate_limit.h.

#include "services/runtime/rate_limit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace quad::services {
namespace {

constexpr int64_t kSecond = 1'000'000'000;

TEST(TokenBucket, StartsFullAndRefusesBeyondTheBurst) {
  TokenBucket bucket(5.0, 20);
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(bucket.take(1000)) << "token " << i;
  EXPECT_FALSE(bucket.take(1000));
  EXPECT_FALSE(bucket.take(1000 + kSecond / 10));  // half a token gained
}

TEST(TokenBucket, GainsTheRateAndNeverMoreThanTheBurst) {
  TokenBucket bucket(5.0, 3);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(bucket.take(0));
  ASSERT_FALSE(bucket.take(0));
  // 1 s later: 5 tokens gained, 3 kept.
  int taken = 0;
  while (bucket.take(kSecond)) ++taken;
  EXPECT_EQ(taken, 3);
  // Over a long span the average is the rate: 100 s of one attempt per ms gives 500 (+- 1).
  TokenBucket steady(5.0, 1);
  int admitted = 0;
  for (int64_t t = 0; t < 100 * kSecond; t += kSecond / 1000) admitted += steady.take(t) ? 1 : 0;
  EXPECT_GE(admitted, 500);
  EXPECT_LE(admitted, 501);
}

TEST(TokenBucket, ATimeGoingBackAddsNothing) {
  TokenBucket bucket(1.0, 1);
  ASSERT_TRUE(bucket.take(10 * kSecond));
  EXPECT_FALSE(bucket.take(0));
  EXPECT_FALSE(bucket.take(10 * kSecond + kSecond / 2));
  EXPECT_TRUE(bucket.take(11 * kSecond));
}

TEST(TokenBucket, RefusesAnInvalidRateOrBurst) {
  EXPECT_THROW(TokenBucket(0.0, 1), std::invalid_argument);
  EXPECT_THROW(TokenBucket(-1.0, 1), std::invalid_argument);
  EXPECT_THROW(TokenBucket(std::nan(""), 1), std::invalid_argument);
  EXPECT_THROW(TokenBucket(1.0, 0), std::invalid_argument);
}

TEST(RateLimiter, AllowsOneAPeriodAndCountsTheRest) {
  RateLimiter limiter(kSecond);
  uint64_t suppressed = 99;
  ASSERT_TRUE(limiter.allow(0, &suppressed));
  EXPECT_EQ(suppressed, 0u);
  EXPECT_FALSE(limiter.allow(1, &suppressed));
  EXPECT_FALSE(limiter.allow(kSecond - 1, &suppressed));
  ASSERT_TRUE(limiter.allow(kSecond, &suppressed));
  EXPECT_EQ(suppressed, 2u);
}

}  // namespace
}  // namespace quad::services
