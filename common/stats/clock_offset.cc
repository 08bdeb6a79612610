#include "common/stats/clock_offset.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace quad::stats {

namespace {

// floor(a / b) for b > 0, also for negative a.
int64_t floorDiv(int64_t a, int64_t b) {
  const int64_t q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}

// a - b, exact before the rounding to double (stamps since the epoch exceed double's 53 bits);
// beyond int64 through long double (64-bit mantissa on x86-64).
double difference(int64_t a, int64_t b) {
  int64_t d = 0;
  if (!__builtin_sub_overflow(a, b, &d)) return static_cast<double>(d);
  return static_cast<double>(static_cast<long double>(a) - static_cast<long double>(b));
}

// A corrected delay as the histograms take it: rounded to ns; below 0 it stays negative (refused
// and counted there), beyond 2^62 ns it is cut there (recorded as an overflow). A hostile pair of
// exchanges can make a delay as large as 1.5 * 2^63 ns, which no int64 holds.
int64_t toRecordedNs(double delay_ns) {
  constexpr double kLargest = 4.611686018427387904e18;  // 2^62
  if (!(delay_ns > -1.0)) return -1;                    // NaN included
  if (delay_ns > kLargest) return static_cast<int64_t>(kLargest);
  return std::llround(delay_ns);
}

}  // namespace

ClockOffsetEstimator::ClockOffsetEstimator(ClockOffsetOptions options) : options_(options) {
  if (options_.subwindow_ns <= 0) {
    throw std::invalid_argument("ClockOffsetOptions.subwindow_ns = " +
                                std::to_string(options_.subwindow_ns) + ": must be > 0 ns");
  }
  if (options_.subwindows < 2 || options_.subwindows > kMaxSubwindows) {
    throw std::invalid_argument(
        "ClockOffsetOptions.subwindows = " + std::to_string(options_.subwindows) +
        ": must be in [2, " + std::to_string(kMaxSubwindows) + "]");
  }
}

int64_t ClockOffsetEstimator::oldestIndex() const {
  int64_t oldest = 0;
  if (__builtin_sub_overflow(newest_index_, static_cast<int64_t>(options_.subwindows - 1),
                             &oldest)) {
    return std::numeric_limits<int64_t>::min();
  }
  return oldest;
}

bool ClockOffsetEstimator::inWindow(const Subwindow& s) const {
  return s.used && s.index >= oldestIndex() && s.index <= newest_index_;
}

ExchangeVerdict ClockOffsetEstimator::add(const TimeExchange& e) {
  int64_t outbound = 0, held = 0, round = 0, back = 0, sum = 0;
  if (__builtin_sub_overflow(e.t4_ns, e.t1_ns, &round) ||
      __builtin_sub_overflow(e.t3_ns, e.t2_ns, &held) ||
      __builtin_sub_overflow(e.t2_ns, e.t1_ns, &outbound) ||
      __builtin_sub_overflow(e.t3_ns, e.t4_ns, &back) ||
      __builtin_add_overflow(outbound, back, &sum)) {
    ++rejected_overflow_;
    return ExchangeVerdict::kOverflow;
  }
  if (round < 0 || held < 0 || held > round) {
    ++rejected_not_causal_;
    return ExchangeVerdict::kNotCausal;
  }
  const int64_t round_trip = round - held;  // >= 0, no overflow: 0 <= held <= round
  const int64_t index = floorDiv(e.t1_ns, options_.subwindow_ns);
  if (any_ && index < oldestIndex()) {
    ++rejected_too_old_;
    return ExchangeVerdict::kTooOld;
  }
  if (!any_ || index > newest_index_) {
    newest_index_ = index;
    any_ = true;
  }
  const int n = options_.subwindows;
  Subwindow& s = ring_[static_cast<std::size_t>(((index % n) + n) % n)];
  if (!s.used || s.index != index) s = Subwindow{index, true, 0, 0, 0.0, 0};
  const double offset = 0.5 * static_cast<double>(sum);
  if (s.count == 0 || round_trip < s.best_round_trip_ns) {
    s.best_round_trip_ns = round_trip;
    s.best_offset_ns = offset;
    s.best_t1_ns = e.t1_ns;
  }
  ++s.count;
  return ExchangeVerdict::kAccepted;
}

