#include "common/control/sdre.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/math/pinv.h"

namespace quad::control {

void validate(const SdreWeights& w) {
  if (!w.q.allFinite() || !w.r.allFinite()) {
    throw std::invalid_argument("SDRE weights: Q and R must be finite");
  }
  if ((w.q - w.q.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, w.q.norm())) {
    throw std::invalid_argument("SDRE weights: Q must be symmetric");
  }
  if ((w.r - w.r.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, w.r.norm())) {
    throw std::invalid_argument("SDRE weights: R must be symmetric");
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> qe(w.q);
  if (qe.eigenvalues().minCoeff() < -1e-12 * std::max(1.0, w.q.norm())) {
    throw std::invalid_argument(
        "SDRE weights: Q must be positive semidefinite (smallest "
        "eigenvalue " +
        std::to_string(qe.eigenvalues().minCoeff()) + ")");
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> re(w.r);
  if (!(re.eigenvalues().minCoeff() > 0.0)) {
    throw std::invalid_argument(
        "SDRE weights: R must be positive definite (smallest "
        "eigenvalue " +
        std::to_string(re.eigenvalues().minCoeff()) + ")");
  }
}

// ---------------------------------------------------------------------------- classic

ClassicSdre::ClassicSdre(const model::QuadrotorParams& params, const SdreWeights& weights,
                         const AltitudeConfig& altitude, math::CareOptions options)
    : sdc_(params), weights_(weights), altitude_(params, altitude), solver_(options) {
  validate(weights_);
  prepared_ = solver_.prepare(sdc_.b(), weights_.q, weights_.r);
}

ControllabilityReport ClassicSdre::controllabilityAt(const model::State& x) const {
  return controllability(sdc_.a(model::AttitudeSdc::attitude(x)), sdc_.b());
}

void ClassicSdre::computeLaw(const model::State& x, ControlOutput* out) {
  const model::AttitudeState xi = model::AttitudeSdc::attitude(x);
  const model::AttitudeMatrix a = sdc_.a(xi);
  math::CareResult<6, 3> sol;
  if (history_ == 0) {
    sol = solver_.solve(a, prepared_);
  } else {
    const model::AttitudeMatrix guess =
        history_ == 2 ? model::AttitudeMatrix(2.0 * previous_ - before_previous_) : previous_;
    sol = solver_.solveFrom(a, prepared_, guess, &warm_);
  }
  before_previous_ = previous_;
  previous_ = sol.x;
  // A cold solve (first step, or a fallback) restarts the extrapolation.
  history_ = sol.warm_started ? std::min(history_ + 1, 2) : 1;
  out->u(0) = altitude_.thrust(x, &out->diagnostics.thrust_saturated);
  out->u.tail<3>() = -sol.k * xi;
  out->diagnostics.riccati_residual = sol.relative_residual;
  out->diagnostics.newton_iterations = sol.newton_iterations;
  out->diagnostics.sign_iterations = sol.sign_iterations;
  out->diagnostics.warm_started = sol.warm_started;
}

// ---------------------------------------------------------------------------- modified

ModifiedSdre::ModifiedSdre(const model::QuadrotorParams& params, const SdreWeights& weights,
                           const AltitudeConfig& altitude, math::CareOptions options)
    : sdc_(params), altitude_(params, altitude) {
  validate(weights);
  const math::CareResult<6, 3> sol =
      math::CareSolver<6, 3>(options).solve(sdc_.a1(), sdc_.b(), weights.q, weights.r);
  k1_ = sol.x;
  const Eigen::Matrix<double, 3, 6> rinv_bt = weights.r.llt().solve(sdc_.b().transpose());
  const model::AttitudeMatrix s = sdc_.b() * rinv_bt;
  s_pinv_ = math::pseudoInverse(s);
  unmatched_ = model::AttitudeMatrix::Identity() - s * s_pinv_;
  gain_k1_ = rinv_bt * k1_;
  gain_k2_ = rinv_bt * s_pinv_;
  model::AttitudeMatrix unmatched_parts[6];
  for (int k = 0; k < 6; ++k) {
    unmatched_parts[k] = unmatched_ * sdc_.a2(model::AttitudeState::Unit(k));
  }
  for (int k = 0; k < 6; ++k) {
    for (int l = 0; l < 6; ++l) {
      cancellation_gram_(k, l) = unmatched_parts[k].cwiseProduct(unmatched_parts[l]).sum();
    }
  }

  report_.riccati_residual = sol.relative_residual;
  report_.closed_loop_eigenvalues =
      Eigen::EigenSolver<model::AttitudeMatrix>(sdc_.a1() - s * k1_, false).eigenvalues();
  const Eigen::SelfAdjointEigenSolver<model::AttitudeMatrix> k1_eig(k1_);
  report_.k1 = k1_eig.eigenvalues().cwiseAbs().minCoeff();
  report_.k2 = k1_eig.eigenvalues().cwiseAbs().maxCoeff();
  const model::AttitudeMatrix decay = k1_ * s * k1_ + weights.q;
  const Eigen::SelfAdjointEigenSolver<model::AttitudeMatrix> decay_eig(0.5 *
                                                                       (decay + decay.transpose()));
  report_.k3 = decay_eig.eigenvalues().cwiseAbs().minCoeff();
}

model::AttitudeMatrix ModifiedSdre::k2(const model::State& x) const {
  return s_pinv_ * sdc_.a2(model::AttitudeSdc::attitude(x));
}

double ModifiedSdre::cancellationResidual(const model::State& x) const {
  return (unmatched_ * sdc_.a2(model::AttitudeSdc::attitude(x))).norm();
}

void ModifiedSdre::computeLaw(const model::State& x, ControlOutput* out) {
  const model::AttitudeState xi = model::AttitudeSdc::attitude(x);
  // (K1 + K2(x)) x_I with K2(x) x_I = S^+ (A2(x) x_I): the same product as eq. (42), grouped so
  // that no 6 x 6 matrix is formed.
  out->u(0) = altitude_.thrust(x, &out->diagnostics.thrust_saturated);
  out->u.tail<3>() = -gain_k1_ * xi - gain_k2_ * sdc_.a2Times(xi);
  out->diagnostics.riccati_residual = report_.riccati_residual;
  // ||(I - P_B) A2(x)||_F, kept general (it would show an unmatched nonlinearity of another
  // model with A2 linear in x_I); the quadratic form is negative only by rounding.
  out->diagnostics.cancellation_residual =
      std::sqrt(std::max(0.0, xi.dot(cancellation_gram_ * xi)));
}

}  // namespace quad::control
