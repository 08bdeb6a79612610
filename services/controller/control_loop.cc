#include "services/controller/control_loop.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <stdexcept>

#include "common/config/system_config.h"
#include "common/control/sdre.h"
#include "common/math/riccati_error.h"
#include "services/contract/codes.h"

namespace quad::controller {

// A law and the request that chose it. Selections live inside their LawSet (no allocation when a
// swap is requested or picked up). `set`, `law` and `kind` never change; `request_id` is written
// by the supervisor only while the selection is free (see requestSwap), and read by the control
// path only while installing it.
struct ControlLoop::Selection {
  LawSet* set = nullptr;
  control::Controller* law = nullptr;
  control::ControllerKind kind = control::ControllerKind::kClassic;
  uint64_t request_id = 0;
};

// One weight set with both laws built. Two selections per law: one may be the active one (whose
// request_id the control path may be reading while it installs it) while the other is prepared
// for the next request to the same law and weights.
struct ControlLoop::LawSet {
  LawSet(uint32_t gen, const WeightDiagonals& w, const control::SdreWeights& weights,
         const model::QuadrotorParams& params, const control::AltitudeConfig& altitude,
         const math::CareOptions& options)
      : generation(gen),
        q_diag(w.first),
        r_diag(w.second),
        classic(params, weights, altitude, options),
        modified(params, weights, altitude, options) {
    for (int slot = 0; slot < 2; ++slot) {
      selections[0][slot] = {this, &classic, control::ControllerKind::kClassic, 0};
      selections[1][slot] = {this, &modified, control::ControllerKind::kModified, 0};
    }
  }
  LawSet(const LawSet&) = delete;
  LawSet& operator=(const LawSet&) = delete;

  Selection* select(control::ControllerKind kind, const Selection* avoid) {
    const int k = kind == control::ControllerKind::kClassic ? 0 : 1;
    return &selections[k][0] == avoid ? &selections[k][1] : &selections[k][0];
  }

