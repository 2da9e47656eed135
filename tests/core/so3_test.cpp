// SO(3) helpers against independent references: the matrix-exponential power
// series, Eigen's AngleAxis, and numerical differentiation.
#include "limo/so3.hpp"

#include <gtest/gtest.h>

#include <random>

namespace {

Eigen::Matrix3d ExpBySeries(const Eigen::Vector3d& phi) {
  const Eigen::Matrix3d K = limo::so3::hat(phi);
  Eigen::Matrix3d term = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d sum = term;
  for (int n = 1; n < 40; ++n) {
    term = term * K / double(n);
    sum += term;
  }
  return sum;
}

class So3Random : public ::testing::TestWithParam<double> {};

TEST_P(So3Random, ExpMatchesSeriesAndAngleAxis) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d axis(n(rng), n(rng), n(rng));
    axis.normalize();
    const Eigen::Vector3d phi = GetParam() * axis;
    const Eigen::Matrix3d R = limo::so3::exp(phi);
    EXPECT_LT((R - ExpBySeries(phi)).norm(), 1e-12);
    EXPECT_LT((R - Eigen::AngleAxisd(GetParam(), axis).toRotationMatrix()).norm(), 1e-12);
    EXPECT_LT((limo::so3::log(R) - phi).norm(), 1e-9);
  }
}

TEST_P(So3Random, RightJacobianMatchesNumericalDerivative) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d phi = GetParam() * Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  const double h = 1e-6;
  Eigen::Matrix3d J_num;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(k);
    // Exp(phi + d) = Exp(phi) Exp(J d)  =>  J d = Log(Exp(phi)^T Exp(phi + d))
    J_num.col(k) = limo::so3::log(limo::so3::exp(phi).transpose() * limo::so3::exp(phi + d)) / h;
  }
  EXPECT_LT((limo::so3::right_jacobian(phi) - J_num).norm(), 1e-5);
  EXPECT_LT((limo::so3::right_jacobian_inverse(phi) * limo::so3::right_jacobian(phi) -
             Eigen::Matrix3d::Identity())
                .norm(),
            1e-9);
}

INSTANTIATE_TEST_SUITE_P(Angles, So3Random, ::testing::Values(1e-9, 1e-4, 0.3, 1.5, 3.0));

TEST(So3, HatIsCrossProduct) {
  const Eigen::Vector3d a(1.0, -2.0, 0.5), b(-0.3, 0.7, 2.0);
  EXPECT_LT((limo::so3::hat(a) * b - a.cross(b)).norm(), 1e-15);
}

}  // namespace
