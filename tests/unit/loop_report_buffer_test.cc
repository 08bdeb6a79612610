// LoopReportBuffer and makeLoopSample on their own: the two alternating sample buffers, the
// overflow count, the latency histogram and the times taken from a control.
#include "services/plant/loop_report_buffer.h"

#include <gtest/gtest.h>

#include <limits>

namespace quad::plant {
namespace {

LoopSampleData sample(uint64_t seq, int64_t latency_ns) {
  LoopSampleData s;
  s.seq = seq;
  s.loop_latency_ns = latency_ns;
  return s;
}

TEST(MakeLoopSample, TakesTheLatencyFromTheEchoedStampAndTheOneWayFromTheSourceTime) {
  // GIVEN a control echoing stamp 1000, sent at 5000 on the controller's clock
  ControlSample c;
  c.state_seq = 12;
  c.state_stamp_ns = 1000;
  c.source_time_ns = 5000;
  c.solve_time_ns = 42;
  c.controller = 1;
  // WHEN it is received at 1500 (steady) / 5300 (system)
  const LoopSampleData s = makeLoopSample(c, true, 1500, 5300);
  // THEN the sample carries both differences and the control's fields
  EXPECT_EQ(s.seq, 12u);
  EXPECT_EQ(s.loop_latency_ns, 500);
  EXPECT_EQ(s.control_one_way_ns, 300);
  EXPECT_EQ(s.solve_time_ns, 42);
  EXPECT_EQ(s.controller, 1);
  EXPECT_TRUE(s.late);
}

TEST(MakeLoopSample, AnEchoedStampThatIsNotOneOfOursGivesNoLatency) {
  // GIVEN controls echoing no stamp, a stamp from the future, and a one-way that overflows
  ControlSample none;
  ControlSample future;
  future.state_stamp_ns = 2000;
  ControlSample overflow;
  overflow.state_stamp_ns = 1000;
  overflow.source_time_ns = std::numeric_limits<int64_t>::min();
  // THEN each unusable time is -1, never a wrapped number
  EXPECT_EQ(makeLoopSample(none, false, 1500, 0).loop_latency_ns, -1);
  EXPECT_EQ(makeLoopSample(future, false, 1500, 0).loop_latency_ns, -1);
  const LoopSampleData s =
      makeLoopSample(overflow, false, 1500, std::numeric_limits<int64_t>::max());
  EXPECT_EQ(s.loop_latency_ns, 500);
  EXPECT_EQ(s.control_one_way_ns, -1);
}

TEST(LoopReportBuffer, ATakenBatchStaysIntactWhileTheNextOneIsGathered) {
  // GIVEN two samples recorded and taken
  LoopReportBuffer buffer;
  buffer.record(sample(1, 100));
  buffer.record(sample(2, 200));
  const LoopReportBuffer::Batch first = buffer.take();
  ASSERT_EQ(first.count, 2u);
  // WHEN three more are recorded
  for (uint64_t s = 3; s <= 5; ++s) buffer.record(sample(s, 300));
  // THEN the first batch still reads 1, 2 and the next take has 3, 4, 5 in the other buffer
  EXPECT_EQ(first.samples[0].seq, 1u);
  EXPECT_EQ(first.samples[1].seq, 2u);
  const LoopReportBuffer::Batch second = buffer.take();
  EXPECT_NE(second.samples, first.samples);
  ASSERT_EQ(second.count, 3u);
  EXPECT_EQ(second.samples[2].seq, 5u);
  // AND an empty take gives no samples, in the first buffer again
  const LoopReportBuffer::Batch third = buffer.take();
  EXPECT_EQ(third.count, 0u);
  EXPECT_EQ(third.samples, first.samples);
}

TEST(LoopReportBuffer, SamplesBeyondTheReportSizeAreDroppedButStillInTheHistogram) {
  // GIVEN 20 more samples than a report carries, all of one latency
  LoopReportBuffer buffer;
  for (uint64_t s = 0; s < kMaxReportSamples + 20; ++s) buffer.record(sample(s, 700));
  // WHEN they are taken
  const LoopReportBuffer::Batch batch = buffer.take();
  // THEN the report is full, the rest is counted as dropped, and every latency is in the summary
  EXPECT_EQ(batch.count, kMaxReportSamples);
  EXPECT_EQ(batch.samples[kMaxReportSamples - 1].seq, kMaxReportSamples - 1);
  EXPECT_EQ(buffer.dropped(), 20u);
  EXPECT_EQ(buffer.latency().count, kMaxReportSamples + 20);
  EXPECT_EQ(buffer.latency().p50, 700);
}

TEST(LoopReportBuffer, ASampleWithoutLatencyIsReportedButRejectedByTheHistogram) {
  // GIVEN a sample with no latency (-1)
  LoopReportBuffer buffer;
  buffer.record(sample(9, -1));
  // THEN it is in the batch, not in the latency count, and counted as rejected there
  EXPECT_EQ(buffer.take().count, 1u);
  EXPECT_EQ(buffer.latency().count, 0u);
  EXPECT_EQ(buffer.latency().rejected_count, 1u);
}

}  // namespace
}  // namespace quad::plant
