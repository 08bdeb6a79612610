// Sequence tracking of one vehicle (services/monitor/sequence_tracker.h): lost, duplicate and
// stale samples with every N-th cycle sampled, new runs, and the monitor's deadline misses inside
// and outside the loop.
#include "services/monitor/sequence_tracker.h"

#include <gtest/gtest.h>

#include <string>

namespace quad::monitor {
namespace {

TEST(MonitorSequenceTracker, OnlyTheMultiplesOfNStrictlyBetweenTwoSeqsAreMissed) {
  // GIVEN every cycle sampled THEN the seqs strictly between are missed
  EXPECT_EQ(missedMultiples(0, 1, 1), 0u);
  EXPECT_EQ(missedMultiples(2, 5, 1), 2u);
  // GIVEN every 10th cycle THEN only the multiples of 10 in between are
  EXPECT_EQ(missedMultiples(0, 10, 10), 0u);
  EXPECT_EQ(missedMultiples(20, 50, 10), 2u);
  EXPECT_EQ(missedMultiples(10, 40, 10), 2u);
  // AND seqs off the grid (a restart with another phase) count only the multiples passed
  EXPECT_EQ(missedMultiples(3, 7, 5), 1u);
  EXPECT_EQ(missedMultiples(3, 5, 5), 0u);
}

// GIVEN a running loop WHEN a state's seq jumps more than kMaxSeqGap ahead (a foreign or corrupt
// writer) and falls back THEN it is one seq jump and one regression, not billions of lost
// samples; once the stream has settled again (kSettleSteps orderly steps), a step of kMaxSeqGap
// is still counted as lost.
TEST(MonitorSequenceTracker, AJumpBeyondTheBoundIsAnAnomalyNotLostSamples) {
  SequenceTracker tracker(10);
  Counters c;
  tracker.onState(100, false, c);
  tracker.onControl(100, c);
  tracker.onState(100 + 10 * kMaxSeqGap, false, c);
  tracker.onControl(100 + 10 * kMaxSeqGap, c);
  EXPECT_EQ(c.lost_states, 0u);
  EXPECT_EQ(c.lost_controls, 0u);
  EXPECT_EQ(c.seq_jumps, 2u);
  EXPECT_TRUE(tracker.onState(110, false, c));  // back to the real writer: a new run
  tracker.onControl(110, c);                    // the new run's first control: no regression
  EXPECT_EQ(c.seq_regressions, 1u);
  uint64_t seq = 110;
  for (uint32_t k = 0; k < kSettleSteps; ++k) tracker.onState(seq += 10, false, c);
  EXPECT_EQ(c.lost_states, 0u);
  tracker.onState(seq + kMaxSeqGap, false, c);
  EXPECT_EQ(c.lost_states, kMaxSeqGap / 10 - 1);
  EXPECT_EQ(c.seq_jumps, 2u);
  EXPECT_EQ(c.gaps_after_anomaly, 0u);
}

// GIVEN a foreign writer interleaving seq streams a million apart (seq 1e6 k + i, k cycling),
// as the flood of the input-anomaly process tests does, and a monitor that drops some of them
// WHEN two of its received states of one stream follow each other THEN the gap between them is
// counted in gaps_after_anomaly, never in lost_states; the plant's own writer still counts its
// real losses.
TEST(MonitorSequenceTracker, GapsRightAfterAnAnomalyAreNotLostSamples) {
  SequenceTracker tracker(10);
  Counters c;
  const std::string plant(16, 'p'), foreign(16, 'f');
  tracker.onState(0, false, c, plant);
  tracker.onControl(0, c);
  const uint64_t seqs[] = {1'000'000,          3'000'000 + 10,      1'000'000 + 70,
                           1'000'000 + 140,    1'000'000 + 40'000,  2'000'000 + 40'010};
  for (uint64_t s : seqs) tracker.onState(s, false, c, foreign);
  EXPECT_EQ(c.lost_states, 0u);
  EXPECT_EQ(c.gaps_after_anomaly, 6u + 3'985u);
  EXPECT_GE(c.seq_jumps + c.seq_regressions, 3u);
  tracker.onState(10, false, c, plant);
  tracker.onState(40, false, c, plant);  // 20 and 30 lost
  EXPECT_EQ(c.lost_states, 2u);
}

// GIVEN a stream that went back WHEN it then steps forward orderly THEN its first kSettleSteps
// gaps are gaps_after_anomaly and the ones after count as lost again.
TEST(MonitorSequenceTracker, AStreamSettlesAfterKSettleStepsOrderlySteps) {
  SequenceTracker tracker(1);
  Counters c;
  tracker.onState(100, false, c);
  tracker.onControl(100, c);
  tracker.onState(50, false, c);  // regression
  uint64_t seq = 50;
  for (uint32_t k = 0; k < kSettleSteps; ++k) tracker.onState(seq += 2, false, c);
  EXPECT_EQ(c.gaps_after_anomaly, kSettleSteps);
  EXPECT_EQ(c.lost_states, 0u);
  tracker.onState(seq += 2, false, c);
  EXPECT_EQ(c.lost_states, 1u);
  EXPECT_EQ(c.gaps_after_anomaly, kSettleSteps);
}

TEST(MonitorSequenceTracker, StatesCountLostAndDuplicatesOnceTheLoopRuns) {
  SequenceTracker tracker(1);
  Counters c;
  // GIVEN the initial state repeated while waiting for the first control
  EXPECT_FALSE(tracker.onState(0, false, c));
  EXPECT_FALSE(tracker.onState(0, false, c));
  EXPECT_EQ(c.state_repeats_before_loop, 1u);
  EXPECT_EQ(c.duplicate_states, 0u);
  // WHEN the loop runs, a state is repeated and two are skipped
  tracker.onControl(0, c);
  tracker.onState(1, false, c);
  tracker.onState(1, false, c);
  tracker.onState(4, false, c);
  // THEN one duplicate and two lost states
  EXPECT_EQ(c.duplicate_states, 1u);
  EXPECT_EQ(c.lost_states, 2u);
}

TEST(MonitorSequenceTracker, ALowerStateSeqStartsANewRunWithoutLosses) {
  SequenceTracker tracker(1);
  Counters c;
  tracker.onState(50, false, c);
  tracker.onControl(50, c);
  // WHEN the seq goes back (a new plant run)
  EXPECT_TRUE(tracker.onState(0, false, c));
  // THEN nothing is lost, the loop waits for a control again (a repeat is no duplicate) and the
  // new run's first control is not compared with the old run's
  EXPECT_EQ(c.lost_states, 0u);
  EXPECT_FALSE(tracker.loopRunning());
  tracker.onState(0, false, c);
  EXPECT_EQ(c.state_repeats_before_loop, 1u);
  tracker.onControl(0, c);
  EXPECT_EQ(c.lost_controls + c.duplicate_controls + c.stale_controls_monitor, 0u);
}

TEST(MonitorSequenceTracker, ControlsCountLostDuplicateAndStale) {
  SequenceTracker tracker(10);
  Counters c;
  tracker.onState(0, false, c);
  tracker.onControl(0, c);
  // GIVEN controls 20 and 30 missing, 40 twice
  tracker.onState(40, false, c);
  tracker.onControl(40, c);
  tracker.onControl(40, c);
  EXPECT_EQ(c.lost_controls, 3u);  // 10, 20, 30
  EXPECT_EQ(c.duplicate_controls, 1u);
  // WHEN a control answers a state older than the newest one
  tracker.onState(50, false, c);
  tracker.onState(60, false, c);
  tracker.onControl(50, c);
  // THEN it is stale
  EXPECT_EQ(c.stale_controls_monitor, 1u);
  // AND a control of an older state than the previous control resynchronizes silently
  tracker.onControl(10, c);
  EXPECT_EQ(c.lost_controls, 3u);
  EXPECT_EQ(c.duplicate_controls, 1u);
}

TEST(MonitorSequenceTracker, DeadlineMissesOutsideTheLoopAreCountedApart) {
  SequenceTracker tracker(1);
  Counters c;
  // GIVEN misses before the first control, while the loop runs and after the final state
  tracker.onState(0, false, c);
  tracker.onDeadlineMissed(true, 5, c);
  tracker.onControl(0, c);
  EXPECT_TRUE(tracker.loopRunning());
  tracker.onDeadlineMissed(true, 2, c);
  tracker.onDeadlineMissed(false, 3, c);
  tracker.onState(1, true, c);  // the plant's final state
  EXPECT_FALSE(tracker.loopRunning());
  tracker.onDeadlineMissed(false, 7, c);
  // THEN only those while the loop ran are the readers' misses
  EXPECT_EQ(c.deadline_missed_state, 2u);
  EXPECT_EQ(c.deadline_missed_control, 3u);
  EXPECT_EQ(c.deadline_missed_outside_loop, 12u);
}


// 16-byte writer GUIDs as the run log records them.
std::string guid(char n) { return std::string(15, 'g') + n; }

// GIVEN the plant's writer and a foreign writer of the same vehicle interleaved, the foreign one
// replaying seqs 0..9 over and over WHEN the plant's stream has no gap THEN nothing is
// lost or duplicate: each writer's seqs are accounted on their own, and the controls answering
// the plant's states are not stale.
TEST(MonitorSequenceTracker, InterleavedWritersAreAccountedApart) {
  SequenceTracker tracker(1);
  Counters c;
  const std::string plant = guid('p'), foreign = guid('f'), controller = guid('c');
  tracker.onState(0, false, c, plant);
  tracker.onControl(0, c, controller);
  for (uint64_t n = 1; n <= 100; ++n) {
    EXPECT_FALSE(tracker.onState(n, false, c, plant));
    tracker.onState(n % 10, false, c, foreign);
    tracker.onControl(n, c, controller);
  }
  EXPECT_EQ(c.lost_states, 0u);
  EXPECT_EQ(c.lost_controls, 0u);
  EXPECT_EQ(c.duplicate_states + c.duplicate_controls, 0u);
  EXPECT_EQ(c.stale_controls_monitor, 0u);
  EXPECT_EQ(c.seq_regressions, 10u);  // the foreign writer's own (9 -> 0)
  EXPECT_EQ(c.writers_heard, 3u);
  EXPECT_TRUE(tracker.loopRunning());
}

// GIVEN a plant run WHEN a new plant process (another writer) starts at seq 0 THEN it is a new
// run: no regression, nothing lost, and its first control is not compared with the old run's.
TEST(MonitorSequenceTracker, ANewWriterAfterAnotherIsANewRun) {
  SequenceTracker tracker(1);
  Counters c;
  tracker.onState(0, false, c, guid('a'));
  tracker.onControl(0, c, guid('c'));
  tracker.onState(500, false, c, guid('a'));
  tracker.onControl(500, c, guid('c'));
  EXPECT_TRUE(tracker.onState(0, false, c, guid('b')));
  EXPECT_FALSE(tracker.loopRunning());
  tracker.onControl(0, c, guid('c'));
  tracker.onState(1, false, c, guid('b'));
  tracker.onControl(1, c, guid('c'));
  EXPECT_EQ(c.lost_states, 499u);  // 1..499 of run a, before it ended
  EXPECT_EQ(c.lost_controls, 499u);
  EXPECT_EQ(c.seq_regressions, 0u);
  EXPECT_EQ(c.stale_controls_monitor, 0u);
}

// GIVEN more writers than the table holds WHEN each sends THEN the first kMaxTrackedWriters are
// tracked apart and the rest share one stream, counted as untracked; the table never grows.
TEST(MonitorSequenceTracker, WritersBeyondTheTableShareOneStream) {
  SequenceTracker tracker(1);
  Counters c;
  for (char k = 0; k < static_cast<char>(kMaxTrackedWriters + 4); ++k) {
    tracker.onState(static_cast<uint64_t>(k) * 10, false, c, guid(static_cast<char>('A' + k)));
  }
  EXPECT_EQ(c.writers_heard, kMaxTrackedWriters);
  EXPECT_EQ(c.writers_untracked, 4u);
  // the 4 latecomers at seqs 80, 90, 100, 110 in one stream: 9 + 9 + 9 lost between them
  EXPECT_EQ(c.lost_states, 27u);
  // a record without a 16-byte id is the unknown writer, tracked as one more stream if there
  // is room (there is none here)
  tracker.onState(5, false, c, "short");
  EXPECT_EQ(c.writers_untracked, 5u);
}

}  // namespace
}  // namespace quad::monitor
