// DivergenceMonitor and reset_for_recovery against hand-made streams whose events are known
// (the slice of the impact, the first bad registration) and against the covariance a reset
// must give, block by block.
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>

#include "limo/odometry.hpp"
#include "limo/recovery.hpp"

namespace limo {
namespace {

constexpr double kDt = 0.02;

LocalizerResult update(double residual, int matches = 500) {
  LocalizerResult r;
  r.updated = true;
  r.converged = true;
  r.matches = matches;
  r.residual_rms = residual;
  return r;
}

/// Healthy residuals around 2 cm (a fixed, deterministic wobble).
double healthy(int k) {
  return 0.02 + 0.004 * ((k * 7) % 5 - 2) / 2.0;
}

TEST(DivergenceMonitor, HealthyStreamNeverDisturbed) {
  DivergenceMonitor m(RecoveryParams{.suspect_updates = 3});
  for (int k = 0; k < 2000; ++k) {
    const auto v = m.observe(k * kDt, kDt, false, update(healthy(k)));
    ASSERT_FALSE(v.reset || v.disturbed || v.onset) << "slice " << k;
  }
  EXPECT_EQ(m.counters().events, 0u);
  EXPECT_NEAR(m.baseline(), 0.02, 0.0025);
}

TEST(DivergenceMonitor, SaturationDisturbsUntilSettled) {
  RecoveryParams p;
  p.settle_updates = 10;
  DivergenceMonitor m(p);
  int k = 0;
  for (; k < 100; ++k) ASSERT_FALSE(m.observe(k * kDt, kDt, false, update(healthy(k))).disturbed);
  // Two saturated slices (the impact), then healthy updates with a no-match slice between.
  for (int i = 0; i < 2; ++i, ++k) {
    const auto v = m.observe(k * kDt, kDt, true, update(0.3));
    EXPECT_TRUE(v.reset && v.disturbed);
    EXPECT_EQ(v.onset, i == 0);
  }
  EXPECT_DOUBLE_EQ(m.onset(), 99 * kDt);  // the start of the first saturated slice
  LocalizerResult none;                   // no matches: no evidence, still disturbed
  EXPECT_TRUE(m.observe(k * kDt, kDt, false, none).disturbed);
  ++k;
  // Updates while the velocity is still uncertain (std above settle_vel_std) do not count,
  // and one in the middle of a run of settled ones starts the count again.
  for (int i = 0; i < 30; ++i, ++k) {
    EXPECT_TRUE(m.observe(k * kDt, kDt, false, update(healthy(k)), 0.5).disturbed);
  }
  for (int i = 0; i < 9; ++i, ++k) m.observe(k * kDt, kDt, false, update(healthy(k)), 0.01);
  EXPECT_TRUE(m.observe(k * kDt, kDt, false, update(healthy(k)), 0.04).disturbed);
  ++k;
  for (int i = 1; i <= 10; ++i, ++k) {
    const auto v = m.observe(k * kDt, kDt, false, update(healthy(k)), 0.03);
    EXPECT_FALSE(v.reset);
    EXPECT_EQ(v.disturbed, i < 10) << "settled update " << i;
  }
  EXPECT_EQ(m.counters().events, 1u);
  EXPECT_EQ(m.counters().saturation_events, 1u);
  EXPECT_EQ(m.counters().resets, 2u);
  EXPECT_EQ(m.counters().recovered, 1u);
  EXPECT_EQ(m.counters().disturbed_slices, 2u + 1u + 30u + 10u + 9u);
  EXPECT_NEAR(m.counters().disturbed_s, 52 * kDt, 1e-12);
}

TEST(DivergenceMonitor, ResidualTestFindsTheFirstBadUpdate) {
  RecoveryParams p;
  p.suspect_updates = 3;
  p.residual_factor = 4.0;
  p.residual_floor = 0.06;
  p.min_matches = 100;
  DivergenceMonitor m(p);
  int k = 0;
  for (; k < 200; ++k) m.observe(k * kDt, kDt, false, update(healthy(k)));
  // Bad residuals on few matches say nothing; one or two bad updates in a row are noise.
  for (int i = 0; i < 5; ++i, ++k)
    EXPECT_FALSE(m.observe(k * kDt, kDt, false, update(0.5, 40)).disturbed);
  for (int i = 0; i < 2; ++i, ++k)
    EXPECT_FALSE(m.observe(k * kDt, kDt, false, update(0.3)).disturbed);
  m.observe(k * kDt, kDt, false, update(healthy(k)));
  ++k;
  // Just above the floor but below 4x the baseline (8 cm): not suspect either.
  for (int i = 0; i < 5; ++i, ++k)
    EXPECT_FALSE(m.observe(k * kDt, kDt, false, update(0.075)).disturbed);
  // A divergence: the third bad update in a row starts it, dated at the first one's start.
  const int first_bad = k;
  for (int i = 0; i < 3; ++i, ++k) {
    const auto v = m.observe(k * kDt, kDt, false, update(0.25));
    EXPECT_EQ(v.onset, i == 2);
    EXPECT_EQ(v.reset, i == 2);
  }
  EXPECT_NEAR(m.onset(), (first_bad - 1) * kDt, 1e-12);
  EXPECT_EQ(m.counters().saturation_events, 0u);
  // Still bad: the next reset after three more, not at every update.
  int resets = 0;
  for (int i = 0; i < 6; ++i, ++k) resets += m.observe(k * kDt, kDt, false, update(0.25)).reset;
  EXPECT_EQ(resets, 2);
  EXPECT_TRUE(m.disturbed());
}

TEST(DivergenceMonitor, ResidualTestOffByDefaultAndDisabledDoesNothing) {
  DivergenceMonitor m;  // suspect_updates = 0
  for (int k = 0; k < 100; ++k) m.observe(k * kDt, kDt, false, update(healthy(k)));
  for (int k = 100; k < 200; ++k)
    EXPECT_FALSE(m.observe(k * kDt, kDt, false, update(1.0)).disturbed);
  DivergenceMonitor off(RecoveryParams{.enabled = false});
  EXPECT_FALSE(off.observe(0.0, kDt, true, update(1.0)).reset);
  EXPECT_EQ(off.counters().events, 0u);
}

TEST(ResetForRecovery, CovarianceBlocksAsSpecified) {
  // A full, positive-definite covariance with every correlation present.
  Eigen::Matrix<double, kStateDim, kStateDim> A;
  for (int i = 0; i < kStateDim; ++i)
    for (int j = 0; j < kStateDim; ++j) A(i, j) = 0.01 * std::sin(1.0 + i * 3.1 + j * 1.7);
  Covariance P = A * A.transpose() + 1e-4 * Covariance::Identity();
  P(kVel, kVel) = 4.0;  // one axis already more uncertain than vel_std
  const Covariance P0 = P;
  State x;
  x.bias_gyr = Eigen::Vector3d(1, 2, 3);
  x.bias_acc = Eigen::Vector3d(4, 5, 6);
  x.lidar_time_offset = 0.003;
  RecoveryParams p;
  p.vel_std = 1.0;
  p.pos_std = 0.05;
  p.rot_std = 0.005;
  Eigen::Matrix<double, 6, 6> Pb = Eigen::Matrix<double, 6, 6>::Identity() * 1e-6;
  Pb(0, 3) = Pb(3, 0) = 2e-7;
  const Eigen::Vector3d bg(0.01, 0.02, 0.03), ba(0.1, 0.2, 0.3);
  reset_for_recovery(x, P, p, bg, ba, Pb);

  EXPECT_EQ(x.bias_gyr, bg);
  EXPECT_EQ(x.bias_acc, ba);
  EXPECT_EQ(x.lidar_time_offset, 0.003);
  for (int i = 0; i < 15; ++i) {
    for (int j = 0; j < kStateDim; ++j) {
      const bool bias_block = i >= kBiasGyr && j >= kBiasGyr && j < kBiasAcc + 3;
      if (i == j || bias_block) continue;
      EXPECT_EQ(P(i, j), 0.0) << i << "," << j;
      EXPECT_EQ(P(j, i), 0.0) << j << "," << i;
    }
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(P(kRot + i, kRot + i), P0(kRot + i, kRot + i) + 0.005 * 0.005);
    EXPECT_DOUBLE_EQ(P(kPos + i, kPos + i), P0(kPos + i, kPos + i) + 0.05 * 0.05);
  }
  EXPECT_DOUBLE_EQ(P(kVel, kVel), 4.0);  // never made more certain
  EXPECT_DOUBLE_EQ(P(kVel + 1, kVel + 1), 1.0);
  EXPECT_DOUBLE_EQ(P(kVel + 2, kVel + 2), 1.0);
  EXPECT_TRUE((P.block<6, 6>(kBiasGyr, kBiasGyr) - Pb).isZero(0.0));
  // Gravity, extrinsics and time offset keep their mutual covariance.
  EXPECT_TRUE(
      (P.block<10, 10>(kGravity, kGravity) - P0.block<10, 10>(kGravity, kGravity)).isZero(0.0));
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Covariance>(P).eigenvalues().minCoeff(), 0.0);
}

TEST(ResetForRecovery, OdometryRejectsBadRecoveryParams) {
  Params p;
  p.recovery.vel_std = 0.0;
  EXPECT_THROW(Odometry{p}, std::invalid_argument);
  p = Params{};
  p.recovery.residual_factor = 0.5;
  try {
    Odometry o{p};
    FAIL() << "accepted residual_factor 0.5";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("recovery.residual_factor"), std::string::npos);
  }
}

}  // namespace
}  // namespace limo
