#include "common/control/delay_margin.h"

#include <Eigen/LU>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

namespace quad::control {

namespace {

constexpr double kPi = 3.14159265358979323846;

using Complex = std::complex<double>;

/// L_i(exp(j theta)) for the loop broken at channel i (theta = w T).
class ReturnRatio {
 public:
  ReturnRatio(const Eigen::MatrixXd& phi, const Eigen::MatrixXd& gamma, const Eigen::MatrixXd& k,
              int i)
      : a_(phi - gamma * k + gamma.col(i) * k.row(i)), g_(gamma.col(i)), k_(k.row(i)) {}

  Complex operator()(double theta) const {
    const long n = a_.rows();
    const Complex z = std::polar(1.0, theta);
    Eigen::MatrixXcd m = -a_.cast<Complex>();
    m.diagonal().array() += z;
    const Eigen::VectorXcd x = m.partialPivLu().solve(g_.cast<Complex>());
    Complex out = 0.0;
    for (long j = 0; j < n; ++j) out += k_(j) * x(j);
    return out;
  }

 private:
  Eigen::MatrixXd a_;
  Eigen::VectorXd g_;
  Eigen::RowVectorXd k_;
};

double wrapPi(double angle) {
  double a = std::remainder(angle, 2.0 * kPi);  // in [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

}  // namespace

void zeroOrderHold(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double period_s,
                   Eigen::MatrixXd* phi, Eigen::MatrixXd* gamma) {
  if (a.rows() != a.cols() || b.rows() != a.rows()) {
    throw std::invalid_argument("zeroOrderHold: a must be n x n and b n x m");
  }
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("zeroOrderHold: period_s must be finite and > 0 [s]");
  }
  const long n = a.rows(), m = b.cols();
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = a * period_s;
  aug.topRightCorner(n, m) = b * period_s;
  const Eigen::MatrixXd e = aug.exp();
  *phi = e.topLeftCorner(n, n);
  *gamma = e.topRightCorner(n, m);
}

std::vector<ChannelMargin> discreteLoopMargins(const Eigen::MatrixXd& phi,
                                               const Eigen::MatrixXd& gamma,
                                               const Eigen::MatrixXd& k, double period_s,
                                               int grid_points) {
  const long n = phi.rows(), m = gamma.cols();
  if (phi.cols() != n || gamma.rows() != n || k.rows() != m || k.cols() != n || n == 0 || m == 0) {
    throw std::invalid_argument("discreteLoopMargins: phi must be n x n, gamma n x m, k m x n");
  }
  if (!phi.allFinite() || !gamma.allFinite() || !k.allFinite()) {
    throw std::invalid_argument("discreteLoopMargins: phi, gamma and k must be finite");
  }
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("discreteLoopMargins: period_s must be finite and > 0 [s]");
  }
  if (grid_points < 100 || grid_points > 1000000) {
    throw std::invalid_argument("discreteLoopMargins: grid_points = " +
                                std::to_string(grid_points) + ": must be in [100, 1e6]");
  }
  std::vector<ChannelMargin> out(static_cast<std::size_t>(m));
  const double log_lo = std::log(1e-6 * kPi), log_hi = std::log(kPi);
  for (long i = 0; i < m; ++i) {
    const ReturnRatio l(phi, gamma, k, static_cast<int>(i));
    const auto excess = [&](double theta) { return std::abs(l(theta)) - 1.0; };
    ChannelMargin& c = out[static_cast<std::size_t>(i)];
    double prev_theta = std::exp(log_lo);
    double prev = excess(prev_theta);
    for (int g = 1; g < grid_points; ++g) {
      const double theta =
          g + 1 == grid_points
              ? kPi
              : std::exp(log_lo + (log_hi - log_lo) * static_cast<double>(g) / (grid_points - 1));
      const double cur = excess(theta);
      if ((prev > 0.0) != (cur > 0.0)) {
        double lo = prev_theta, hi = theta;  // excess changes sign in [lo, hi]
        const bool lo_above = prev > 0.0;
        while (hi - lo > 1e-12 * hi) {
          const double mid = 0.5 * (lo + hi);
          if ((excess(mid) > 0.0) == lo_above) {
            lo = mid;
          } else {
            hi = mid;
          }
        }
        const double theta_c = 0.5 * (lo + hi);
        const double pm = wrapPi(std::arg(l(theta_c)) + kPi);
        const double w = theta_c / period_s;
        const double tau = pm / w;
        ++c.crossings;
        if (!c.crosses || tau < c.delay_margin_s) {
          c.crosses = true;
          c.crossover_rad_s = w;
          c.phase_margin_rad = pm;
          c.delay_margin_s = tau;
          c.delay_margin_periods = pm / theta_c;
        }
      }
      prev = cur;
      prev_theta = theta;
    }
    if (c.crosses) {
      c.critical_delay_periods = c.delay_margin_periods <= 0.0
                                     ? 0
                                     : static_cast<long>(std::floor(c.delay_margin_periods)) + 1;
    }
  }
  return out;
}

LawDelayMargin lawDelayMargin(Controller& law, const model::QuadrotorParams& params,
                              const DelayMarginOptions& options) {
  SampledLoopOptions sampled;
  sampled.rate_hz = options.rate_hz;  // validated by checkSampledLoop
  const SampledLoopCheck loop = checkSampledLoop(law, params, sampled);
  Eigen::MatrixXd phi, gamma;
  zeroOrderHold(loop.a, loop.b, loop.period_s, &phi, &gamma);
  const std::vector<ChannelMargin> channels =
      discreteLoopMargins(phi, gamma, loop.k, loop.period_s, options.grid_points);
  LawDelayMargin out;
  out.period_s = loop.period_s;
  for (int i = 0; i < 4; ++i) out.channels[static_cast<std::size_t>(i)] = channels[i];
  for (int i = 1; i < 4; ++i) {
    if (out.attitude_channel < 0 ||
        channels[i].delay_margin_periods < out.attitude_margin_periods) {
      out.attitude_margin_periods = channels[i].delay_margin_periods;
      out.attitude_channel = i;
    }
  }
  return out;
}

}  // namespace quad::control
