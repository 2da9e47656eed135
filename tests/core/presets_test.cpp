// The named core configurations: `limo` is the defaults; `fastlio2` changes what
// docs/fastlio2-baseline.md lists and keeps the parameters both methods share (the seed's
// Note 6.0.1); an unknown name is an error naming the known ones.
#include "limo/presets.hpp"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace {

TEST(Presets, LimoIsTheDefaults) {
  const limo::Params p = limo::preset_params("limo");
  const limo::Params d;
  EXPECT_EQ(p.preset, "limo");
  EXPECT_EQ(p.odometry.final_dt, d.odometry.final_dt);
  EXPECT_EQ(p.odometry.dt_schedule, d.odometry.dt_schedule);
  EXPECT_FALSE(p.odometry.slice_per_rotation);
  EXPECT_TRUE(p.mapper.offline);
  EXPECT_EQ(p.localizer.rematch, limo::Rematch::kEveryIteration);
  EXPECT_EQ(p.localizer.degeneracy_threshold, d.localizer.degeneracy_threshold);
  EXPECT_EQ(p.mapper.voxel, d.mapper.voxel);
}

TEST(Presets, FastLio2ChangesTheMethodAndKeepsTheSharedParameters) {
  const limo::Params f = limo::preset_params("fastlio2");
  const limo::Params d;
  EXPECT_EQ(f.preset, "fastlio2");
  // The method: per-scan updates, online mapping of every scan, IKFoM's rematch rule, no
  // degeneracy handling, its gates and preprocessing.
  EXPECT_TRUE(f.odometry.slice_per_rotation);
  EXPECT_FALSE(f.mapper.offline);
  EXPECT_EQ(f.localizer.rematch, limo::Rematch::kAfterConvergence);
  EXPECT_EQ(f.localizer.degeneracy_threshold, 0.0);
  EXPECT_EQ(f.localizer.residual_gate, limo::ResidualGate::kRangeScaled);
  EXPECT_DOUBLE_EQ(f.localizer.max_neighbour_distance * f.localizer.max_neighbour_distance, 5.0);
  EXPECT_EQ(f.preprocess.keep_every, 4);
  EXPECT_EQ(f.mapper.voxel, 0.5);
  EXPECT_EQ(f.mapper.voxel_keep, limo::VoxelKeep::kNearestCentre);
  // Shared with LIMO-Velo: what describes the sensors and the filter's start.
  EXPECT_EQ(f.imu.acc_noise_density, d.imu.acc_noise_density);
  EXPECT_EQ(f.imu.gyr_noise_density, d.imu.gyr_noise_density);
  EXPECT_EQ(f.imu.acc_random_walk, d.imu.acc_random_walk);
  EXPECT_EQ(f.imu.gyr_random_walk, d.imu.gyr_random_walk);
  EXPECT_EQ(f.localizer.lidar_noise, d.localizer.lidar_noise);
  EXPECT_EQ(f.localizer.num_neighbours, d.localizer.num_neighbours);
  EXPECT_EQ(f.localizer.estimate_extrinsics, d.localizer.estimate_extrinsics);
  EXPECT_EQ(f.localizer.init_pos_std, d.localizer.init_pos_std);
}

TEST(Presets, UnknownNameListsTheKnownOnes) {
  try {
    limo::preset_params("fast-lio");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("fast-lio"), std::string::npos);
    for (const std::string& n : limo::preset_names()) {
      EXPECT_NE(what.find(n), std::string::npos) << what;
    }
  }
}

}  // namespace
