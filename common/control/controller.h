#pragma once

#include <limits>
#include <string>

#include "common/model/quadrotor.h"

namespace quad::control {

enum class ControllerKind { kClassic, kModified };

const char* toString(ControllerKind kind);
/// Parses "classic" or "modified"; throws std::invalid_argument naming the allowed values.
ControllerKind controllerKindFromString(const std::string& name);

/// Per-step diagnostics of a control computation.
struct ControlDiagnostics {
  /// Steady-clock time of the law's computation [s], set by computeTimed(); 0 from compute().
  double solve_time_s = 0.0;
  /// Relative residual of the Riccati equation behind this step's gain (classic: solved this
  /// step; modified: the constant ARE of eq. (40), solved at construction).
  double riccati_residual = 0.0;
  int newton_iterations = 0;  ///< Lyapunov solves this step (classic)
  int sign_iterations = 0;    ///< matrix-sign iterations this step (classic cold solves)
  bool warm_started = false;  ///< classic: Newton-Kleinman from the previous step sufficed
  /// Modified: ||(I - P_B) A2(x)||_F, the part of A2(x) the pseudoinverse cannot cancel (zero
  /// when the nonlinearity is matched, as for this quadrotor). NaN for classic.
  double cancellation_residual = std::numeric_limits<double>::quiet_NaN();
  bool thrust_saturated = false;  ///< altitude channel clamped u1 (or tilt beyond its floor)
};

struct ControlOutput {
  model::Input u = model::Input::Zero();  ///< commanded [u1 u2 u3 u4] of eq. (71)
  ControlDiagnostics diagnostics;
};

/// State in, control out. compute() validates the state and runs the law; implementations
/// provide computeLaw(). computeTimed() also times it. Not thread-safe: one instance per control
/// loop.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual ControllerKind kind() const = 0;
  const char* name() const { return toString(kind()); }

  /// @pre  x finite (full 12-state vector of eq. (75)).
  /// @throws std::invalid_argument if x holds NaN or inf; math::RiccatiError if the Riccati
  ///         equation has no acceptable solution at x (never returns a NaN control).
  ControlOutput compute(const model::State& x);
  /// compute() with diagnostics.solve_time_s set to its steady-clock duration. The two clock
  /// reads cost about as much as a whole modified step (docs/benchmarks.md), so the step's own
  /// cost is compute()'s; the control loop and the offline simulation, which report the time,
  /// call this.
  ControlOutput computeTimed(const model::State& x);

  /// Forgets per-run memory (the classic law's warm start). The next compute() starts cold.
  virtual void reset() {}

 protected:
  virtual void computeLaw(const model::State& x, ControlOutput* out) = 0;
};

}  // namespace quad::control
