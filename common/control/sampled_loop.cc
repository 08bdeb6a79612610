#include "common/control/sampled_loop.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unsupported/Eigen/MatrixFunctions>

namespace quad::control {

namespace {

constexpr int kN = kRegulatedStates;
constexpr int kM = 4;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

template <typename Matrix>
double spectralRadius(const Matrix& m) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(m), false)
      .eigenvalues()
      .cwiseAbs()
      .maxCoeff();
}

}  // namespace

SampledLoopCheck checkSampledLoop(Controller& law, const model::QuadrotorParams& params,
                                  const SampledLoopOptions& options) {
  if (!(std::isfinite(options.rate_hz) && options.rate_hz > 0.0)) {
    throw std::invalid_argument("checkSampledLoop: rate_hz = " + num(options.rate_hz) +
                                ": must be finite and > 0 [Hz]");
  }
  if (!(options.min_decay_fraction > 0.0 && options.min_decay_fraction <= 1.0)) {
    throw std::invalid_argument("checkSampledLoop: min_decay_fraction = " +
                                num(options.min_decay_fraction) + ": must be in (0, 1]");
  }
  if (!(std::isfinite(options.step) && options.step > 0.0)) {
    throw std::invalid_argument("checkSampledLoop: step = " + num(options.step) +
                                ": must be finite and > 0");
  }
  const model::Quadrotor plant(params, model::ActuatorModel::kIdeal);  // validates params
  const double h = options.step;
  const model::State hover_x = model::State::Zero();
  const model::Input hover_u(params.m * params.g, 0.0, 0.0, 0.0);

  SampledLoopCheck out;
  out.period_s = 1.0 / options.rate_hz;
  // A and K by central differences over the regulated states; B over the inputs.
  for (int j = 0; j < kN; ++j) {
    model::State plus = hover_x, minus = hover_x;
    plus(kFirstRegulatedState + j) += h;
    minus(kFirstRegulatedState + j) -= h;
    const model::State df = plant.derivative(plus, hover_u, 0.0) -
                            plant.derivative(minus, hover_u, 0.0);
    out.a.col(j) = df.segment<kN>(kFirstRegulatedState) / (2.0 * h);
    const model::Input du = law.compute(plus).u - law.compute(minus).u;
    out.k.col(j) = -du / (2.0 * h);
  }
  law.reset();
  for (int j = 0; j < kM; ++j) {
    model::Input plus = hover_u, minus = hover_u;
    plus(j) += h;
    minus(j) -= h;
    const model::State df = plant.derivative(hover_x, plus, 0.0) -
                            plant.derivative(hover_x, minus, 0.0);
    out.b.col(j) = df.segment<kN>(kFirstRegulatedState) / (2.0 * h);
  }

  const Eigen::Matrix<double, kN, kN> closed = out.a - out.b * out.k;
  out.continuous_decay_per_s =
      -Eigen::EigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(closed), false)
           .eigenvalues()
           .real()
           .maxCoeff();

  // Zero-order hold: exp([A B; 0 0] T) = [Phi Gamma; 0 I].
  Eigen::Matrix<double, kN + kM, kN + kM> aug = Eigen::Matrix<double, kN + kM, kN + kM>::Zero();
  aug.topLeftCorner<kN, kN>() = out.a * out.period_s;
  aug.topRightCorner<kN, kM>() = out.b * out.period_s;
  const Eigen::Matrix<double, kN + kM, kN + kM> e = aug.exp();
  const Eigen::Matrix<double, kN, kN> phi = e.topLeftCorner<kN, kN>();
  const Eigen::Matrix<double, kN, kM> gamma = e.topRightCorner<kN, kM>();

  out.rho_no_delay = spectralRadius(Eigen::Matrix<double, kN, kN>(phi - gamma * out.k));
  Eigen::Matrix<double, kN + kM, kN + kM> delayed = Eigen::Matrix<double, kN + kM, kN + kM>::Zero();
  delayed.topLeftCorner<kN, kN>() = phi;
  delayed.topRightCorner<kN, kM>() = gamma;
  delayed.bottomLeftCorner<kM, kN>() = -out.k;
  out.rho_one_delay = spectralRadius(delayed);

  const double rho = std::max(out.rho_no_delay, out.rho_one_delay);
  out.sampled_decay_per_s = -std::log(rho) / out.period_s;
  out.rho_limit =
      std::exp(-options.min_decay_fraction * out.continuous_decay_per_s * out.period_s);
  const bool finite = out.k.allFinite() && std::isfinite(rho) &&
                      std::isfinite(out.continuous_decay_per_s);
  out.accepted = finite && out.continuous_decay_per_s > 0.0 && rho <= out.rho_limit;
  if (out.accepted) return out;

  const std::string where = "at " + num(options.rate_hz) + " Hz (T = " + num(out.period_s) +
                            " s, zero-order hold, up to one period of delay) the sampled loop";
  if (!finite) {
    out.reason = where + " cannot be evaluated: the linearised gain or its eigenvalues are not "
                         "finite";
  } else if (!(out.continuous_decay_per_s > 0.0)) {
    out.reason = "the law's continuous loop is not stable at hover (decay rate " +
                 num(out.continuous_decay_per_s) + " 1/s)";
  } else {
    const std::string radius = "spectral radius " + num(rho) + " (" +
                               (out.rho_one_delay >= out.rho_no_delay ? "with" : "without") +
                               " the delay)";
    const std::string need = "must be <= exp(-" + num(options.min_decay_fraction) +
                             " * sigma_c * T) = " + num(out.rho_limit) +
                             ", sigma_c = " + num(out.continuous_decay_per_s) +
                             " 1/s the continuous loop's decay rate";
    if (rho >= 1.0) {
      out.reason = where + " is unstable: " + radius + " >= 1 (a perturbation grows by a factor " +
                   num(rho) + " per period); it " + need +
                   "; lower q or raise r, or raise loop.rate_hz";
    } else {
      out.reason = where + " is too weakly damped: " + radius + " decays at " +
                   num(out.sampled_decay_per_s) + " 1/s; it " + need +
                   "; lower q or raise r, or raise loop.rate_hz";
    }
  }
  return out;
}

