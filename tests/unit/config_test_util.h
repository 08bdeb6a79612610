#pragma once

// Helpers shared by the config loaders' tests (config_test.cc, system_config_test.cc).

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdio>
#include <fstream>
#include <string>
#include <tuple>

#include "common/config/config_error.h"
#include "common/control/altitude.h"
#include "common/model/quadrotor_params.h"

namespace quad::config::test {

constexpr double kPi = 3.14159265358979323846;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector12d = Eigen::Matrix<double, 12, 1>;

/// The what() of the ConfigError that `call()` throws, or "<no error>".
template <class Call>
std::string configErrorOf(Call call) {
  try {
    call();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<no error>";
}

inline ::testing::AssertionResult HasSubstr(const std::string& haystack,
                                            const std::string& needle) {
  if (haystack.find(needle) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << needle << "\" not found in:\n" << haystack;
}

/// Eq. (82): phi = pi/4, theta = pi/2, psi = 3 pi/4, everything else 0.
inline Vector12d paperInitialState() {
  Vector12d x0 = Vector12d::Zero();
  x0(6) = kPi / 4;
  x0(8) = kPi / 2;
  x0(10) = 3 * kPi / 4;
  return x0;
}

/// The ConfigError message of `load(path)` for a file holding `text` (removed afterwards).
template <class Load>
std::string fileErrorOf(Load load, const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  const std::string error = configErrorOf([&] { load(path); });
  std::remove(path.c_str());
  return error;
}

/// Every field of `p` has the QuadrotorParams default.
inline void expectDefaultParams(const model::QuadrotorParams& p) {
  const auto fields = [](const model::QuadrotorParams& q) {
    return std::make_tuple(q.g, q.m, q.l, q.ix, q.iy, q.iz, q.jr, q.b, q.d, q.omega_min,
                           q.omega_max);
  };
  EXPECT_EQ(fields(p), fields(model::QuadrotorParams{}));
}

/// Every field of `a` has the AltitudeConfig default.
inline void expectDefaultAltitude(const control::AltitudeConfig& a) {
  const auto fields = [](const control::AltitudeConfig& c) {
    return std::make_tuple(c.q_z, c.q_zdot, c.r, c.min_tilt_cos, c.max_thrust);
  };
  EXPECT_EQ(fields(a), fields(control::AltitudeConfig{}));
}

}  // namespace quad::config::test
