// Plain data types shared by the core and everything that feeds it.
// Frames: W world (z up), B body = IMU, L LiDAR. Times are absolute seconds.
#pragma once

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace limo {

/// One LiDAR return, in the LiDAR frame, with its own firing time.
inline constexpr std::uint8_t kLabelMoving = 1;  ///< Point::label of a return off a moving body

struct Point {
  float x = 0.f;           ///< m, LiDAR frame
  float y = 0.f;           ///< m, LiDAR frame
  float z = 0.f;           ///< m, LiDAR frame
  float intensity = 0.f;   ///< sensor units (0..255 for the simulated sensors)
  double t = 0.0;          ///< s, absolute firing time
  std::uint16_t ring = 0;  ///< laser index (0 = lowest beam)
  /// Ground truth from a simulator, kLabelMoving: the return hit a moving body. Read only by
  /// DynamicParams::Mode::kOracle (the detector's reference); sensors leave it 0.
  std::uint8_t label = 0;

  Eigen::Vector3d xyz() const { return {double(x), double(y), double(z)}; }
};

/// One IMU sample in the body (IMU) frame.
struct ImuSample {
  double t = 0.0;                                 ///< s, absolute
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();  ///< m/s^2, specific force (gravity included)
  Eigen::Vector3d gyr = Eigen::Vector3d::Zero();  ///< rad/s, angular rate
};

/// The filter state at one instant (what the core outputs).
struct State {
  double t = 0.0;                                                   ///< s
  Eigen::Quaterniond q_world_imu = Eigen::Quaterniond::Identity();  ///< rotation of B in W
  Eigen::Vector3d p_world_imu = Eigen::Vector3d::Zero();            ///< m, position of B in W
  Eigen::Vector3d v_world = Eigen::Vector3d::Zero();                ///< m/s, velocity of B in W
  Eigen::Vector3d bias_gyr = Eigen::Vector3d::Zero();               ///< rad/s
  Eigen::Vector3d bias_acc = Eigen::Vector3d::Zero();               ///< m/s^2
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);           ///< m/s^2, in W
  Eigen::Quaterniond q_imu_lidar = Eigen::Quaterniond::Identity();  ///< rotation of L in B
  Eigen::Vector3d p_imu_lidar = Eigen::Vector3d::Zero();            ///< m, position of L in B
  /// s, LiDAR clock minus IMU clock: a LiDAR stamp s was taken at IMU time s - lidar_time_offset
  /// (> 0: the LiDAR's stamps are late)
  double lidar_time_offset = 0.0;
  bool corrected = false;  ///< true: output of a LiDAR update; false: IMU-propagated

  Eigen::Isometry3d T_world_imu() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q_world_imu.toRotationMatrix();
    T.translation() = p_world_imu;
    return T;
  }
  Eigen::Isometry3d T_imu_lidar() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q_imu_lidar.toRotationMatrix();
    T.translation() = p_imu_lidar;
    return T;
  }
};

}  // namespace limo