std::string checkInitialControl(Controller& law, const model::State& x0) {
  const model::Input u = law.compute(x0).u;
  law.reset();
  static constexpr const char* kNames[4] = {"u1", "u2", "u3", "u4"};
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(u(i))) {
      return std::string("the control from the initial state has ") + kNames[i] + " = " +
             num(u(i)) + ": must be finite";
    }
    if (std::abs(u(i)) > model::kMaxAbsCommand) {
      return std::string("the control from the initial state has ") + kNames[i] + " = " +
             num(u(i)) + ": beyond the plant's limit |u_i| <= " + num(model::kMaxAbsCommand) +
             " (the plant would reject every control); lower q or raise r";
    }
  }
  if (u(0) < 0.0) {
    return "the control from the initial state has u1 = " + num(u(0)) +
           ": the plant requires u1 >= 0 [N]";
  }
  return "";
}

void requireLawFlies(Controller& law, const model::QuadrotorParams& params,
                     const LawAcceptance& acceptance) {
  if (!acceptance.x0.allFinite()) {
    throw std::invalid_argument("requireLawFlies: x0 must be finite");
  }
  SampledLoopOptions options;
  options.rate_hz = acceptance.rate_hz;
  options.min_decay_fraction = acceptance.min_decay_fraction;
  const SampledLoopCheck loop = checkSampledLoop(law, params, options);
  if (!loop.accepted) {
    throw LawCheckError(std::string(law.name()) + " law: " + loop.reason);
  }
  const std::string control = checkInitialControl(law, acceptance.x0);
  if (!control.empty()) throw LawCheckError(std::string(law.name()) + " law: " + control);
}

}  // namespace quad::control
