// Odometry: the LIMO-Velo pipeline (seed §5.2, Figure 5.1). Feed it IMU samples and LiDAR
// points as they come; step() localizes every Δt with the points in (t - Δt, t]
// ("localize intensively") and maps each rotation once it has ended ("map offline").
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "limo/accumulator.hpp"
#include "limo/compensator.hpp"
#include "limo/dynamic_filter.hpp"
#include "limo/fused_map.hpp"
#include "limo/localizer.hpp"
#include "limo/mapper.hpp"
#include "limo/params.hpp"
#include "limo/recovery.hpp"
#include "limo/types.hpp"

namespace limo {

/// Input that was rejected or dropped, by reason.
struct InputCounters {
  std::uint64_t imu_accepted = 0;
  std::uint64_t imu_nonfinite = 0;        ///< NaN/inf in t, acc or gyr
  std::uint64_t imu_backwards = 0;        ///< time not after the previous sample
  std::uint64_t imu_saturated_steps = 0;  ///< propagation steps with a clipped axis
  std::uint64_t imu_gap_steps = 0;        ///< propagation steps bridging an IMU gap (max_gap)
  std::uint64_t points_accepted = 0;
  std::uint64_t points_nonfinite = 0;
  std::uint64_t points_backwards = 0;     ///< earlier than the previous accepted point
  std::uint64_t points_before_imu = 0;    ///< before the first IMU sample
  std::uint64_t points_before_start = 0;  ///< during the static start-up (IMU initialisation)
  std::uint64_t points_out_of_range = 0;  ///< outside [preprocess.min_range, preprocess.max_range]
  std::uint64_t points_dropped_realtime = 0;  ///< skipped by the real-time rule
  std::uint64_t points_not_kept = 0;          ///< left out by preprocess.keep_every
};

/// Processing time of the pipeline's stages, summed over all slices (s, steady clock, not
/// scaled by cpu_time_scale).
struct StageSeconds {
  double predict = 0.0;     ///< IMU propagation
  double compensate = 0.0;  ///< the slice's voxel filter and deskewing
  double localize = 0.0;    ///< the IEKF update against the map
  double map = 0.0;         ///< re-deskewing the ended rotations and inserting them
  double other = 0.0;       ///< accumulator book-keeping, output, diagnostics
};

/// What the pipeline did.
struct OdometryDiagnostics {
  std::uint64_t slices = 0;                ///< slices processed
  std::uint64_t updates = 0;               ///< slices with a LiDAR correction
  std::uint64_t updates_skipped = 0;       ///< too few matches (state = prediction)
  std::uint64_t updates_degenerate = 0;    ///< at least one degenerate direction
  std::uint64_t updates_unreliable = 0;    ///< kept out of the map
  std::uint64_t slices_realtime_late = 0;  ///< slices that started late under the real-time rule
  std::uint64_t rotations_mapped = 0;      ///< whole rotations' worth of points mapped
  std::uint64_t points_localized = 0;      ///< points offered to the Localizer, over all updates
  std::uint64_t neighbour_searches =
      0;                         ///< the Localizer's map neighbour searches (all iterations)
  std::uint64_t iterations = 0;  ///< the Localizer's iterations, over all updates
  double last_slice_ms = 0.0;    ///< processing time of the last slice (scaled in realtime mode)
  double max_slice_ms = 0.0;
  double total_processing_s = 0.0;  ///< processing time of all slices
  StageSeconds stage_s;             ///< that time by stage
  LocalizerResult last_update;      ///< diagnostics of the last correction
  /// s, the LiDAR-IMU time offset the pipeline applies now (State::lidar_time_offset: the
  /// prior unless LocalizerParams::estimate_time_offset), and its standard deviation
  double lidar_time_offset = 0.0;
  double lidar_time_offset_std = 0.0;
  /// The dynamic-point filter's counts (dynamic.mode; the label counts also with it off).
  DynamicCounters dynamic;
  std::uint64_t points_mapped = 0;           ///< points offered to the Mapper
  std::uint64_t points_mapped_labelled = 0;  ///< of those, Point::label = kLabelMoving
  /// Divergence detection and recovery (recovery.*): events, resets, time disturbed.
  RecoveryCounters recovery;
};

class Odometry {
 public:
  /// `params`: the tunables; `sensors`: the rig (sweep period, extrinsic prior). Throws
  /// std::invalid_argument naming the field when a value is out of range.
  explicit Odometry(const Params& params = {}, const SensorSetup& sensors = {});

  /// Sensor input. Bad samples are rejected and counted (see counters()), never thrown.
  void add(const ImuSample& sample);
  void add(std::span<const Point> points);

  /// Processes every slice whose data has arrived; returns the corrected states produced
  /// (plus, with odometry.output_imu_rate, the IMU-rate states between them), in time order.
  std::vector<State> step();

  /// The newest state: the last correction propagated through the IMU samples since.
  std::optional<State> latest_state() const;

  const Mapper& map() const { return mapper_; }
  /// The map as a product (fused_map.hpp): the mapped points within fused_map.max_range of
  /// the sensor, fused per voxel; empty with fused_map.enabled false.
  const FusedMap& fused_map() const { return fused_; }
  /// The dynamic-point filter (dynamic.mode): its mask and counts.
  const DynamicFilter& dynamic_filter() const { return dynamic_; }
  const InputCounters& counters() const { return counters_; }
  const OdometryDiagnostics& diagnostics() const { return diagnostics_; }
  bool initialized() const { return initialized_; }