ClockOffsetEstimate ClockOffsetEstimator::estimate() const {
  ClockOffsetEstimate out;
  if (!any_) return out;
  const Subwindow* best = nullptr;
  // Least squares of best_offset over best_t1, relative to the newest sub-window's start so that
  // the sums stay small.
  const double origin =
      static_cast<double>(newest_index_) * static_cast<double>(options_.subwindow_ns);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int points = 0;
  int64_t lo_index = 0, hi_index = 0;
  for (int i = 0; i < options_.subwindows; ++i) {
    const Subwindow& s = ring_[static_cast<std::size_t>(i)];
    if (!inWindow(s)) continue;
    out.exchanges += s.count;
    if (best == nullptr || s.best_round_trip_ns < best->best_round_trip_ns) best = &s;
    const double x = static_cast<double>(s.best_t1_ns) - origin;
    sx += x;
    sy += s.best_offset_ns;
    sxx += x * x;
    sxy += x * s.best_offset_ns;
    if (points == 0 || s.index < lo_index) lo_index = s.index;
    if (points == 0 || s.index > hi_index) hi_index = s.index;
    ++points;
  }
  if (best == nullptr) return out;
  out.valid = true;
  out.offset_ns = best->best_offset_ns;
  out.bound_ns = 0.5 * static_cast<double>(best->best_round_trip_ns);
  out.reference_ns = best->best_t1_ns;
  const double denominator = points * sxx - sx * sx;
  if (points >= 2 && hi_index - lo_index >= 1 && denominator > 0) {
    const double slope = (points * sxy - sx * sy) / denominator;  // ns per ns
    out.drift_ppm = slope * 1e6;
    out.drift_valid = true;
  }
  return out;
}

void ClockOffsetEstimator::reset() {
  ring_.fill(Subwindow{});
  any_ = false;
  newest_index_ = 0;
}

uint64_t ClockOffsetEstimator::rejected(ExchangeVerdict verdict) const {
  switch (verdict) {
    case ExchangeVerdict::kNotCausal: return rejected_not_causal_;
    case ExchangeVerdict::kTooOld: return rejected_too_old_;
    case ExchangeVerdict::kOverflow: return rejected_overflow_;
    case ExchangeVerdict::kAccepted: break;
  }
  return 0;
}

double ClockOffsetEstimator::forwardDelayNs(const TimeExchange& e, double offset_ns) {
  return difference(e.t2_ns, e.t1_ns) - offset_ns;
}

double ClockOffsetEstimator::backwardDelayNs(const TimeExchange& e, double offset_ns) {
  return difference(e.t4_ns, e.t3_ns) + offset_ns;
}

OneWayLatency::OneWayLatency(ClockOffsetOptions options) : clock_(options) {}

ExchangeVerdict OneWayLatency::add(const TimeExchange& exchange, int64_t* forward_ns,
                                   int64_t* backward_ns) {
  if (forward_ns != nullptr) *forward_ns = -1;
  if (backward_ns != nullptr) *backward_ns = -1;
  const ExchangeVerdict verdict = clock_.add(exchange);
  if (verdict != ExchangeVerdict::kAccepted) return verdict;
  const ClockOffsetEstimate est = clock_.estimate();  // valid: it holds this exchange
  if (est.bound_ns > largest_bound_ns_) largest_bound_ns_ = est.bound_ns;
  const int64_t forward =
      toRecordedNs(ClockOffsetEstimator::forwardDelayNs(exchange, est.offset_ns));
  const int64_t backward =
      toRecordedNs(ClockOffsetEstimator::backwardDelayNs(exchange, est.offset_ns));
  forward_.record(forward);
  backward_.record(backward);
  if (forward_ns != nullptr) *forward_ns = forward < 0 ? -1 : forward;
  if (backward_ns != nullptr) *backward_ns = backward < 0 ? -1 : backward;
  return verdict;
}

}  // namespace quad::stats
