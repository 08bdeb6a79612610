#include "common/control/controller.h"

#include <chrono>
#include <stdexcept>

namespace quad::control {

const char* toString(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kClassic: return "classic";
    case ControllerKind::kModified: return "modified";
  }
  return "unknown";
}

ControllerKind controllerKindFromString(const std::string& name) {
  if (name == "classic") return ControllerKind::kClassic;
  if (name == "modified") return ControllerKind::kModified;
  throw std::invalid_argument("unknown controller '" + name +
                              "': allowed values are 'classic' and 'modified'");
}

ControlOutput Controller::compute(const model::State& x) {
  if (!x.allFinite()) {
    throw std::invalid_argument(
        "controller state holds NaN or inf: every one of the 12 states "
        "must be finite");
  }
  ControlOutput out;
  computeLaw(x, &out);
  return out;
}

ControlOutput Controller::computeTimed(const model::State& x) {
  const auto start = std::chrono::steady_clock::now();
  ControlOutput out = compute(x);
  const auto stop = std::chrono::steady_clock::now();
  out.diagnostics.solve_time_s = std::chrono::duration<double>(stop - start).count();
  return out;
}

}  // namespace quad::control
