// Beam tables against the datasheet values, and the validation errors.
#include "limo/sim/sensors/lidar_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace limo::sim::sensors {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(LidarModel, Vlp16MatchesDatasheet) {
  const LidarModel m = lidar_model("VLP-16");
  ASSERT_EQ(m.beams(), 16u);
  // Datasheet laser id -> elevation (deg); laser id i fires at i * 2.304 us.
  const int elevation_of_id[16] = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
  for (int id = 0; id < 16; ++id) {
    const int ring = (elevation_of_id[id] + 15) / 2;
    EXPECT_NEAR(m.vertical_angle[ring], elevation_of_id[id] * kDeg, 1e-12) << "laser id " << id;
    EXPECT_NEAR(m.firing_offset[ring], id * 2.304e-6, 1e-15) << "laser id " << id;
  }
  EXPECT_NEAR(m.column_period(), 55.296e-6, 0.05e-6);  // 1808 sequences at 10 Hz: 55.31 us
  EXPECT_DOUBLE_EQ(m.range_noise_sigma, 0.03);
}

TEST(LidarModel, Hdl32eMatchesDatasheet) {
  const LidarModel m = lidar_model("HDL-32E");
  ASSERT_EQ(m.beams(), 32u);
  EXPECT_NEAR(m.vertical_angle.front(), -30.67 * kDeg, 0.01 * kDeg);
  EXPECT_NEAR(m.vertical_angle.back(), 10.67 * kDeg, 0.01 * kDeg);
  for (std::size_t r = 1; r < 32; ++r)
    EXPECT_NEAR(m.vertical_angle[r] - m.vertical_angle[r - 1], 1.333 * kDeg, 0.001 * kDeg);
  // Laser 0 (-30.67) fires first, laser 1 (-9.33) second, 1.152 us apart; sequence 46.08 us.
  EXPECT_DOUBLE_EQ(m.firing_offset[0], 0.0);
  EXPECT_NEAR(m.vertical_angle[16], -9.33 * kDeg, 0.01 * kDeg);
  EXPECT_NEAR(m.firing_offset[16], 1.152e-6, 1e-15);
  EXPECT_NEAR(m.column_period(), 46.08e-6, 0.01e-6);
}

TEST(LidarModel, Hdl64eIsKittiLayout) {
  const LidarModel m = lidar_model("HDL-64E");
  ASSERT_EQ(m.beams(), 64u);
  EXPECT_NEAR(m.vertical_angle.front(), -24.9 * kDeg, 1e-12);
  EXPECT_NEAR(m.vertical_angle.back(), 2.0 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(m.rotation_rate, 10.0);
}

TEST(LidarModel, OusterModes) {
  const LidarModel m64 = lidar_model("OS1-64");
  EXPECT_EQ(m64.beams(), 64u);
  EXPECT_EQ(m64.columns, 1024);
  EXPECT_NEAR(m64.vertical_angle.front(), -16.6 * kDeg, 1e-12);
  EXPECT_NEAR(m64.vertical_angle.back(), 16.6 * kDeg, 1e-12);
  const LidarModel m128 = lidar_model("OS1-128-2048x10");
  EXPECT_EQ(m128.beams(), 128u);
  EXPECT_EQ(m128.columns, 2048);
  EXPECT_NEAR(m128.vertical_angle.back(), 22.5 * kDeg, 1e-12);
  const LidarModel fast = lidar_model("OS1-64-512x20");
  EXPECT_EQ(fast.columns, 512);
  EXPECT_DOUBLE_EQ(fast.rotation_rate, 20.0);
  EXPECT_THROW(lidar_model("OS1-64-999x10"), std::invalid_argument);
}

TEST(LidarModel, UnknownNameListsKnownNames) {
  try {
    lidar_model("VLP-17");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("VLP-17"), std::string::npos);
    for (const auto& n : lidar_model_names()) EXPECT_NE(msg.find(n), std::string::npos) << n;
  }
}

void expect_invalid(const LidarModel& m, const std::string& field) {
  try {
    m.validate();
    FAIL() << "no exception for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(LidarModel, BadConfigsAreRejected) {
  LidarModel m = lidar_model("VLP-16");
  m.columns = 0;
  expect_invalid(m, "columns");
  m = lidar_model("VLP-16");
  m.rotation_rate = -10;
  expect_invalid(m, "rotation_rate");
  m = lidar_model("VLP-16");
  m.min_range = 50;
  m.max_range = 10;
  expect_invalid(m, "min_range");
  m = lidar_model("VLP-16");
  m.vertical_angle.clear();
  m.firing_offset.clear();
  expect_invalid(m, "vertical_angle");
  m = lidar_model("VLP-16");
  m.firing_offset[3] = 1.0;
  expect_invalid(m, "firing_offset[3]");
  m = lidar_model("VLP-16");
  m.dropout_probability = 1.5;
  expect_invalid(m, "dropout_probability");
}

}  // namespace
}  // namespace limo::sim::sensors
