#include "services/experiment/experiment_output.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace quad::experiment {

void writeCsv(const std::string& path, const sim::Trajectory& traj) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
  f << "t";
  for (int i = 1; i <= 12; ++i) f << ",x" << i;
  for (int i = 1; i <= 4; ++i) f << ",u" << i;
  f << "\n";
  char buf[64];
  for (std::size_t k = 0; k < traj.t.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.12g", traj.t[k]);  // steps <= 1e6: dt/t >= 1e-6
    f << buf;
    for (int i = 0; i < 12; ++i) {
      std::snprintf(buf, sizeof buf, ",%.17g", traj.x[k](i));
      f << buf;
    }
    for (int i = 0; i < 4; ++i) {
      std::snprintf(buf, sizeof buf, ",%.17g", traj.u[k](i));
      f << buf;
    }
    f << "\n";
  }
  if (!f.flush()) throw std::runtime_error("error writing '" + path + "'");
}

std::unique_ptr<control::Controller> makeController(control::ControllerKind kind,
                                                    const config::ExperimentConfig& c,
                                                    const control::SdreWeights& w) {
  if (kind == control::ControllerKind::kClassic) {
    return std::make_unique<control::ClassicSdre>(c.params, w, c.altitude);
  }
  return std::make_unique<control::ModifiedSdre>(c.params, w, c.altitude);
}

std::string stabilityReport(const std::string& name, const control::ModifiedSdre& c,
                            double max_cancellation_residual) {
  const auto& r = c.report();
  std::string eig;
  char buf[160];
  for (int i = 0; i < 6; ++i) {
    const auto z = r.closed_loop_eigenvalues(i);
    std::snprintf(buf, sizeof buf, "%s%.4g%+.4gi", i ? ", " : "", z.real(), z.imag());
    eig += buf;
  }
  std::string out = "  " + name + ": eig = [" + eig + "]\n";
  std::snprintf(buf, sizeof buf,
                "  %*s  k1 = %.4g, k2 = %.4g, k3 = %.4g, ARE residual = %.2e, "
                "max_t ||(I - P_B) A2(x)||_F = %.2e\n",
                static_cast<int>(name.size()), "", r.k1, r.k2, r.k3, r.riccati_residual,
                max_cancellation_residual);
  return out + buf;
}

}  // namespace quad::experiment
