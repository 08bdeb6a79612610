// The admission limit on discovered participants (services/dds/participant_admission.h), and
// that its code defaults are system.proto's.

#include "services/dds/participant_admission.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>

#include "common/config/system_config.h"
#include "services/dds/dds_node.h"

namespace quad::services {
namespace {

using Decision = AdmissionLimit::Decision;
constexpr int64_t kSecond = 1'000'000'000;

AdmissionLimit::Prefix prefix(uint32_t n) {
  AdmissionLimit::Prefix p{};
  for (int i = 0; i < 4; ++i) p[static_cast<std::size_t>(i)] = static_cast<uint8_t>(n >> (8 * i));
  return p;
}

ParticipantAdmission admission(double per_s, uint32_t burst) {
  ParticipantAdmission a;
  a.new_participants_per_s = per_s;
  a.new_participant_burst = burst;
  return a;
}

TEST(AdmissionLimit, AdmitsTheBurstThenTheRateAndRefusesTheRest) {
  AdmissionLimit limit(admission(5.0, 3));
  for (uint32_t i = 0; i < 3; ++i) EXPECT_EQ(limit.discovered(prefix(i), 0), Decision::kAdmitted);
  EXPECT_EQ(limit.discovered(prefix(3), 0), Decision::kRefused);
  EXPECT_EQ(limit.remembered(), 1u);
  // A flood of 25 newcomers a second for 10 s: 5 a second admitted (+- 1), the others refused.
  int admitted = 0;
  for (uint32_t i = 0; i < 250; ++i) {
    const int64_t t = kSecond + static_cast<int64_t>(i) * (kSecond / 25);
    if (limit.discovered(prefix(100 + i), t) == Decision::kAdmitted) ++admitted;
  }
  EXPECT_GE(admitted, 49);
  EXPECT_LE(admitted, 54);
}

TEST(AdmissionLimit, ARefusedParticipantThatComesBackIsAdmittedDuringAFlood) {
  AdmissionLimit limit(admission(0.1, 1));  // no token gained within the 2 s below
  ASSERT_EQ(limit.discovered(prefix(1), 0), Decision::kAdmitted);
  const AdmissionLimit::Prefix honest = prefix(2);
  ASSERT_EQ(limit.discovered(honest, 1), Decision::kRefused);
  // Short-lived flood participants keep the newcomers' bucket empty...
  for (uint32_t i = 0; i < 100; ++i) {
    limit.discovered(prefix(1000 + i), 2 + static_cast<int64_t>(i) * (kSecond / 50));
  }
  EXPECT_EQ(limit.discovered(prefix(5000), 2 * kSecond), Decision::kRefused);
  // ...and the honest one, back after its hold, takes the second bucket's token.
  EXPECT_EQ(limit.discovered(honest, 2 * kSecond + 1), Decision::kAdmittedReturning);
  // Forgotten once admitted: it is a newcomer again if it is discovered again.
  EXPECT_EQ(limit.discovered(honest, 2 * kSecond + 2), Decision::kRefused);
}

TEST(AdmissionLimit, ReturningParticipantsBeyondTheSecondBucketAreRefusedAgain) {
  AdmissionLimit limit(admission(0.1, 1));
  ASSERT_EQ(limit.discovered(prefix(0), 0), Decision::kAdmitted);
  for (uint32_t i = 1; i <= 3; ++i) ASSERT_EQ(limit.discovered(prefix(i), 0), Decision::kRefused);
  EXPECT_EQ(limit.discovered(prefix(1), kSecond), Decision::kAdmittedReturning);
  EXPECT_EQ(limit.discovered(prefix(2), kSecond), Decision::kRefused);
  EXPECT_EQ(limit.discovered(prefix(3), kSecond), Decision::kRefused);
  EXPECT_EQ(limit.remembered(), 2u);
  // 10 s later the second bucket has a token again.
  EXPECT_EQ(limit.discovered(prefix(2), 11 * kSecond), Decision::kAdmittedReturning);
}

TEST(AdmissionLimit, RemembersAtMostItsCapacityForgettingTheOldestRefusal) {
  AdmissionLimit limit(admission(0.1, 1), 3);
  ASSERT_EQ(limit.discovered(prefix(0), 0), Decision::kAdmitted);
  for (uint32_t i = 1; i <= 5; ++i) {
    ASSERT_EQ(limit.discovered(prefix(i), static_cast<int64_t>(i)), Decision::kRefused);
  }
  EXPECT_EQ(limit.remembered(), 3u);
  // 1 and 2 were forgotten: back, they are newcomers (and the newcomers' bucket is empty).
  EXPECT_EQ(limit.discovered(prefix(1), 10), Decision::kRefused);
  EXPECT_EQ(limit.remembered(), 3u);
  EXPECT_EQ(limit.discovered(prefix(5), 11), Decision::kAdmittedReturning);
}

TEST(AdmissionLimit, RefusesAnAdmissionOutsideItsRanges) {
  EXPECT_THROW(AdmissionLimit(admission(0.0, 1)), std::invalid_argument);
  EXPECT_THROW(AdmissionLimit(admission(10001.0, 1)), std::invalid_argument);
  EXPECT_THROW(AdmissionLimit(admission(1.0, 0)), std::invalid_argument);
  EXPECT_THROW(AdmissionLimit(admission(1.0, 1001)), std::invalid_argument);
  ParticipantAdmission short_hold;
  short_hold.rate_limited_hold_s = 0.1;
  EXPECT_THROW(AdmissionLimit{short_hold}, std::invalid_argument);
  EXPECT_THROW(AdmissionLimit(ParticipantAdmission{}, 0), std::invalid_argument);
}

TEST(ParticipantAdmission, TheCodeDefaultsAreTheConfigDefaults) {
  const ParticipantAdmission code;
  const ParticipantAdmission config = admissionOf(config::defaultSystemConfig().discovery);
  EXPECT_EQ(code.new_participants_per_s, config.new_participants_per_s);
  EXPECT_EQ(code.new_participant_burst, config.new_participant_burst);
  EXPECT_EQ(code.rate_limited_hold_s, config.rate_limited_hold_s);
}

TEST(ParticipantAdmission, TakesEveryFieldOfTheConfig) {
  const config::SystemConfig cfg = config::parseSystemConfig(
      "discovery { new_participants_per_s: 2.5 new_participant_burst: 7 rate_limited_hold_s: 30 }",
      "test");
  const ParticipantAdmission a = admissionOf(cfg.discovery);
  EXPECT_EQ(a.new_participants_per_s, 2.5);
  EXPECT_EQ(a.new_participant_burst, 7u);
  EXPECT_EQ(a.rate_limited_hold_s, 30.0);
}

}  // namespace
}  // namespace quad::services
