#include "common/math/pinv.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

namespace quad::math {
namespace {

void expectPenroseIdentities(const Eigen::MatrixXd& a, const Eigen::MatrixXd& p) {
  const double tol = 1e-12 * std::max(1.0, a.norm() * p.norm());
  EXPECT_LE((a * p * a - a).norm(), tol * a.norm());
  EXPECT_LE((p * a * p - p).norm(), tol * p.norm());
  EXPECT_LE(((a * p).transpose() - a * p).norm(), tol);
  EXPECT_LE(((p * a).transpose() - p * a).norm(), tol);
}

TEST(PseudoInverse, SatisfiesThePenroseIdentitiesOnRankDeficientMatrices) {
  std::mt19937 rng(3);
  std::normal_distribution<double> gauss;
  for (int rank = 0; rank <= 4; ++rank) {
    const Eigen::MatrixXd u =
        Eigen::MatrixXd::NullaryExpr(6, std::max(rank, 1), [&] { return gauss(rng); });
    const Eigen::MatrixXd v =
        Eigen::MatrixXd::NullaryExpr(std::max(rank, 1), 5, [&] { return gauss(rng); });
    const Eigen::MatrixXd a = rank == 0 ? Eigen::MatrixXd::Zero(6, 5) : Eigen::MatrixXd(u * v);
    const Eigen::MatrixXd p = pseudoInverse(a);
    ASSERT_EQ(p.rows(), 5);
    ASSERT_EQ(p.cols(), 6);
    expectPenroseIdentities(a, p);
  }
}

TEST(PseudoInverse, EqualsTheInverseForAnInvertibleMatrix) {
  Eigen::Matrix3d a;
  a << 2, 1, 0, 1, 3, 1, 0, 1, 4;
  EXPECT_LE((pseudoInverse(a) - a.inverse()).norm(), 1e-14);
}

TEST(PseudoInverse, InvertsTheNonzeroPartOfASingularDiagonal) {
  // The shape of B R^-1 B' for the attitude model: zero on the angle rows.
  Eigen::Matrix<double, 6, 6> s = Eigen::Matrix<double, 6, 6>::Zero();
  s(1, 1) = 4.0;
  s(3, 3) = 0.5;
  s(5, 5) = 1e-3;
  const Eigen::Matrix<double, 6, 6> p = pseudoInverse(s);
  EXPECT_DOUBLE_EQ(p(1, 1), 0.25);
  EXPECT_DOUBLE_EQ(p(3, 3), 2.0);
  EXPECT_NEAR(p(5, 5), 1e3, 1e-9);
  EXPECT_EQ(p(0, 0), 0.0);
  expectPenroseIdentities(s, p);
}

}  // namespace
}  // namespace quad::math
