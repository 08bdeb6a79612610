#pragma once

#include <Eigen/Core>
#include <complex>

#include "common/control/altitude.h"
#include "common/control/controller.h"
#include "common/control/diagnostics.h"
#include "common/control/weights.h"
#include "common/math/care.h"
#include "common/model/attitude_sdc.h"

namespace quad::control {

/// Classic SDRE, eqs. (15)-(17): at every step A(x_I) of eq. (79) is rebuilt and the
/// state-dependent Riccati equation A'K + KA - K B R^-1 B' K + Q = 0 is solved, u_I =
/// -R^-1 B' K(x) x_I. The solve is warm-started (Newton-Kleinman corrections, with the Lyapunov
/// factorization kept across steps: CareSolver::WarmState) from the linear extrapolation
/// 2 K_{k-1} - K_{k-2} of the last two steps' solutions (from K_{k-1} alone after a cold start),
/// and falls back to the cold Hamiltonian solve when that does not converge. Every step's K has a
/// relative residual within CareOptions::residual_tolerance and a certified stable closed loop;
/// the warm start only changes how fast the equation is solved, not its solution (to that
/// tolerance). u1 comes from the altitude channel. No heap allocation on the warm path.
class ClassicSdre final : public Controller {
 public:
  /// @throws std::invalid_argument on invalid weights, parameters or altitude config.
  ClassicSdre(const model::QuadrotorParams& params, const SdreWeights& weights,
              const AltitudeConfig& altitude, math::CareOptions options = {});

  ControllerKind kind() const override { return ControllerKind::kClassic; }
  void reset() override {
    history_ = 0;
    warm_.clear();
  }
  const model::AttitudeSdc& sdc() const { return sdc_; }
  /// Eq. (23) at state x: W(x) = [B, A(x)B, ..., A(x)^5 B].
  ControllabilityReport controllabilityAt(const model::State& x) const;

 private:
  void computeLaw(const model::State& x, ControlOutput* out) override;

  model::AttitudeSdc sdc_;
  SdreWeights weights_;
  AltitudeChannel altitude_;
  math::CareSolver<6, 3> solver_;
  math::CareSolver<6, 3>::Prepared prepared_;  ///< B, Q, R checked and factorized once
  math::CareSolver<6, 3>::WarmState warm_;     ///< Lyapunov factorization kept across steps
  model::AttitudeMatrix previous_;         ///< K at the last step
  model::AttitudeMatrix before_previous_;  ///< K at the step before
  int history_ = 0;                        ///< how many of the two are valid (0, 1, 2)
};

/// The stability report of section 4 for the modified law.
struct ModifiedSdreReport {
  /// eig(A1 - B R^-1 B' K1): the closed loop is exactly linear with this matrix when A2(x) is
  /// fully cancelled (eq. (56)).
  Eigen::Matrix<std::complex<double>, 6, 1> closed_loop_eigenvalues;
  double k1 = 0.0;                ///< inf sigma(K1), eq. (59)
  double k2 = 0.0;                ///< sup sigma(K1), eq. (60)
  double k3 = 0.0;                ///< inf sigma(K1 B R^-1 B' K1 + Q), eq. (65)
  double riccati_residual = 0.0;  ///< relative residual of the ARE (40)
};

/// Modified SDRE, eqs. (40)-(42): K1 solves the ARE of A1 once, at construction; at every step
/// K2(x) = [B R^-1 B']^+ A2(x) (eq. (36); the pseudoinverse is constant and computed once) and
/// u_I = -R^-1 B' (K1 + K2(x)) x_I, evaluated as -R^-1 B' K1 x_I - R^-1 B' S^+ (A2(x_I) x_I).
/// u1 comes from the altitude channel. No heap allocation in compute().
class ModifiedSdre final : public Controller {
 public:
  /// @throws std::invalid_argument on invalid weights, parameters or altitude config;
  ///         math::RiccatiError if the ARE of A1 cannot be solved.
  ModifiedSdre(const model::QuadrotorParams& params, const SdreWeights& weights,
               const AltitudeConfig& altitude, math::CareOptions options = {});

  ControllerKind kind() const override { return ControllerKind::kModified; }
  const model::AttitudeSdc& sdc() const { return sdc_; }
  const ModifiedSdreReport& report() const { return report_; }
  const model::AttitudeMatrix& k1() const { return k1_; }
  /// K2(x) of eq. (36).
  model::AttitudeMatrix k2(const model::State& x) const;
  /// ||(I - P_B) A2(x)||_F with P_B = S S^+ the projector onto range(B R^-1 B'), from the
  /// matrix itself.
  double cancellationResidual(const model::State& x) const;

 private:
  void computeLaw(const model::State& x, ControlOutput* out) override;

  model::AttitudeSdc sdc_;
  AltitudeChannel altitude_;
  model::AttitudeMatrix k1_;
  model::AttitudeMatrix s_pinv_;         ///< [B R^-1 B']^+
  model::AttitudeMatrix unmatched_;      ///< I - S S^+
  Eigen::Matrix<double, 3, 6> gain_k1_;  ///< R^-1 B' K1
  Eigen::Matrix<double, 3, 6> gain_k2_;  ///< R^-1 B' S^+ (so that u_I = -gain_k1 x - gain_k2 A2 x)
  /// G(k, l) = <(I - P_B) A2(e_k), (I - P_B) A2(e_l)>_F: since A2 is linear in x_I,
  /// ||(I - P_B) A2(x_I)||_F^2 = x_I' G x_I (the per-step diagnostic, without a 6 x 6 product).
  model::AttitudeMatrix cancellation_gram_;
  ModifiedSdreReport report_;
};

}  // namespace quad::control
