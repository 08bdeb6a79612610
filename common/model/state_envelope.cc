#include "common/model/state_envelope.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace quad::model {

namespace {

constexpr const char* kNames[12] = {"x",   "xdot",   "y",     "ydot",     "z",   "zdot",
                                    "phi", "phidot", "theta", "thetadot", "psi", "psidot"};

// Eq. (75): positions and velocities alternate for i < 6, angles and their rates for i >= 6.
double limitOf(int i, const StateEnvelope& e) {
  const bool rate = (i % 2) == 1;
  if (i < 6) return rate ? e.max_abs_velocity_mps : e.max_abs_position_m;
  return rate ? e.max_abs_angular_rate_radps : e.max_abs_angle_rad;
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

void validate(const StateEnvelope& e) {
  const struct {
    const char* name;
    double v;
  } fields[] = {{"max_abs_position_m", e.max_abs_position_m},
                {"max_abs_velocity_mps", e.max_abs_velocity_mps},
                {"max_abs_angle_rad", e.max_abs_angle_rad},
                {"max_abs_angular_rate_radps", e.max_abs_angular_rate_radps}};
  for (const auto& f : fields) {
    if (!(std::isfinite(f.v) && f.v > 0.0)) {
      throw std::invalid_argument(std::string("state envelope ") + f.name + " = " + number(f.v) +
                                  ": must be finite and > 0");
    }
  }
}

const char* stateName(int i) {
  return i >= 0 && i < 12 ? kNames[i] : "?";
}

const char* stateUnit(int i) {
  if (i < 0 || i >= 12) return "";
  const bool rate = (i % 2) == 1;
  if (i < 6) return rate ? "m/s" : "m";
  return rate ? "rad/s" : "rad";
}

EnvelopeViolation checkEnvelope(const State& x, const StateEnvelope& e) {
  EnvelopeViolation v;
  for (int i = 0; i < 12; ++i) {
    const double limit = limitOf(i, e);
    // NaN fails the comparison, inf exceeds every finite limit.
    if (!(std::abs(x(i)) <= limit)) {
      v.index = i;
      v.value = x(i);
      v.limit = limit;
      return v;
    }
  }
  return v;
}

std::string describe(const EnvelopeViolation& v) {
  if (!v) return "";
  const std::string name = stateName(v.index);
  const std::string unit = stateUnit(v.index);
  return "x[" + std::to_string(v.index) + "] (" + name + ") = " + number(v.value) + " " + unit +
         ": must be finite and |" + name + "| <= " + number(v.limit) + " " + unit;
}

}  // namespace quad::model