  const uint32_t generation;
  const std::array<double, 6> q_diag;
  const std::array<double, 3> r_diag;
  control::ClassicSdre classic;
  control::ModifiedSdre modified;
  Selection selections[2][2];  // [classic, modified][slot]
};

namespace {

// Single-writer counters: a load and a store, no read-modify-write on the control path.
inline void bump(std::atomic<uint64_t>& c, uint64_t by = 1) {
  c.store(c.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
}

void copyError(const char* what, StepResult* out) {
  std::strncpy(out->error, what, sizeof out->error - 1);
  out->error[sizeof out->error - 1] = '\0';
}

}  // namespace

ControlLoop::ControlLoop(const model::QuadrotorParams& params,
                         const control::AltitudeConfig& altitude, control::ControllerKind initial,
                         const WeightDiagonals& weights, const control::LawAcceptance& acceptance,
                         math::CareOptions care_options)
    : params_(params), altitude_(altitude), acceptance_(acceptance), care_options_(care_options) {
  sets_.push_back(buildLawSet(0, weights));
  active_ = sets_.back()->select(initial, nullptr);
  known_active_ = active_;
  writeRecord({initial, 0, 0, false, 0});
}

ControlLoop::~ControlLoop() = default;

std::unique_ptr<ControlLoop::LawSet> ControlLoop::buildLawSet(uint32_t generation,
                                                              const WeightDiagonals& w) const {
  const std::string error = config::validateWeightDiagonals(w.first, w.second);
  if (!error.empty()) throw std::invalid_argument(error);
  auto set = std::make_unique<LawSet>(generation, w,
                                      config::weightsFromDiagonals(w.first, w.second), params_,
                                      altitude_, care_options_);
  // Both laws, before anyone can run them (the checks reset their per-run memory).
  control::requireLawFlies(set->classic, params_, acceptance_);
  control::requireLawFlies(set->modified, params_, acceptance_);
  return set;
}

// ---- control path ----

bool ControlLoop::step(uint64_t seq, const model::State& x, StepResult* out,
                       std::size_t writer) {
  bump(states_);
  writer = std::min(writer, kStateWriterSlots - 1);
  if (have_answer_ && writer == last_writer_ && seq == last_seq_ && x == last_x_) {
    // A resend of the cycle just answered (its control was lost or is still on its way): the
    // same answer again, with no solve, so the classic warm start and the swap boundary stay
    // those of the one cycle it is.
    *out = last_result_;
    out->switched = false;
    out->repeated = true;
    out->seq_anomaly = false;
    bump(repeats_);
    bump(controls_);
    return true;
  }
  have_answer_ = false;
  out->seq_anomaly = noteSeq(seq, writer);

  // The one read of the handover pointer this cycle. acq_rel: acquire the LawSet the supervisor
  // built; release so that the supervisor, seeing nullptr in its own exchange, knows every use of
  // the previous law (all earlier cycles) is over.
  Selection* const picked = pending_.exchange(nullptr, std::memory_order_acq_rel);
  out->switched = false;
  if (picked != nullptr) {
    // The classic law's warm start extrapolates from its last two solutions, which belong to an
    // older stretch of flight; start it cold (one cold solve at most).
    if (picked->kind == control::ControllerKind::kClassic) picked->law->reset();
    active_ = picked;
    since_valid_ = true;
    writeRecord({picked->kind, picked->set->generation, seq, true, picked->request_id});
    bump(swaps_applied_);
    out->switched = true;
  } else if (!since_valid_) {
    since_valid_ = true;
    writeRecord({active_->kind, active_->set->generation, seq, true, active_->request_id});
  }

  out->kind = active_->kind;
  out->generation = active_->set->generation;
  out->request_id = active_->request_id;
  out->error[0] = '\0';
  try {
    const control::ControlOutput o = active_->law->computeTimed(x);
    out->u = o.u;
    out->diagnostics = o.diagnostics;
    out->solve_time_ns = static_cast<int64_t>(std::llround(o.diagnostics.solve_time_s * 1e9));
    if (!o.u.allFinite()) copyError("the law produced a non-finite control", out);
  } catch (const std::exception& e) {
    // math::RiccatiError (no acceptable solution), std::invalid_argument (non-finite state), or
    // anything else: never let it escape into the middleware's thread.
    copyError(e.what(), out);
  }
  out->repeated = false;
  if (out->error[0] != '\0') {
    bump(failures_);
    return false;
  }
  last_x_ = x;
  last_result_ = *out;
  have_answer_ = true;
  bump(controls_);
  return true;
}

bool ControlLoop::noteSeq(uint64_t seq, std::size_t writer) {
  WriterSeq& w = writer_seqs_[writer];
  bool anomaly = false;
  // States of another writer interleaved with the plant's keep the warm start: it is only the
  // first guess of the Newton-Kleinman iteration, which falls back to the cold solve when it
  // does not converge; a restart on every change of writer would make every step cold.
  if (w.have && seq > w.last) {
    const uint64_t step = seq - w.last;
    if (step > contract::kMaxSeqGap) {
      bump(seq_jumps_);
      anomaly = true;
    } else if (step > 1) {
      bump(seq_gaps_, step - 1);
    }
  } else if (w.have && seq < w.last) {
    bump(seq_regressions_);
    anomaly = true;
    // The writer whose flight the warm start follows starts a new run: the warm start belongs
    // to the old flight. Another writer going back (a replay, a hostile participant) leaves it.
    if (writer == last_writer_) active_->law->reset();
  } else if (!w.have && seq == 0) {
    // A writer new to its slot starts at state 0: a new plant run, the warm start follows it.
    active_->law->reset();
  }
  w.have = true;
  w.last = seq;
  last_writer_ = writer;
  last_seq_ = seq;
  return anomaly;
}

bool ControlLoop::countRejectedState(std::optional<uint64_t> seq, std::size_t writer) {
  bump(states_);
  bump(rejected_);
  if (!seq) return false;
  have_answer_ = false;  // whatever comes next is answered afresh
  return noteSeq(*seq, std::min(writer, kStateWriterSlots - 1));
}

void ControlLoop::forgetWriter(std::size_t writer) {
  writer_seqs_[std::min(writer, kStateWriterSlots - 1)] = WriterSeq{};
}

// A seqlock without fences (ThreadSanitizer does not model atomic_thread_fence): the field
// stores are releases, so a reader that sees any new field value also sees the odd version
// written before it; the field loads are acquires, so the second version load cannot move ahead
// of them. Equal even versions around the loads thus mean no write overlapped them.
void ControlLoop::writeRecord(const Record& r) {
  const uint32_t v = record_version_.load(std::memory_order_relaxed);
  record_version_.store(v + 1, std::memory_order_relaxed);  // odd: being written
  record_kind_.store(static_cast<int>(r.kind), std::memory_order_release);
  record_generation_.store(r.generation, std::memory_order_release);
  record_since_seq_.store(r.since_seq, std::memory_order_release);
  record_since_valid_.store(r.since_valid, std::memory_order_release);
  record_request_id_.store(r.request_id, std::memory_order_release);
  record_version_.store(v + 2, std::memory_order_release);
}

ControlLoop::Record ControlLoop::readRecord() const {
  while (true) {
    const uint32_t v1 = record_version_.load(std::memory_order_acquire);
    Record r{static_cast<control::ControllerKind>(record_kind_.load(std::memory_order_acquire)),
             record_generation_.load(std::memory_order_acquire),
             record_since_seq_.load(std::memory_order_acquire),
             record_since_valid_.load(std::memory_order_acquire),
             record_request_id_.load(std::memory_order_acquire)};
    const uint32_t v2 = record_version_.load(std::memory_order_relaxed);
    if (v1 == v2 && (v1 & 1u) == 0) return r;
  }
}

// ---- supervisor path ----

SwapOutcome ControlLoop::requestSwap(uint64_t request_id, const std::string& controller,
                                     const std::optional<WeightDiagonals>& weights) {
  std::lock_guard<std::mutex> lock(mutex_);
  SwapOutcome outcome;
  auto reject = [&](const std::string& message) {
    swaps_rejected_.fetch_add(1, std::memory_order_relaxed);
    outcome.result = SwapOutcome::Result::kRejected;
    outcome.message = message;
    return outcome;
  };

  // 1. Validate everything before touching any shared state: a rejection leaves the running law
  //    and any pending request as they are.
  control::ControllerKind kind = control::ControllerKind::kClassic;
  try {
    kind = control::controllerKindFromString(controller);
  } catch (const std::invalid_argument&) {
    return reject("unknown controller '" + controller + "'; allowed: classic, modified");
  }
  std::unique_ptr<LawSet> built;
  if (weights) {
    try {  // buildLawSet validates the weights first (std::invalid_argument)
      built = buildLawSet(next_generation_, *weights);
    } catch (const control::LawCheckError& e) {
      return reject(std::string("the weights cannot fly: ") + e.what());
    } catch (const math::RiccatiError& e) {
      return reject(std::string("the weights give no usable control law: ") + e.what());
    } catch (const std::invalid_argument& e) {
      return reject(std::string("invalid weights: ") + e.what());
    }
    ++next_generation_;
  }

  // 2. Take back the pending selection, if the control path has not installed it yet. If it has
  //    (nullptr comes back), it is the one running now; the acq_rel exchange, reading the control
  //    path's own exchange, also orders all its use of the law before it ahead of what follows.
  Selection* const unseen = pending_.exchange(nullptr, std::memory_order_acq_rel);
  if (unseen != nullptr) {
    outcome.superseded = true;
    outcome.superseded_request_id = unseen->request_id;
  } else if (outstanding_ != nullptr) {
    known_active_ = outstanding_;
  }
  outstanding_ = nullptr;
  // From here until the store below the control path cannot install anything: known_active_ is
  // what it runs (or is installing right now, possibly reading known_active_->request_id).

  // 3. Prepare a selection that is not the active one (so its request_id is free to write) and
  //    hand it over. Without weights the target law keeps the running law's weights.
  LawSet* target = known_active_->set;
  if (built) {
    sets_.push_back(std::move(built));
    target = sets_.back().get();
  }
  Selection* const next = target->select(kind, known_active_);
  next->request_id = request_id;
  outstanding_ = next;
  pending_.store(next, std::memory_order_release);

  collectLawSets(readRecord().generation);

  outcome.result = SwapOutcome::Result::kPending;
  outcome.kind = kind;
  outcome.generation = target->generation;
  outcome.message = std::string("accepted: ") + control::toString(kind) + " (weight generation " +
                    std::to_string(target->generation) + "), takes effect at the next state";
  return outcome;
}

// A LawSet may be freed when the control path can no longer reach it:
//  * not known_active_'s: that is the law running, or being installed right now;
//  * not outstanding_'s: pending_ may hold it, and the control path may take it at any moment;
//  * not the one the published record names: the record can lag behind known_active_ by one
//    install (the control path has taken a selection but not yet written the record), and
//    status() looks the record's generation up to report its weights.
// Anything else was superseded before it applied, or was replaced by a later install that the
// supervisor has seen through its own exchange (which orders the control path's last use of it
// before the delete). There is no need to keep "the newest" set beyond these: a request without
// weights takes the running law's weights, and a superseded request never takes effect.
void ControlLoop::collectLawSets(uint32_t recorded_generation) {
  sets_.erase(std::remove_if(sets_.begin(), sets_.end(),
                             [&](const std::unique_ptr<LawSet>& s) {
                               return s.get() != known_active_->set &&
                                      (outstanding_ == nullptr || s.get() != outstanding_->set) &&
                                      s->generation != recorded_generation;
                             }),
              sets_.end());
}

ControlLoopStatus ControlLoop::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const Record r = readRecord();
  ControlLoopStatus s;
  s.active = r.kind;
  s.generation = r.generation;
  s.active_since_seq = r.since_seq;
  s.active_since_valid = r.since_valid;
  s.applied_request_id = r.request_id;
  // The recorded generation's set is alive: collectLawSets never frees it, and the control path
  // only ever records a set that is known_active_ or outstanding_ (both kept).
  for (const auto& set : sets_) {
    if (set->generation == r.generation) {
      s.q_diag = set->q_diag;
      s.r_diag = set->r_diag;
    }
  }
  s.states = states_.load(std::memory_order_relaxed);
  s.states_rejected = rejected_.load(std::memory_order_relaxed);
  s.controls = controls_.load(std::memory_order_relaxed);
  s.repeats = repeats_.load(std::memory_order_relaxed);
  s.solve_failures = failures_.load(std::memory_order_relaxed);
  s.seq_gaps = seq_gaps_.load(std::memory_order_relaxed);
  s.seq_jumps = seq_jumps_.load(std::memory_order_relaxed);
  s.seq_regressions = seq_regressions_.load(std::memory_order_relaxed);
  s.swaps_applied = swaps_applied_.load(std::memory_order_relaxed);
  s.swaps_rejected = swaps_rejected_.load(std::memory_order_relaxed);
  return s;
}

std::size_t ControlLoop::lawSetsHeld() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return sets_.size();
}

}  // namespace quad::controller
