#include "services/monitor/swap_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace quad::monitor {
namespace {

pb::Record derivedRecord(int64_t monitor_time_ns) {
  pb::Record r;
  r.set_monitor_time_ns(monitor_time_ns);
  return r;
}

}  // namespace

bool StatusTracker::update(const pb::StatusRecord& s, Counters& counters, std::string& from) {
  const bool restart = have_status_ && s.controls_published() < status_controls_published_;
  if (restart) {
    have_valid_ = false;
    base_misses_ = counters.controller_deadline_misses;
    base_dds_misses_ = counters.controller_dds_deadline_misses;
  }
  counters.controller_deadline_misses = base_misses_ + s.deadline_misses();
  counters.controller_dds_deadline_misses = base_dds_misses_ + s.dds_deadline_misses();

  bool swap = false;
  if (s.active_since_valid()) {
    if (have_valid_) {
      swap = s.active_controller() != valid_controller_ ||
             s.law_generation() != valid_generation_ || s.active_since_seq() != valid_since_;
      if (swap) from = valid_controller_;
    } else if (have_status_ && !restart) {
      swap =
          s.active_controller() != status_controller_ || s.law_generation() != status_generation_;
      if (swap) from = status_controller_;
    }
    have_valid_ = true;
    valid_controller_ = s.active_controller();
    valid_generation_ = s.law_generation();
    valid_since_ = s.active_since_seq();
  }
  have_status_ = true;
  status_controller_ = s.active_controller();
  status_generation_ = s.law_generation();
  status_controls_published_ = s.controls_published();
  return swap;
}

void fillSample(const pb::StateRecord& s, StateSample& out) {
  out.seq = s.seq();
  out.t = s.sim_time_s();
  for (int i = 0; i < 6; ++i) out.x[i] = s.x_size() == 12 ? s.x(6 + i) : 0.0;
  for (int i = 0; i < 3; ++i) out.u[i] = s.u_applied_size() == 4 ? s.u_applied(1 + i) : 0.0;
}

StateSample& StateRing::push() {
  StateSample& slot = samples_[next_];
  next_ = (next_ + 1) % samples_.size();
  size_ = std::min(size_ + 1, samples_.size());
  return slot;
}

const StateSample& StateRing::at(std::size_t k) const {
  const std::size_t n = samples_.size();
  const std::size_t oldest = (next_ + n - size_) % n;
  return samples_[(oldest + k) % n];
}

void TransientMeter::start(std::size_t swap_index, const pb::StatusRecord& s) {
  open_ = true;
  swap_index_ = swap_index;
  have_sample_ = false;
  for (int i = 0; i < 6; ++i) q_[i] = s.q_diag_size() == 6 ? s.q_diag(i) : 1.0;
  for (int i = 0; i < 3; ++i) r_[i] = s.r_diag_size() == 3 ? s.r_diag(i) : 1.0;
}

bool TransientMeter::feed(const StateSample& st, SwapSummary& sw) {
  if (st.seq < sw.since_seq) return false;
  if (have_sample_ && st.seq <= last_seq_) return false;
  const double t = st.t;
  if (!have_sample_) {
    t0_ = t;
    t_prev_ = t;
  }
  const double end = t0_ + transient_s_;
  const double eps = 1e-9 * std::max(1.0, std::abs(end));
  if (have_sample_ && t > end + eps) return true;  // a sparse sample beyond the window: it is over
  double stage = 0.0;
  double peak_angle = 0.0;
  double peak_inf = 0.0;
  for (std::size_t i = 0; i < st.x.size(); ++i) {
    stage += q_[i] * st.x[i] * st.x[i];
    peak_inf = std::max(peak_inf, std::abs(st.x[i]));
    if (i % 2 == 0) peak_angle = std::max(peak_angle, std::abs(st.x[i]));
  }
  for (std::size_t i = 0; i < st.u.size(); ++i) stage += r_[i] * st.u[i] * st.u[i];
  if (have_sample_) sw.cost += stage * (t - t_prev_);
  sw.peak_attitude_deviation_rad = std::max(sw.peak_attitude_deviation_rad, peak_angle);
  sw.peak_state_inf = std::max(sw.peak_state_inf, peak_inf);
  ++sw.samples;
  sw.duration_s = t - t0_;
  t_prev_ = t;
  last_seq_ = st.seq;
  have_sample_ = true;
  return t >= end - eps;
}

void TransientMeter::close(SwapSummary& sw, bool complete) {
  open_ = false;
  sw.complete = complete;
  sw.transient_done = true;
}

pb::Record swapRecord(const SwapSummary& sw, int64_t monitor_time_ns) {
  pb::Record rec = derivedRecord(monitor_time_ns);
  auto* ev = rec.mutable_swap();
  ev->set_vehicle_id(sw.vehicle_id);
  ev->set_from_controller(sw.from_controller);
  ev->set_to_controller(sw.to_controller);
  ev->set_since_seq(sw.since_seq);
  ev->set_law_generation(sw.law_generation);
  ev->set_request_id(sw.request_id);
  return rec;
}

pb::Record transientRecord(const SwapSummary& sw, int64_t monitor_time_ns) {
  pb::Record rec = derivedRecord(monitor_time_ns);
  auto* tr = rec.mutable_transient();
  tr->set_vehicle_id(sw.vehicle_id);
  tr->set_controller(sw.to_controller);
  tr->set_since_seq(sw.since_seq);
  tr->set_duration_s(sw.duration_s);
  tr->set_cost(sw.cost);
  tr->set_peak_attitude_deviation_rad(sw.peak_attitude_deviation_rad);
  tr->set_samples(sw.samples);
  return rec;
}

pb::Record partialTransientEvent(const SwapSummary& sw, double transient_s,
                                 int64_t monitor_time_ns) {
  pb::Record rec = derivedRecord(monitor_time_ns);
  auto* ev = rec.mutable_event();
  ev->set_vehicle_id(sw.vehicle_id);
  ev->set_kind("transient_partial");
  ev->set_count(1);
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "transient of %s from seq %llu covers %.6g s of %.6g s (%llu samples)",
                sw.to_controller.c_str(), static_cast<unsigned long long>(sw.since_seq),
                sw.duration_s, transient_s, static_cast<unsigned long long>(sw.samples));
  ev->set_detail(buf);
  return rec;
}

}  // namespace quad::monitor
