// A spinning LiDAR whose every ray is cast from the sensor pose at its own firing time.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "limo/sim/sensors/embree_scene.hpp"
#include "limo/sim/sensors/lidar_model.hpp"
#include "limo/types.hpp"

namespace limo::sim::sensors {

/// Per-point side information, parallel to the points `SpinningLidar::scan` appends
/// (what a driver publishes besides x, y, z: sweep number, column, time from sweep start).
struct PointTag {
  std::int64_t sweep = 0;     ///< revolution index (sweep k starts at phase + k / rate)
  std::uint32_t column = 0;   ///< firing sequence inside the sweep, 0..columns-1
  float time_in_sweep = 0.f;  ///< s, firing time minus the sweep's start time
  std::uint32_t surface = 0;  ///< index into EmbreeScene::surfaces() of what was hit
};

struct SpinningLidarConfig {
  std::uint64_t seed = 1;             ///< noise / dropout seed (per column streams derive from it)
  double intensity_range_ref = 10.0;  ///< m, range at which a surface of reflectivity 1 seen
                                      ///<    head-on reads 255 (intensity falls as 1/r^2 beyond)
  int parallel_min_columns = 256;     ///< columns in one scan call from which TBB casts columns in
                                      ///<    parallel (0 = never); 1 ms calls hold ~20 columns
};

/// Generates the rays of `model` whose firing times fall in (t_a, t_b], casts each from the
/// LiDAR pose interpolated on SE(3) (slerp + lerp) between the poses at t_a and t_b, and appends
/// one limo::Point per return, in firing-time order. Deterministic for a given seed: the noise
/// of a ray depends only on (seed, global column index, beam), never on how the calls are cut
/// or on threads (calls spanning >= parallel_min_columns columns run them in parallel with TBB
/// and join them in order). The point is range * (beam direction) in the LiDAR frame at its firing
/// time.
class SpinningLidar {
 public:
  SpinningLidar(const EmbreeScene& scene, LidarModel model, SpinningLidarConfig config = {});

  /// Append the returns of the rays fired in (t_a, t_b]; `tags` (optional) gets one PointTag
  /// per appended point. Pass the same double as t_b of one call and t_a of the next: then every
  /// ray is cast exactly once. `scene` must outlive the lidar.
  /// Throws std::invalid_argument if t_b < t_a or a time is not finite.
  void scan(const Eigen::Isometry3d& T_world_lidar_a, double t_a,
            const Eigen::Isometry3d& T_world_lidar_b, double t_b, std::vector<limo::Point>& out,
            std::vector<PointTag>* tags = nullptr) const;

  const LidarModel& model() const { return model_; }

  /// Global column index (counted from `phase`) and its firing time.
  std::int64_t column_index(double t) const;
  double column_time(std::int64_t global_column) const;
  /// Sweep index of a time (uses the column grid, robust at boundaries) and its start time.
  std::int64_t sweep_index(double t) const;
  double sweep_start_time(std::int64_t sweep) const;

  /// Rays cast so far (for benchmarks).
  std::uint64_t rays_cast() const { return rays_cast_.load(); }

 private:
  struct Beam {
    std::uint16_t ring;
    double firing_offset;        ///< s
    Eigen::Vector3d direction0;  ///< unit direction in L when the head angle is 0
  };
  /// The motion over one scan call: poses at both ends, for per-ray interpolation.
  struct Motion {
    double t_a, t_b;
    Eigen::Quaterniond q_a, q_b;
    Eigen::Vector3d p_a, p_b;
    Eigen::Isometry3d at(double t) const;
  };
  void cast_column(std::int64_t column, const Motion& motion, std::vector<limo::Point>& out,
                   std::vector<PointTag>* tags) const;

  const EmbreeScene& scene_;
  LidarModel model_;
  SpinningLidarConfig config_;
  std::vector<Beam> firing_order_;             ///< beams sorted by firing offset (then ring)
  std::vector<Eigen::Vector2d> head_cos_sin_;  ///< per column: cos, sin of the signed head angle
  mutable std::atomic<std::uint64_t> rays_cast_{0};
};

/// Pose at time t between (T_a, t_a) and (T_b, t_b): slerp of the rotation, lerp of the
/// translation.
Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& T_a, double t_a,
                                   const Eigen::Isometry3d& T_b, double t_b, double t);

}  // namespace limo::sim::sensors
