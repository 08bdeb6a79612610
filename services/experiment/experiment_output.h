#pragma once

// The offline experiment's pieces around the closed-loop simulation: building a law from a
// weight set, the trajectory CSV and the modified law's stability report.

#include <memory>
#include <string>

#include "common/config/experiment_config.h"
#include "common/control/sdre.h"
#include "common/sim/closed_loop.h"

namespace quad::experiment {

/// The classic or modified SDRE law for `weights`. Throws what the law's constructor throws
/// (e.g. math::RiccatiError when the modified law's ARE has no stabilizing solution).
std::unique_ptr<control::Controller> makeController(control::ControllerKind kind,
                                                    const config::ExperimentConfig& c,
                                                    const control::SdreWeights& w);

/// Writes t, x1..x12, u1..u4 (one row per step, every digit). Throws std::runtime_error naming
/// the file when it cannot be written.
void writeCsv(const std::string& path, const sim::Trajectory& traj);

/// Closed-loop eigenvalues, k1..k3, the ARE residual and the largest uncancelled part of A2(x).
std::string stabilityReport(const std::string& name, const control::ModifiedSdre& c,
                            double max_cancellation_residual);

}  // namespace quad::experiment
