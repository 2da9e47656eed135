// limo_metrics against evo's figures on the TUM fr1/xyz pair (tests/data/tum_fr1_xyz/README.md).
#include <gtest/gtest.h>

#include "limo/sim/metrics/alignment.hpp"
#include "limo/sim/metrics/association.hpp"
#include "limo/sim/metrics/pose_error.hpp"
#include "limo/sim/metrics/trajectory_io.hpp"
#include "test_paths.hpp"

namespace limo::sim::metrics {
namespace {

/// evo prints 6 decimals: agree to half a unit of the last one.
constexpr double kPrinted = 0.5e-6;

class EvoReference : public ::testing::Test {
 protected:
  void SetUp() override {
    matched_ = associate(read_tum(test::tum_gt()), read_tum(test::tum_est()));
  }
  Association matched_;
};

TEST_F(EvoReference, AssociatesLikeEvo) {
  EXPECT_EQ(matched_.pairs.size(), 785u);
  EXPECT_EQ(matched_.max_pairs, 788u);
  for (std::size_t k = 0; k < matched_.gt.size(); ++k)
    EXPECT_LE(std::abs(matched_.gt.stamps[k] - matched_.est.stamps[k]), 0.01);
}

TEST_F(EvoReference, ApeSe3Aligned) {
  const PoseErrors ape =
      absolute_pose_error(matched_.gt, align(matched_.gt, matched_.est, Alignment::kSE3));
  EXPECT_NEAR(ape.trans.rmse, 0.013470, kPrinted);
  EXPECT_NEAR(ape.trans.max, 0.034760, kPrinted);
  EXPECT_NEAR(ape.trans.mean, 0.012024, kPrinted);
  EXPECT_NEAR(ape.rot.rmse, 2.057700, kPrinted);
}

TEST_F(EvoReference, ApeUnaligned) {
  const PoseErrors ape = absolute_pose_error(matched_.gt, matched_.est);
  EXPECT_NEAR(ape.trans.rmse, 0.020079, kPrinted);
}

TEST_F(EvoReference, RpeOneFrame) {
  RpeConfig config;
  config.delta = 1;
  const PoseErrors rpe = relative_pose_error(matched_.gt, matched_.est, config);
  EXPECT_EQ(rpe.trans.count, 784u);
  EXPECT_NEAR(rpe.trans.rmse, 0.005764, kPrinted);
  EXPECT_NEAR(rpe.trans.max, 0.020866, kPrinted);
}

TEST_F(EvoReference, RpeTenFrames) {
  RpeConfig config;
  config.delta = 10;
  const PoseErrors rpe = relative_pose_error(matched_.gt, matched_.est, config);
  EXPECT_EQ(rpe.trans.count, 78u);  // evo's consecutive pairs (0,10), (10,20), ..., (770,780)
  EXPECT_NEAR(rpe.trans.rmse, 0.014610, kPrinted);
  EXPECT_NEAR(rpe.rot.rmse, 0.701571, kPrinted);
}

TEST_F(EvoReference, RpeIsInvariantToAlignment) {
  RpeConfig config;
  config.delta = 10;
  const PoseErrors raw = relative_pose_error(matched_.gt, matched_.est, config);
  const PoseErrors aligned =
      relative_pose_error(matched_.gt, align(matched_.gt, matched_.est, Alignment::kSE3), config);
  EXPECT_NEAR(raw.trans.rmse, aligned.trans.rmse, 1e-12);
  EXPECT_NEAR(raw.rot.rmse, aligned.rot.rmse, 1e-9);
}

}  // namespace
}  // namespace limo::sim::metrics
