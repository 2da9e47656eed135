// Scoring a run: the metrics.json of DESIGN.md "Command line and results", from the record,
// the true scene (map quality) and the track (track limits); and the pass criteria.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/json_path.hpp"
#include "harness/run_record.hpp"
#include "harness/scenario.hpp"
#include "limo/cone_map.hpp"
#include "limo/sim/metrics/trajectory.hpp"
#include "limo/sim/sensors/embree_scene.hpp"
#include "limo/sim/world/car_params.hpp"
#include "limo/sim/world/track.hpp"

namespace limo::sim::harness {

using Json = nlohmann::ordered_json;

/// Ground truth and estimate as trajectories of the IMU frame in the true world: the estimate
/// placed by the record's origin alignment, the ground truth interpolated at its stamps.
struct AlignedTrajectories {
  metrics::Trajectory truth;              ///< every recorded ground-truth sample
  metrics::Trajectory estimate;           ///< the core's states in the true world
  metrics::Trajectory truth_at_estimate;  ///< truth interpolated at the estimate's stamps
};
AlignedTrajectories align_trajectories(const RunRecord& record);

/// MB per km: the least-squares slope of the resident set (or, `net_of_record`, of the heap in
/// use minus the run record's samples) against the distance driven, over the samples from
/// `from_distance_m` on; NaN with fewer than 3 of them or no distance between.
double rss_growth_mb_per_km(const std::vector<RssSample>& rss, double from_distance_m,
                            bool net_of_record);

/// One row of timeseries.csv (the report's contract, scripts/report/runio.py).
struct TimeseriesRow {
  double t, speed_mps, yaw_rate_dps, pos_err_m, yaw_err_deg, err_x_m, err_y_m, err_z_m,
      err_roll_deg, err_pitch_deg, lateral_err_m;
  /// s: the core's LiDAR-IMU time offset after its last slice up to t, its std, and the true
  /// offset at t (FaultConfig::lidar_clock_offset)
  double time_offset_est_s, time_offset_std_s, time_offset_true_s;
  double rss_mb = 0.0;  ///< MB, the process' resident set (the last 1 Hz sample; limo run only)
};

struct Scores {
  Json metrics;                           ///< everything but pass/failures
  std::vector<TimeseriesRow> timeseries;  ///< at the truth rate, inside the estimate's span
  /// The core estimated the time offset: timeseries.csv gets its columns.
  bool time_offset_estimated = false;
  bool rss = false;  ///< the rows carry the resident set (a simulated run)
  /// The map as a product, in the true world (map_product.hpp): the fused map and its cones.
  std::vector<limo::FusedMap::Point> fused_world;
  std::vector<limo::MappedCone> cones;
};

/// m, distance to the true surface of each exact return (RunRecord::returns) placed with the
/// estimated trajectory: LiDAR pose = estimated IMU pose x estimated extrinsic, interpolated at
/// the firing time, in the true world by the origin alignment. The map error the odometry
/// makes, without the sensor's range noise. Returns outside the estimate's span, before a
/// divergence, or outside [min_range, max_range] (the Mapper's) are left out.
std::vector<double> registration_errors(const RunRecord& record, const sensors::EmbreeScene& scene,
                                        double min_range, double max_range);

/// Distinct cones whose square base plate the car's footprint (world::car_footprint: shell,
/// front wing, tyres) overlapped at some instant of `truth` (true IMU poses; checked at least
/// every 5 cm and 1 degree of the car's motion, interpolating between samples). Cones do not
/// collide in the physics; this is what a real car would have knocked over.
std::size_t cone_hits(const metrics::Trajectory& truth, const world::Track& track,
                      const world::CarParams& car);

/// Every metrics.json figure. Map points are scored against `scene` after the alignment;
/// the track limits use the four tyre contact points of `car` from true and estimated poses.
Scores score_run(const RunSetup& setup, const RunRecord& record,
                 const AlignedTrajectories& trajectories, const sensors::EmbreeScene& scene,
                 const world::Track& track, const world::CarParams& car);

/// The trajectory figures of an estimate (IMU frame, in a frame of its own) against ground truth
/// (IMU frame, true world), scored as `limo run` scores the core: the estimate placed by its
/// first pose on the truth at that time (origin alignment), the same `error` block, and the
/// error time series at the truth's samples inside the estimate's span (the track-limit column
/// 0). For logs replayed by `limo odometry` and the outside programs of `limo compare`.
struct TrajectoryScore {
  Json error;                             ///< as metrics.json's "error"
  std::vector<std::string> notes;         ///< why figures are missing, if they are
  metrics::Trajectory estimate_in_world;  ///< the estimate after the alignment
  std::vector<TimeseriesRow> timeseries;  ///< timeseries.csv's rows
};
TrajectoryScore score_trajectory(const metrics::Trajectory& truth,
                                 const metrics::Trajectory& estimate);

/// Checks the criteria against the metrics; returns one message per failed criterion
/// (a missing or non-finite metric fails its criterion).
std::vector<std::string> check_criteria(const std::vector<Criterion>& criteria,
                                        const Json& metrics);

/// The value at a dotted path ("error.ate_rmse_m"), NaN if absent or not a number.
using common::metric_at;
/// v, or null when not finite (common/json_path.hpp).
using common::json_number;

}  // namespace limo::sim::harness
