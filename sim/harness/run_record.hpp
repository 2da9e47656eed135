// What a run records while it goes: ground truth, the core's estimates, per-slice figures,
// input counts. Filled by the Runner, scored by score_run (run_metrics.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "limo/odometry.hpp"
#include "limo/types.hpp"

namespace limo::sim::harness {

/// Ground truth of the IMU (body) frame at one instant.
struct TruthSample {
  double t = 0.0;                                                 ///< s
  Eigen::Isometry3d T_world_imu = Eigen::Isometry3d::Identity();  ///< pose of B in W
  double speed = 0.0;                                             ///< m/s, horizontal chassis speed
  double yaw_rate = 0.0;                                          ///< rad/s, world z
};

/// A LiDAR return without its range noise: the ray re-cast from the true pose (registration
/// metric: where the estimated trajectory places an exact return).
struct ReturnSample {
  double t = 0.0;                                     ///< s, firing time
  Eigen::Vector3f p_lidar = Eigen::Vector3f::Zero();  ///< m, exact return in the LiDAR frame
};

/// One processed slice of the core (one Localizer update or a skipped one).
struct SliceRecord {
  double t = 0.0;           ///< s, slice end
  double latency_ms = 0.0;  ///< ms, the core's processing time for it
  int iterations = 0;       ///< IEKF iterations (0: no update)
  int matches = 0;          ///< point-to-plane matches
  int degenerate_dirs = 0;  ///< degenerate pose directions
  double residual_m = 0.0;  ///< m, residual RMS at the last iteration
  int points = 0;           ///< points offered to the update
  Eigen::Matrix<double, 6, 1> correction =
      Eigen::Matrix<double, 6, 1>::Zero();  ///< rad, m: pose change of the update vs prediction
  double time_offset_s = 0.0;               ///< s, the core's LiDAR-IMU time offset after the slice
  double time_offset_std_s = 0.0;           ///< s, its standard deviation
  /// The core's state after the slice (m/s, m/s^2, rad/s, core world frame): what the
  /// filter believes between the poses (a wrong velocity or bias after an impact).
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_acc = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_gyr = Eigen::Vector3d::Zero();
};

/// What the car felt, on a modelled road or with vibration sources on (road.csv), at the
/// ground-truth recording rate. Wheels in CarNames::kWheel order (fl, fr, rl, rr).
struct RideSample {
  double t = 0.0;                      ///< s
  double distance = 0.0;               ///< m, driven so far
  double speed = 0.0;                  ///< m/s
  std::array<double, 4> road_z{};      ///< m, road height at each contact patch
  std::array<double, 4> suspension{};  ///< m, suspension travel (> 0 = bump)
  int wheels_on_ground = 4;            ///< wheels in contact
  double acc_z = 0.0;                  ///< m/s^2, true specific force along the IMU's z
};

/// The process' resident set at one instant (sampled once per simulated second).
struct RssSample {
  double t = 0.0;           ///< s
  double distance_m = 0.0;  ///< m, driven by then
  double rss_mb = 0.0;      ///< MB, resident set (VmRSS)
  double heap_mb = 0.0;     ///< MB, heap in use (malloc's allocated blocks, mallinfo2)
  double record_mb = 0.0;   ///< MB, of it the run record's own samples (RunRecord::sample_mb)
};

struct RunRecord {
  std::vector<TruthSample> truth;      ///< at the recording rate (every few physics steps)
  std::vector<RideSample> ride;        ///< same rate; only on a modelled road or with vibration
  std::vector<limo::State> estimates;  ///< the core's states, world frame of the core
  std::vector<SliceRecord> slices;     ///< one per processed slice
  /// Pose of the core's world frame in the true world: set when the core initialises, from
  /// the true IMU pose at its start and its own initial state (origin alignment).
  std::optional<Eigen::Isometry3d> T_world_coreworld;
  std::vector<Eigen::Vector3f> map_points;          ///< the core's map at the end, core world frame
  std::vector<limo::FusedMap::Point> fused_points;  ///< the core's fused map at the end, ditto
  /// Every k-th return while the core runs, noise-free (k doubles whenever the sample reaches
  /// its bound, so memory stays bounded on long runs).
  std::vector<ReturnSample> returns;
  /// The IMU samples fed to the core, as fed (imu.csv; the spectrum of the report), at most
  /// kMaxImuRecorded (the first ~11 minutes at 400 Hz).
  std::vector<limo::ImuSample> imu_fed;
  static constexpr std::size_t kMaxImuRecorded = std::size_t(1) << 18;
  limo::State final_state;             ///< the core's last state
  double final_time_offset_std = 0.0;  ///< s, std of its LiDAR-IMU time offset
  /// The core's dynamic-point filter at the end, and the points it offered its Mapper (all, and
  /// those off a moving actor by the simulator's labels).
  limo::DynamicCounters dynamic;
  limo::RecoveryCounters recovery;        ///< the core's divergence monitor (recovery.hpp)
  std::uint64_t imu_saturated_steps = 0;  ///< the core's propagation steps on a clipped sample
  std::uint64_t points_mapped = 0, points_mapped_moving = 0;
  Eigen::Isometry3d T_imu_lidar_true = Eigen::Isometry3d::Identity();  ///< the true mount

