#include "common/control/diagnostics.h"

#include <Eigen/SVD>

namespace quad::control {

ControllabilityReport controllability(const model::AttitudeMatrix& a,
                                      const model::AttitudeInputMatrix& b) {
  Eigen::Matrix<double, 6, 18> w;
  model::AttitudeInputMatrix block = b;
  for (int i = 0; i < 6; ++i) {
    w.middleCols<3>(3 * i) = block;
    block = a * block;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(w);
  ControllabilityReport report;
  const Eigen::VectorXd& s = svd.singularValues();
  report.sigma_max = s(0);
  report.sigma_min = s(5);
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    if (s(i) > 1e-10 * s(0)) ++report.rank;
  }
  return report;
}

}  // namespace quad::control
