#pragma once

// The controller service's core, free of DDS: the control path (one state in, one control out)
// and the hot swap of the control law (architecture: "Hot swap").
//
// Both laws of a weight set are built, ready to run, in a LawSet; the modified law's ARE is thus
// solved before a swap is acknowledged. A swap request is validated and its LawSet built on the
// supervisor's thread; the control path then picks the new law up at a cycle boundary through one
// atomic pointer it reads once per cycle, so no cycle is skipped, answered twice or blocked by a
// swap.
//
// Thread-safety contract
//  * step() and countRejectedState() form the control path: call them from one thread at a time
//    (the DDS state listener). They take no lock and allocate nothing (except inside the classic
//    law's cold Riccati solve, which allocates; see ClassicSdre).
//  * requestSwap() and status() form the supervisor path: callable from any other thread; they
//    serialise among themselves on a mutex the control path never touches, so a slow LawSet
//    build (an ARE solve, milliseconds) never delays a control.
//  * The control path may run concurrently with the supervisor path. The destructor must not run
//    concurrently with either (stop the DDS listener first).

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/control/altitude.h"
#include "common/control/controller.h"
#include "common/control/sampled_loop.h"
#include "common/control/weights.h"
#include "common/math/care.h"
#include "common/model/quadrotor.h"
#include "common/model/quadrotor_params.h"
#include "services/controller/state_writers.h"

namespace quad::controller {

/// Diagonals of the attitude weights of eq. (19): Q over [phi phidot theta thetadot psi psidot],
/// R over [u2 u3 u4].
using WeightDiagonals = std::pair<std::array<double, 6>, std::array<double, 3>>;

/// What one control-path cycle produced.
struct StepResult {
  model::Input u = model::Input::Zero();  ///< commanded [u1 u2 u3 u4] of eq. (71)
  int64_t solve_time_ns = 0;              ///< steady-clock time of the law's compute() [ns]
  control::ControllerKind kind = control::ControllerKind::kClassic;  ///< law that computed u
  uint32_t generation = 0;  ///< weight-set generation of that law (0 = initial)
  uint64_t request_id = 0;  ///< swap request that installed the law (0 = the initial law)
  bool switched = false;    ///< this cycle picked up a swap (the first one of the new law)
  /// The state repeated the last one stepped (same seq, bit-identical x: the plant resent it);
  /// u, kind, generation, solve_time_ns and diagnostics are that step's, nothing was solved.
  bool repeated = false;
  /// This state's seq jumped more than contract::kMaxSeqGap ahead of its writer's previous one,
  /// or went back (the controller demotes that writer's admission, state_writers.h).
  bool seq_anomaly = false;
  control::ControlDiagnostics diagnostics;
  /// Why step() returned false (the law's exception message, truncated); empty otherwise.
  char error[192] = {};
};

/// The supervisor's answer to a swap request.
struct SwapOutcome {
  enum class Result {
    kPending,   ///< accepted: takes effect at the next step()
    kRejected,  ///< refused (message); the running law and any pending request are untouched
  };
  Result result = Result::kRejected;
  std::string message;
  control::ControllerKind kind = control::ControllerKind::kClassic;  ///< target law (pending)
  uint32_t generation = 0;             ///< target weight-set generation (pending)
  uint64_t superseded_request_id = 0;  ///< pending request this one replaced before it applied
  bool superseded = false;             ///< whether superseded_request_id is meaningful
};

/// Consistent snapshot for the status publisher.
struct ControlLoopStatus {
  control::ControllerKind active = control::ControllerKind::kClassic;
  uint32_t generation = 0;          ///< weight-set generation of the active law
  uint64_t active_since_seq = 0;    ///< first state seq stepped by the active law
  bool active_since_valid = false;  ///< false until the active law has stepped a state
  uint64_t applied_request_id = 0;  ///< request that installed the active law (0 = initial)
  std::array<double, 6> q_diag{};   ///< active Q diagonal
  std::array<double, 3> r_diag{};   ///< active R diagonal
  // Counters since construction.
  uint64_t states = 0;           ///< states stepped plus states rejected (every state received)
  uint64_t states_rejected = 0;  ///< countRejectedState() calls
  uint64_t controls = 0;         ///< steps that produced a control (repeats included)
  uint64_t repeats = 0;          ///< of those, resent states answered again without a solve
  uint64_t solve_failures = 0;   ///< steps whose law threw (no control)
  /// States missed: sum over each writer's forward steps of at most contract::kMaxSeqGap of
  /// (seq - previous seq of that writer - 1).
  uint64_t seq_gaps = 0;
  uint64_t seq_jumps = 0;        ///< forward steps of a writer's seq beyond kMaxSeqGap (anomaly)
  uint64_t seq_regressions = 0;  ///< a writer's seq lower than its previous one (a new run)
  uint64_t swaps_applied = 0;    ///< swaps picked up by the control path
  uint64_t swaps_rejected = 0;   ///< requestSwap() rejections
};

class ControlLoop {
 public:
  /// Builds the initial LawSet (generation 0) and makes `initial` active. Every LawSet (this
  /// one and each swap's) must pass `acceptance` with both laws (control::requireLawFlies: the
  /// sampled loop at acceptance.rate_hz is stable with its margin, and the control from
  /// acceptance.x0 is within the plant's limits).
  /// @throws std::invalid_argument for weights the config rules refuse (validateWeightDiagonals)
  ///         or invalid parameters; math::RiccatiError if the modified law's ARE has no solution;
  ///         control::LawCheckError (with the reason) if a law fails `acceptance`.
  ControlLoop(const model::QuadrotorParams& params, const control::AltitudeConfig& altitude,
              control::ControllerKind initial, const WeightDiagonals& weights,
              const control::LawAcceptance& acceptance = {}, math::CareOptions care_options = {});
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  // ---- control path ----

