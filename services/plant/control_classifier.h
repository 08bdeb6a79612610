#pragma once

// The verdict on one received control, given the cycle the plant is in. A control answering
// state s, received while cycle n is open (state n published, not yet stepped), is
//   * wrong vehicle if it is addressed to another vehicle (ignored);
//   * rejected      if u is not finite, u1 < 0, |u_i| > kMaxAbsInput, the controller code names
//                   no law, or s > n (it answers a state never published);
//   * a duplicate   if state s was already answered (on time or late);
//   * on time       if s == n (the first answer; it becomes the input for stepping n -> n+1);
//   * late, taken   if s < n, max_age_periods N > 0, n - s <= N and s is newer than the newest
//                   answer the plant holds or has taken (the caller's `newest_taken`): it becomes
//                   the input for stepping n -> n+1 unless a newer answer comes in that cycle;
//   * late          otherwise if s < n (the plant has stepped past s; discarded). With N = 0
//                   every control with s < n is late.
// "Already answered" is exact for the last kAnsweredWindow states (a bitmap) and, further back,
// means s <= the highest answered seq, so the memory is fixed however long the run.
//
// Threads: not synchronised; PlantCore calls classify() and counts() under its mutex (from the
// DDS listener thread and any thread reading the counters).

#include <array>
#include <cstdint>

#include "common/model/quadrotor.h"

namespace quad::plant {

/// Largest accepted |u_i| of a control [N or N m]: anything beyond is a broken controller.
inline constexpr double kMaxAbsInput = model::kMaxAbsCommand;
/// States whose "already answered" bit is kept exactly (duplicate vs late).
inline constexpr uint64_t kAnsweredWindow = 64;

/// One received ControlCommand, as far as the plant needs it.
struct ControlSample {
  uint32_t vehicle_id = 0;
  uint64_t state_seq = 0;      ///< VehicleState.seq the control answers
  int64_t state_stamp_ns = 0;  ///< echoed VehicleState.stamp_ns (plant steady clock) [ns]
  std::array<double, 4> u{};   ///< commanded [u1 u2 u3 u4] [N, N, N, N m]
  int64_t solve_time_ns = 0;   ///< controller's compute() time [ns]
  uint8_t controller = 0;      ///< law code: contract::kLawClassic / kLawModified
  int64_t source_time_ns = 0;  ///< DDS source timestamp (controller system clock) [ns, Unix]
  /// ControlCommand.state_source_time_ns and state_reception_time_ns: the answered state's DDS
  /// source timestamp (plant system clock) and its reception at the controller (controller
  /// system clock) [ns, Unix]. With source_time_ns and the reception here, the four timestamps
  /// of one exchange (stats::TimeExchange). Not classified: the estimator refuses what cannot be.
  int64_t state_source_time_ns = 0;
  int64_t state_reception_time_ns = 0;
  /// The writer's GUID (SampleInfo::publication_handle): who is in command. Not classified.
  std::array<uint8_t, 16> writer{};
};

enum class Verdict {
  kOnTime,          ///< answers the open cycle; will be applied
  kLate,            ///< answers a state already stepped past; discarded
  kLateTaken,       ///< late, within max_age_periods and fresh; taken as the open cycle's input
  kDuplicate,       ///< answers a state already answered; discarded
  kRejectedFuture,  ///< answers a state not yet published; discarded
  kRejectedValue,   ///< non-finite or out-of-range u, unknown controller; discarded
  kWrongVehicle,    ///< addressed to another vehicle; ignored
  kIgnored,         ///< received after the run ended (finish(), or the final realtime state)
};

/// Why a value was rejected (Verdict::kRejectedValue).
enum class RejectReason { kNone, kNotFinite, kNegativeThrust, kTooLarge, kUnknownController };

struct ControlResult {
  Verdict verdict = Verdict::kIgnored;
  uint64_t open_seq = 0;  ///< the cycle open at reception
  RejectReason reason = RejectReason::kNone;
  int field = -1;      ///< index into u of the rejected entry (0 = u1); -1 for the controller
  double value = 0.0;  ///< the rejected value
};

/// Checks a control's values (not its seq). Pure; the verdict is kOnTime (provisional: the
/// values are acceptable) or kRejectedValue.
ControlResult checkControlValues(const ControlSample& c);
/// What the rule is, for messages: e.g. "must be finite", "must be >= 0 [N]".
const char* rejectRule(RejectReason reason);

class ControlClassifier {
 public:
  /// Controls discarded so far, by verdict (on-time ones are counted when applied).
  struct Counts {
    uint64_t late = 0;        ///< late controls discarded at classification
    uint64_t late_taken = 0;  ///< kLateTaken verdicts (applied, or superseded in their cycle)
    uint64_t duplicate = 0;
    uint64_t rejected = 0;  ///< bad values or future seqs
    uint64_t wrong_vehicle = 0;
  };

  /// `max_age_periods`: N above (0: on-time controls only; PlantCore bounds it).
  explicit ControlClassifier(uint32_t vehicle_id, uint64_t max_age_periods = 0)
      : vehicle_id_(vehicle_id), max_age_(max_age_periods) {}

  /// The verdict on `c` while cycle `open_seq` is open (never kIgnored: whether the run is over
  /// is the caller's business). `newest_taken`: seq of the newest answer the caller holds or has
  /// taken for the open cycle, -1 for none (only read when max_age_periods > 0). Marks on-time
  /// and late answers as answered and counts the discarded ones.
  ControlResult classify(const ControlSample& c, uint64_t open_seq, int64_t newest_taken = -1);
  /// Whether state `s` has been answered (on time or late).
  bool answered(uint64_t s) const;
  const Counts& counts() const { return counts_; }

 private:
  void markAnswered(uint64_t s);

  const uint32_t vehicle_id_;
  const uint64_t max_age_;
  bool any_answered_ = false;
  uint64_t max_answered_ = 0;
  uint64_t answered_bits_ = 0;  // bit i: state max_answered_ - i answered
  Counts counts_;
};

}  // namespace quad::plant
