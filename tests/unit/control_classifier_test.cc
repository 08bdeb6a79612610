// ControlClassifier on its own: the verdict on a control against the open cycle, the
// answered-seq window, the value checks and the counts of discarded controls.
#include "services/plant/control_classifier.h"

#include <gtest/gtest.h>

#include <limits>

#include "services/contract/codes.h"

namespace quad::plant {
namespace {

constexpr uint32_t kVehicle = 3;

ControlSample answerTo(uint64_t seq) {
  ControlSample c;
  c.vehicle_id = kVehicle;
  c.state_seq = seq;
  c.u = {4.9, 0.0, 0.0, 0.0};
  c.controller = contract::kLawClassic;
  return c;
}

TEST(ControlClassifier, FirstAnswerToTheOpenCycleIsOnTime) {
  // GIVEN a classifier while cycle 5 is open
  ControlClassifier classifier(kVehicle);
  // WHEN the first answer to state 5 arrives
  const ControlResult r = classifier.classify(answerTo(5), 5);
  // THEN it is on time, reported against cycle 5, and state 5 counts as answered
  EXPECT_EQ(r.verdict, Verdict::kOnTime);
  EXPECT_EQ(r.open_seq, 5u);
  EXPECT_TRUE(classifier.answered(5));
  EXPECT_FALSE(classifier.answered(4));
}

TEST(ControlClassifier, AnswerToAStateAlreadyAnsweredIsADuplicate) {
  // GIVEN state 2 answered on time and state 1 answered late
  ControlClassifier classifier(kVehicle);
  ASSERT_EQ(classifier.classify(answerTo(2), 2).verdict, Verdict::kOnTime);
  ASSERT_EQ(classifier.classify(answerTo(1), 3).verdict, Verdict::kLate);
  // WHEN either is answered again
  // THEN each repetition is a duplicate, whichever cycle is open by then
  EXPECT_EQ(classifier.classify(answerTo(2), 3).verdict, Verdict::kDuplicate);
  EXPECT_EQ(classifier.classify(answerTo(1), 3).verdict, Verdict::kDuplicate);
  EXPECT_EQ(classifier.classify(answerTo(2), 9).verdict, Verdict::kDuplicate);
  EXPECT_EQ(classifier.counts().duplicate, 3u);
  EXPECT_EQ(classifier.counts().late, 1u);
}

TEST(ControlClassifier, FirstAnswersToStatesSteppedPastAreLateInAnyOrder) {
  // GIVEN cycle 10 open and nothing answered
  ControlClassifier classifier(kVehicle);
  // WHEN states 8, 3 and 9 are answered, out of order
  // THEN each is late, once
  EXPECT_EQ(classifier.classify(answerTo(8), 10).verdict, Verdict::kLate);
  EXPECT_EQ(classifier.classify(answerTo(3), 10).verdict, Verdict::kLate);
  EXPECT_EQ(classifier.classify(answerTo(9), 10).verdict, Verdict::kLate);
  EXPECT_EQ(classifier.counts().late, 3u);
  // AND the open cycle can still be answered on time
  EXPECT_EQ(classifier.classify(answerTo(10), 10).verdict, Verdict::kOnTime);
}

TEST(ControlClassifier, WithAMaxAgeALateAnswerWithinItAndNewerThanTheHeldOneIsTaken) {
  // GIVEN N = 5 while cycle 10 is open and the plant holds the answer to state 4
  ControlClassifier classifier(kVehicle, 5);
  // WHEN states 6 (age 4) and 5 (age 5, the bound) are answered
  // THEN each is taken, being newer than 4
  EXPECT_EQ(classifier.classify(answerTo(6), 10, 4).verdict, Verdict::kLateTaken);
  EXPECT_EQ(classifier.classify(answerTo(5), 10, 4).verdict, Verdict::kLateTaken);
  EXPECT_TRUE(classifier.answered(6));
  EXPECT_EQ(classifier.counts().late_taken, 2u);
  EXPECT_EQ(classifier.counts().late, 0u);
  // AND with nothing held yet (-1) a late answer within N is taken too
  ControlClassifier fresh(kVehicle, 5);
  EXPECT_EQ(fresh.classify(answerTo(7), 10, -1).verdict, Verdict::kLateTaken);
}

TEST(ControlClassifier, WithAMaxAgeALateAnswerBeyondItOrNotNewerThanTheHeldOneIsLate) {
  // GIVEN N = 5 while cycle 10 is open and the plant holds (or has taken) the answer to state 7
  ControlClassifier classifier(kVehicle, 5);
  // WHEN state 4 (age 6, beyond N), 7's seq again from another path and 6 (older than 7) come
  // THEN each is late and discarded; a repeated answer stays a duplicate
  EXPECT_EQ(classifier.classify(answerTo(4), 10, 3).verdict, Verdict::kLate);  // beyond N
  EXPECT_EQ(classifier.classify(answerTo(6), 10, 7).verdict, Verdict::kLate);  // older
  EXPECT_EQ(classifier.classify(answerTo(7), 10, 7).verdict, Verdict::kLate);  // not newer
  EXPECT_EQ(classifier.classify(answerTo(7), 10, 7).verdict, Verdict::kDuplicate);
  EXPECT_EQ(classifier.counts().late, 3u);
  EXPECT_EQ(classifier.counts().late_taken, 0u);
  EXPECT_EQ(classifier.counts().duplicate, 1u);
  // AND an on-time answer is on time whatever is held
  EXPECT_EQ(classifier.classify(answerTo(10), 10, 9).verdict, Verdict::kOnTime);
}

TEST(ControlClassifier, WithoutAMaxAgeEveryLateAnswerIsLateWhateverIsHeld) {
  // GIVEN N = 0 (the default) while cycle 10 is open, nothing held
  ControlClassifier classifier(kVehicle);
  // WHEN state 9 (age 1) is answered
  // THEN it is late, as it would be with any newest_taken
  EXPECT_EQ(classifier.classify(answerTo(9), 10, -1).verdict, Verdict::kLate);
  EXPECT_EQ(classifier.classify(answerTo(8), 10).verdict, Verdict::kLate);
  EXPECT_EQ(classifier.counts().late_taken, 0u);
}

TEST(ControlClassifier, AnswerToAStateNotYetPublishedIsRejectedAndLeavesItUnanswered) {
  // GIVEN cycle 4 open
  ControlClassifier classifier(kVehicle);
  // WHEN state 5 is answered
  const ControlResult r = classifier.classify(answerTo(5), 4);
  // THEN it is rejected as from the future, and state 5 can be answered once it is open
  EXPECT_EQ(r.verdict, Verdict::kRejectedFuture);
  EXPECT_EQ(classifier.counts().rejected, 1u);
  EXPECT_FALSE(classifier.answered(5));
  EXPECT_EQ(classifier.classify(answerTo(5), 5).verdict, Verdict::kOnTime);
}

TEST(ControlClassifier, BeyondTheWindowEveryStateUpToTheNewestAnsweredCountsAsAnswered) {
  // GIVEN state 100 answered and nothing before it
  ControlClassifier classifier(kVehicle);
  ASSERT_EQ(classifier.classify(answerTo(100), 100).verdict, Verdict::kOnTime);
  // WHEN older states are answered for the first time
  // THEN one inside the window is late; one further back than kAnsweredWindow is a duplicate
  EXPECT_EQ(classifier.classify(answerTo(100 - (kAnsweredWindow - 1)), 101).verdict,
            Verdict::kLate);
  EXPECT_EQ(classifier.classify(answerTo(100 - kAnsweredWindow), 101).verdict, Verdict::kDuplicate);
}

TEST(ControlClassifier, AJumpLongerThanTheWindowForgetsTheOldBits) {
  // GIVEN state 0 answered, then state 200 (the window moved past every old bit)
  ControlClassifier classifier(kVehicle);
  ASSERT_EQ(classifier.classify(answerTo(0), 0).verdict, Verdict::kOnTime);
  ASSERT_EQ(classifier.classify(answerTo(200), 200).verdict, Verdict::kOnTime);
  // THEN states inside the new window are unanswered except 200, and 0 still counts answered
  EXPECT_FALSE(classifier.answered(199));
  EXPECT_FALSE(classifier.answered(200 - kAnsweredWindow + 1));
  EXPECT_TRUE(classifier.answered(200));
  EXPECT_TRUE(classifier.answered(0));
}

TEST(ControlClassifier, ControlForAnotherVehicleIsIgnoredWhateverItAnswers) {
  // GIVEN a classifier for vehicle 3
  ControlClassifier classifier(kVehicle);
  // WHEN vehicle 4's controls arrive, one of them with a bad value
  ControlSample other = answerTo(0);
  other.vehicle_id = kVehicle + 1;
  ControlSample broken = other;
  broken.u[0] = std::numeric_limits<double>::infinity();
  // THEN both are for another vehicle and state 0 stays unanswered
  EXPECT_EQ(classifier.classify(other, 0).verdict, Verdict::kWrongVehicle);
  EXPECT_EQ(classifier.classify(broken, 0).verdict, Verdict::kWrongVehicle);
  EXPECT_EQ(classifier.counts().wrong_vehicle, 2u);
  EXPECT_EQ(classifier.counts().rejected, 0u);
  EXPECT_FALSE(classifier.answered(0));
}

TEST(ControlClassifier, ControlWithABadValueIsRejectedAndDoesNotAnswerItsState) {
  // GIVEN cycle 0 open
  ControlClassifier classifier(kVehicle);
  // WHEN a control for it names no law
  ControlSample law = answerTo(0);
  law.controller = 7;
  const ControlResult r = classifier.classify(law, 0);
  // THEN it is rejected for its controller and the next valid control is on time
  EXPECT_EQ(r.verdict, Verdict::kRejectedValue);
  EXPECT_EQ(r.reason, RejectReason::kUnknownController);
  EXPECT_EQ(r.field, -1);
  EXPECT_EQ(r.value, 7.0);
  EXPECT_EQ(classifier.counts().rejected, 1u);
  EXPECT_EQ(classifier.classify(answerTo(0), 0).verdict, Verdict::kOnTime);
}

TEST(CheckControlValues, AcceptsValuesUpToTheLimitsAndNamesTheFirstBadEntry) {
  // GIVEN controls at the edges of the accepted values
  ControlSample edge = answerTo(0);
  edge.u = {0.0, -kMaxAbsInput, kMaxAbsInput, -1.0};
  edge.controller = contract::kLawModified;
  // THEN zero thrust, negative torques and |u| = kMaxAbsInput are accepted
  EXPECT_EQ(checkControlValues(edge).verdict, Verdict::kOnTime);
  // AND the first bad entry is named, with its rule
  ControlSample bad = edge;
  bad.u[3] = std::numeric_limits<double>::quiet_NaN();
  bad.u[2] = 2 * kMaxAbsInput;
  const ControlResult r = checkControlValues(bad);
  EXPECT_EQ(r.verdict, Verdict::kRejectedValue);
  EXPECT_EQ(r.reason, RejectReason::kTooLarge);
  EXPECT_EQ(r.field, 2);
  EXPECT_STREQ(rejectRule(RejectReason::kNotFinite), "must be finite");
  EXPECT_STREQ(rejectRule(RejectReason::kNone), "");
  bad.u[0] = -1e-9;
  EXPECT_EQ(checkControlValues(bad).reason, RejectReason::kNegativeThrust);
  EXPECT_EQ(checkControlValues(bad).field, 0);
}

}  // namespace
}  // namespace quad::plant