  /// Receives one line per rejection reason (the first time, then every 10x more).
  void set_logger(std::function<void(const std::string&)> logger) { logger_ = std::move(logger); }

 private:
  struct Slice {
    double t_begin;  // exclusive, where the prediction starts
    double
        t_points;  // exclusive, where the points start ( > t_begin when the real-time rule drops)
    double t_end;  // inclusive
  };

  void initialize_if_ready();
  std::optional<Slice> next_slice() const;
  double dt_at(double t) const;
  /// s, the LiDAR-IMU time offset now: a LiDAR stamp s is IMU time s - lidar_time_offset().
  double lidar_time_offset() const { return localizer_.state().lidar_time_offset; }
  /// The points with stamps in (stamp_cursor, t + lidar_time_offset()], their times moved to
  /// the IMU clock; the cursor moves to that end, so that a changing offset estimate neither
  /// skips nor repeats a point.
  std::vector<Point> take_points(double& stamp_cursor, double t) const;
  /// The slice's points deskewed to its end with `states` (and their velocities when the time
  /// offset is estimated), downsampled; counts the points the real-time rule skipped.
  Compensator::Deskewed compensate(const Slice& slice, std::span<const State> states,
                                   std::span<const ImuSample> imu);
  /// Indices of the points the slice's voxel filter and point cap keep, in order.
  std::vector<std::size_t> downsample(const std::vector<Eigen::Vector3d>& points) const;
  /// The slice's points outside the dynamic filter's masked cells (at the predicted pose).
  Compensator::Deskewed unmasked(const Compensator::Deskewed& slice, const State& predicted);
  /// The localized slice's points into the dynamic filter's view (dynamic.mode = detect).
  void observe_slice(const State& corrected);
  std::vector<State> spread_correction(std::vector<State> propagated, const State& corrected,
                                       double t_begin) const;
  bool trusted(const LocalizerResult& result, double t_slice_end) const;
  /// Inside an IMU gap (imu.bridge_with_lidar): the slice's input as samples at bridge_rate
  /// from the LiDAR-corrected motion (recovery of a lost IMU); nullopt outside a gap.
  std::optional<std::vector<ImuSample>> lidar_bridge(const Slice& slice,
                                                     std::span<const ImuSample> imu) const;
  /// The divergence monitor's view of the slice just localized; resets the filter when it
  /// asks (recovery.hpp). Returns whether the slice stays out of the map.
  bool watch(const Slice& slice, const LocalizerResult& result);
  /// Keeps (t0, t1] out of the map (merged into unmappable_; what is mapped already stays).
  void keep_out_of_map(double t0, double t1);
  void record(const Slice& slice, const LocalizerResult& result, bool trust,
              std::chrono::steady_clock::duration elapsed);
  void map_ended_rotations();
  void map_interval(double t1, double t2);
  void reject(std::uint64_t& counter, const char* reason);

  Params params_;
  SensorSetup sensors_;
  Accumulator accumulator_;
  Compensator compensator_;
  Localizer localizer_;
  Mapper mapper_;
  FusedMap fused_;
  DynamicFilter dynamic_;
  DivergenceMonitor monitor_;
  InputCounters counters_;
  OdometryDiagnostics diagnostics_;
  std::function<void(const std::string&)> logger_;

  bool initialized_ = false;
  double t_first_imu_ = 0.0;
  bool have_imu_ = false;
  std::vector<ImuSample> init_samples_;
  double t_last_imu_ = 0.0;
  double t_last_point_ = -1e300;
  std::uint64_t keep_counter_ = 0;  // points in range so far (preprocess.keep_every)
  double t_start_ = 0.0;            // filter start (end of the static initialisation)
  double t_last_ = 0.0;             // end of the last processed slice
  double realtime_next_ = 0.0;      // earliest end of the next slice under the real-time rule
  double t_mapped_ = 0.0;           // points up to here are mapped
  double t_last_update_ = 0.0;      // end of the last slice with a Localizer update
  // The point buffer keeps the LiDAR's own stamps; these are the stamps up to which the
  // points have been localized and mapped (the times above are the IMU's).
  double stamp_localized_ = 0.0;
  double stamp_mapped_ = 0.0;
  std::deque<std::pair<double, double>> unmappable_;  // slices kept out of the map, in order
  // The biases (and their covariance) after each healthy slice of the last second: a
  // recovery restores the ones from before its onset.
  struct BiasSnapshot {
    double t;
    Eigen::Vector3d gyr, acc;
    Eigen::Matrix<double, 6, 6> P;
  };
  std::deque<BiasSnapshot> biases_;
  long saturated_seen_ = 0;  // the Localizer's saturated steps up to the last slice
  // The corrected states at the ends of the last imu.bridge_slices + 1 slices (the LiDAR
  // bridge's motion; kept only with imu.bridge_with_lidar).
  std::deque<State> corrected_;
  // The slice's points as taken and deskewed (all of them, before the voxel filter), for the
  // dynamic filter's view once the slice is localized (dynamic.mode = detect).
  std::vector<Point> slice_raw_;
  std::vector<Eigen::Vector3d> slice_deskewed_;
};

}  // namespace limo
