#include "common/math/lyapunov.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

namespace quad::math {
namespace {

TEST(Lyapunov, ResidualIsAtRoundingLevelForRandomStableSystems) {
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  for (int n = 1; n <= 8; ++n) {
    Eigen::MatrixXd a = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return gauss(rng); });
    a -= (a.eigenvalues().real().maxCoeff() + 1.0) * Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd c0 = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return gauss(rng); });
    const Eigen::MatrixXd c = c0.transpose() * c0;
    const Eigen::MatrixXd x = solveLyapunov(a, c);
    EXPECT_EQ((x - x.transpose()).norm(), 0.0);
    const Eigen::MatrixXd res = a.transpose() * x + x * a + c;
    EXPECT_LE(res.norm(), 1e-12 * (1.0 + 2.0 * a.norm() * x.norm())) << "n=" << n;
    // Stable A and PSD C give a PSD solution.
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(x).eigenvalues().minCoeff(),
              -1e-12 * x.norm());
  }
}

TEST(Lyapunov, BartelsStewartHasRoundingLevelResidualAtModerateSize) {
  // The O(n^3) Schur method (used above n = 8) on random stable systems up to n = 60, and its
  // agreement with the Kronecker method where both apply.
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss;
  for (int n : {3, 8, 30, 60}) {
    Eigen::MatrixXd a = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return gauss(rng); });
    a -= (a.eigenvalues().real().maxCoeff() + 0.5) * Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd c0 = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return gauss(rng); });
    const Eigen::MatrixXd c = c0.transpose() * c0;
    const Eigen::MatrixXd x = solveLyapunovSchur(a, c);
    EXPECT_EQ((x - x.transpose()).norm(), 0.0);
    const Eigen::MatrixXd res = a.transpose() * x + x * a + c;
    EXPECT_LE(res.norm(), 1e-12 * (c.norm() + 2.0 * a.norm() * x.norm())) << "n=" << n;
    if (n <= 8) {
      const Eigen::MatrixXd xk = solveLyapunovKronecker(a, c);
      EXPECT_LE((x - xk).norm(), 1e-10 * xk.norm()) << "n=" << n;
    }
  }
}

TEST(Lyapunov, BartelsStewartThrowsWhenOperatorIsSingular) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(10, 10);
  a.diagonal() << 1, -1, -2, -3, -4, -5, -6, -7, -8, -9;  // lambda_1 + lambda_2 = 0
  try {
    solveLyapunov(a, Eigen::MatrixXd::Identity(10, 10));
    FAIL() << "expected RiccatiError";
  } catch (const RiccatiError& e) {
    EXPECT_EQ(e.kind(), RiccatiErrorKind::kSingularLyapunov);
  }
}

TEST(Lyapunov, FixedSizeMatchesDynamic) {
  Eigen::Matrix3d a;
  a << -1, 2, 0, 0, -3, 1, 1, 0, -2;
  const Eigen::Matrix3d c = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d fixed = solveLyapunov(a, c);
  const Eigen::MatrixXd dyn = solveLyapunov(Eigen::MatrixXd(a), Eigen::MatrixXd(c));
  EXPECT_LE((fixed - dyn).norm(), 1e-14);
}

TEST(Lyapunov, ThrowsWhenOperatorIsSingular) {
  Eigen::Matrix2d a;
  a << 1, 0, 0, -1;  // lambda_1 + lambda_2 = 0
  try {
    solveLyapunov(a, Eigen::Matrix2d::Identity());
    FAIL() << "expected RiccatiError";
  } catch (const RiccatiError& e) {
    EXPECT_EQ(e.kind(), RiccatiErrorKind::kSingularLyapunov);
  }
}

TEST(Lyapunov, ThrowsOnShapeMismatch) {
  EXPECT_THROW(solveLyapunov(Eigen::MatrixXd::Identity(2, 3), Eigen::MatrixXd::Identity(2, 2)),
               RiccatiError);
}

}  // namespace
}  // namespace quad::math
