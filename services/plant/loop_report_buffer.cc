#include "services/plant/loop_report_buffer.h"

namespace quad::plant {

LoopSampleData makeLoopSample(const ControlSample& c, bool late, int64_t steady_now_ns,
                              int64_t system_now_ns) {
  LoopSampleData sample;
  sample.seq = c.state_seq;
  // The echoed stamp comes from the network: a value that is not one of our past stamps gives
  // no latency (-1, rejected by the histogram and counted there), never an overflow.
  sample.loop_latency_ns = (c.state_stamp_ns > 0 && c.state_stamp_ns <= steady_now_ns)
                               ? steady_now_ns - c.state_stamp_ns
                               : -1;
  int64_t one_way = 0;
  sample.control_one_way_ns =
      __builtin_sub_overflow(system_now_ns, c.source_time_ns, &one_way) ? -1 : one_way;
  sample.solve_time_ns = c.solve_time_ns;
  sample.controller = c.controller;
  sample.late = late;
  return sample;
}

void LoopReportBuffer::record(const LoopSampleData& sample) {
  latency_.record(sample.loop_latency_ns);
  if (count_ < kMaxReportSamples) {
    buffers_[active_][count_++] = sample;
  } else {
    ++dropped_;
  }
}

LoopReportBuffer::Batch LoopReportBuffer::take() {
  Batch batch;
  batch.samples = buffers_[active_].data();
  batch.count = count_;
  active_ ^= 1u;
  count_ = 0;
  return batch;
}

}  // namespace quad::plant