  // Ground-truth extremes, every physics step.
  double peak_speed = 0.0;         ///< m/s
  double peak_yaw_rate = 0.0;      ///< rad/s, |yaw rate|
  double speed_at_peak_yaw = 0.0;  ///< m/s
  double distance = 0.0;           ///< m, driven (integrated speed)

  // Inputs.
  std::uint64_t lidar_points = 0;       ///< produced by the LiDAR
  std::uint64_t lidar_points_fed = 0;   ///< passed the faults and fed to the core
  std::uint64_t lidar_points_used = 0;  ///< accepted by the core
  std::uint64_t moving_returns = 0;     ///< fed to the core, off a moving actor (Point::label)
  std::uint64_t imu_samples = 0;        ///< fed to the core
  double lidar_lost_s = 0.0;            ///< s, time with LiDAR output but nothing reaching the core
  double imu_lost_s = 0.0;              ///< s, time without IMU samples beyond the nominal period

  // Timing.
  double sim_duration = 0.0;         ///< s, simulated time of the run (from the sensors' start)
  double core_cpu_s = 0.0;           ///< s, CPU time of the core's calls (thread CPU clock)
  double core_wall_s = 0.0;          ///< s, wall time spent inside the core's calls
  double wall_s = 0.0;               ///< s, the whole run
  std::uint64_t dropped_slices = 0;  ///< realtime: slices that started late (data skipped)
  double peak_rss_mb = 0.0;          ///< MB, process peak resident set
  std::vector<RssSample> rss;        ///< the resident set over the run, 1 Hz (simulated time)
  double lap_length_m = 0.0;         ///< m, one lap of a closed track (0: not a loop)
  limo::StageSeconds core_stage_s;   ///< s, the core's slice processing by pipeline stage

  std::vector<std::string> log;        ///< run.log lines
  std::optional<std::string> aborted;  ///< why the run stopped early (an exception)

  /// MB allocated for the samples above that grow with the run (truth, ride, estimates,
  /// slices, returns, IMU; their capacity): the scoring needs the whole trajectory, so these
  /// grow by design (~7 MB per km at 10 m/s, mostly the 200 Hz truth), unlike the core's memory.
  double sample_mb() const {
    const double bytes = double(
        truth.capacity() * sizeof(TruthSample) + ride.capacity() * sizeof(RideSample) +
        estimates.capacity() * sizeof(limo::State) + slices.capacity() * sizeof(SliceRecord) +
        returns.capacity() * sizeof(ReturnSample) + imu_fed.capacity() * sizeof(limo::ImuSample));
    return bytes / (1024.0 * 1024.0);
  }
};

}  // namespace limo::sim::harness