  /// One cycle for state x_seq from writer slot `writer` (< kStateWriterSlots, see
  /// state_writers.h): picks up a pending swap (if any) first, then computes the control with the
  /// active law. Seqs are accounted per writer: a forward step of at most contract::kMaxSeqGap
  /// counts as gaps (seq - previous - 1 states missed), a larger one as a seq jump (an anomaly,
  /// not missed states), a smaller seq as a regression (a new run); all are stepped normally. The
  /// classic law's warm start follows a new run: it is reset on a regression of the writer
  /// whose state was stepped last and on state 0 of a writer new to its slot; another writer's
  /// regression and interleaved writers keep it (it is only the first guess of an iteration that
  /// falls back to the cold solve).
  /// A resent state (the same seq as the last successful step with a bit-identical x) is not a
  /// new cycle: it gets that step's result again (out->repeated, nothing solved, no swap picked
  /// up), so every cycle is answered by exactly one solve and one law, however often the plant
  /// resends it.
  /// @return false (solve failure counted, out->error set, no control to publish) if the law threw
  ///         (non-finite state, no acceptable Riccati solution).
  bool step(uint64_t seq, const model::State& x, StepResult* out, std::size_t writer = 0);

  /// Counts a state that was received but not stepped. `seq` is given for a state of this
  /// controller's vehicle (rejected for non-finite values): it did arrive, so the seqs around it
  /// are no gap. Without it (another vehicle's state) the seq tracking is untouched.
  /// @return whether `seq` was a seq anomaly of its writer (a jump or a regression)
  bool countRejectedState(std::optional<uint64_t> seq = std::nullopt, std::size_t writer = 0);
  /// Writer slot `writer` was given to a new writer: its seq history starts afresh.
  void forgetWriter(std::size_t writer);

  // ---- supervisor path ----

  /// Validates a swap to `controller` ("classic" or "modified"), with new weight diagonals or,
  /// without them, the running law's weights. With weights, a new LawSet (both laws, generation
  /// + 1) is built here and must pass the acceptance given at construction; if not, the swap is
  /// rejected with the reason ("the weights cannot fly: ...") and nothing changes (no
  /// generation is used up). Accepted: the selection becomes pending (replacing a pending one, which
  /// then never takes effect) and the control path installs it at its next step().
  SwapOutcome requestSwap(uint64_t request_id, const std::string& controller,
                          const std::optional<WeightDiagonals>& weights);

  ControlLoopStatus status() const;

  /// LawSets currently held (for tests of the reclamation: at most three at any time).
  std::size_t lawSetsHeld() const;

 private:
  struct LawSet;
  struct Selection;

  std::unique_ptr<LawSet> buildLawSet(uint32_t generation, const WeightDiagonals& weights) const;
  /// Control path: a state of seq arrived. Counts a forward step as gaps (or a jump) and a
  /// lower seq as a regression, resetting the classic warm start on a new run.
  /// @return whether it was a jump or a regression
  bool noteSeq(uint64_t seq, std::size_t writer);
  /// Frees the LawSets nobody can reach any more (supervisor mutex held).
  void collectLawSets(uint32_t recorded_generation);

  // Seqlock-published record of the active law (single writer: the control path).
  struct Record {
    control::ControllerKind kind;
    uint32_t generation;
    uint64_t since_seq;
    bool since_valid;
    uint64_t request_id;
  };
  void writeRecord(const Record& r);
  Record readRecord() const;

  model::QuadrotorParams params_;
  control::AltitudeConfig altitude_;
  control::LawAcceptance acceptance_;
  math::CareOptions care_options_;

  // Supervisor → control path handover: the only pointer both sides write.
  std::atomic<Selection*> pending_{nullptr};

  // Control path only.
  Selection* active_ = nullptr;
  struct WriterSeq {
    bool have = false;
    uint64_t last = 0;
  };
  std::array<WriterSeq, kStateWriterSlots> writer_seqs_{};
  std::size_t last_writer_ = 0;  ///< slot of the last state stepped
  uint64_t last_seq_ = 0;        ///< its seq
  bool since_valid_ = false;
  bool have_answer_ = false;  ///< last_x_/last_result_ hold the last successful step
  model::State last_x_ = model::State::Zero();
  StepResult last_result_;

  // Published by the control path, read by status().
  std::atomic<uint32_t> record_version_{0};
  std::atomic<int> record_kind_{0};
  std::atomic<uint32_t> record_generation_{0};
  std::atomic<uint64_t> record_since_seq_{0};
  std::atomic<bool> record_since_valid_{false};
  std::atomic<uint64_t> record_request_id_{0};

  std::atomic<uint64_t> states_{0};
  std::atomic<uint64_t> rejected_{0};
  std::atomic<uint64_t> controls_{0};
  std::atomic<uint64_t> repeats_{0};
  std::atomic<uint64_t> failures_{0};
  std::atomic<uint64_t> seq_gaps_{0};
  std::atomic<uint64_t> seq_jumps_{0};
  std::atomic<uint64_t> seq_regressions_{0};
  std::atomic<uint64_t> swaps_applied_{0};
  std::atomic<uint64_t> swaps_rejected_{0};

  // Supervisor path only (under mutex_).
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<LawSet>> sets_;
  Selection* known_active_ = nullptr;  ///< what the control path runs (or is installing)
  Selection* outstanding_ = nullptr;   ///< last selection stored in pending_, not yet resolved
  uint32_t next_generation_ = 1;
};

}  // namespace quad::controller
