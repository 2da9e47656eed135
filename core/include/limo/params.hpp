// Every tunable of the odometry, one struct per module, gathered in limo::Params; and the
// facts about the sensors the core is given (SensorSetup). Defaults follow the original
// LIMO-Velo where it has one; docs/core-parameters.md says how the others were chosen.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "limo/voxel_key.hpp"

namespace limo {

/// Accumulator: how long data is kept before it is released.
struct AccumulatorParams {
  double horizon = 1.0;  ///< s, data older than (newest time - horizon) is dropped
};

/// IMU noise model (Kalibr-style continuous densities) and sensor range.
struct ImuParams {
  double gyr_noise_density = 1e-3;  ///< rad/s/sqrt(Hz), white noise on the gyro
  double acc_noise_density = 1e-2;  ///< m/s^2/sqrt(Hz), white noise on the accelerometer
  double gyr_random_walk = 1e-5;    ///< rad/s^2/sqrt(Hz), gyro bias random walk
  double acc_random_walk = 1e-4;    ///< m/s^3/sqrt(Hz), accelerometer bias random walk
  double gyr_range = 34.906585;     ///< rad/s, sensor full scale (2000 deg/s)
  double acc_range = 156.9064;      ///< m/s^2, sensor full scale (16 g)
  double saturation_margin =
      0.995;  ///< fraction of the range from which an axis counts as saturated
  double gyr_saturated_density = 3.0;   ///< rad/s/sqrt(Hz), process noise on a saturated gyro axis
  double acc_saturated_density = 30.0;  ///< m/s^2/sqrt(Hz), process noise on a saturated accel axis
  double init_duration = 0.5;           ///< s, static IMU period averaged for gravity and gyro bias
  /// s, samples farther apart are a gap, bridged with the samples around it (the last one held
  /// while none follows); its propagation steps are counted and get the gap densities
  double max_gap = 0.1;
  double gyr_gap_density = 0.1;  ///< rad/s/sqrt(Hz), process noise of a step inside a gap
  double acc_gap_density = 1.0;  ///< m/s^2/sqrt(Hz), process noise of a step inside a gap
  /// Inside a gap, the input is the LiDAR's own motion instead of the last sample held: the
  /// angular rate over the last bridge_slices corrected slice states (scan-to-map registrations)
  /// and a constant velocity, as samples at bridge_rate (the gap densities still apply)
  /// (off by default: on the spin it turned a 1 s loss at the spin-up from 25 m of error into
  /// 0.6 m, but it made the steady parts a little worse; docs/core-parameters.md)
  bool bridge_with_lidar = false;
  double bridge_rate = 400.0;  ///< Hz, rate of the bridging samples (> 0)
  int bridge_slices = 2;       ///< the angular rate over this many last slices (>= 1)
};

/// When an IEKF iteration searches the map neighbours of the points again.
enum class Rematch {
  /// At every iteration, for the points that moved at least rematch_distance since their last
  /// search (LIMO-Velo, seed §5.4.1: fast motion moves the matches even within one update).
  kEveryIteration,
  /// On the first iteration, then only after a converged step, stopping after the second
  /// converged step (Fast-LIO2's IKFoM rule, which trusts convergence; seed §5.4.1).
  kAfterConvergence,
};

/// Which point-to-plane residuals count as matches.
enum class ResidualGate {
  kAbsolute,     ///< |r| <= max_residual
  kRangeScaled,  ///< |r| < sqrt(range) / 9, range in m (Fast-LIO2: 1 - 0.9 |r| / sqrt(range) > 0.9)
};

/// Localizer: the iterated error-state Kalman filter and its point-to-plane measurement.
struct LocalizerParams {
  int num_neighbours = 5;               ///< map points fitted to a plane per LiDAR point
  double max_neighbour_distance = 2.0;  ///< m, farthest neighbour accepted for a plane
  double plane_threshold = 0.1;         ///< m, max distance of any neighbour to the fitted plane
  double min_plane_spread = 0.05;       ///< m, min std of the neighbours across their main line
  double max_residual = 1.0;  ///< m, with ResidualGate::kAbsolute: larger residuals are no matches
  ResidualGate residual_gate = ResidualGate::kAbsolute;  ///< which residuals are matches
  Rematch rematch = Rematch::kEveryIteration;            ///< when neighbours are searched again
  int wide_neighbours = 20;  ///< neighbours of a second, wider fit when the first lie on a line
  /// m: an iteration searches a point's neighbours again only when it moved at least this far
  /// since they were found, else it reuses their plane (residual and Jacobian are recomputed
  /// all the same); 0 = search at every iteration, as the original does. [0, map voxel)
  double rematch_distance = 0.02;
  /// m, Cauchy scale of the residual weights (0 = plain least squares); the first iteration
  /// uses at least the median residual. Below the LiDAR's range noise, so that false planes of
  /// a sparse map (residuals of 0.1-0.5 m) hardly count; 0 for online extrinsic calibration
  /// from a poor prior, whose large residuals carry the calibration. >= 0
  double robust_scale = 0.01;
  double lidar_noise = 1e-3;  ///< m^2, variance of one point-to-plane residual
  double map_noise = 4e-4;  ///< m^2, variance of a map point across its surface (plane-fit weight)
  /// rad, 1-sigma direction error of a ray (beam divergence, the map's own attitude error):
  /// it moves a point across its ray by range x angle, which weights a plane seen edge-on
  /// less than one seen head-on (VoxelMap's point model, Yuan et al. 2022). >= 0
  double angular_noise = 1.7e-3;
  int max_iterations = 4;     ///< IEKF iterations (original: 3 + 1)
  double convergence = 1e-3;  ///< norm of the error-state step below which iterating stops
  int min_matches = 10;       ///< fewer matches: the update is skipped (state = prediction)
  /// Eigenvalue of the pose block of H^T H / matches below which a direction counts as
  /// degenerate and is taken from the prediction (seed §5.1.1). >= 0 (0 = off)
  double degeneracy_threshold = 0.001;
  bool estimate_extrinsics = true;  ///< online LiDAR-IMU extrinsic estimation
  /// With estimate_extrinsics: the start position is as uncertain as the lever arm and
  /// correlated with it (the first rotation is mapped with the prior lever arm, so the map
  /// fixes where the LiDAR starts, not the IMU). For calibration runs with roll/pitch motion;
  /// on planar driving the lever arm's height is unobservable and best left at its prior.
  bool lever_arm_start_coupling = false;
  double init_rot_std = 1e-3;       ///< rad, initial attitude uncertainty
  double init_pos_std = 1e-3;       ///< m, initial position uncertainty
  double init_vel_std = 1e-2;       ///< m/s, initial velocity uncertainty
  double init_bias_gyr_std = 1e-2;  ///< rad/s, initial gyro bias uncertainty
  double init_bias_acc_std = 1e-1;  ///< m/s^2, initial accel bias uncertainty
  double init_gravity_std = 1e-2;   ///< m/s^2, initial gravity uncertainty (R^3 gravity)
  double init_ext_rot_std = 0.1;    ///< rad, initial extrinsic rotation uncertainty
  double init_ext_pos_std = 0.1;    ///< m, initial extrinsic translation uncertainty
  /// Online estimation of the LiDAR-IMU time offset (State::lidar_time_offset): the pipeline
  /// takes each slice's points with the current estimate, the point-to-plane Jacobian has a
  /// column for what remains (each point's velocity at its own time).
  bool estimate_time_offset = false;
  double init_time_offset_std = 0.01;  ///< s, initial time offset uncertainty (> 0)
  /// s/sqrt(s), random walk density of the time offset (how fast it may drift: a LiDAR clock
  /// running at a rate error, without a rate state); >= 0
  double time_offset_random_walk = 1e-4;
  double max_rms_reliable = 0.1;  ///< m, a converged update above this residual RMS is unreliable
};

/// Which data structure holds the map (mapper.hpp).
enum class MapBackend {
  kIkdTree,    ///< incremental kd-tree (ikd_tree.hpp): exact k-NN to any distance
  kVoxelHash,  ///< hash of 2 x 2 x 2-voxel cells (voxel_hash_map.hpp): k-NN over the 27 cells
               ///< around the query, exact when the k-th neighbour is within 2 voxels
};

/// Mapper: the map and its local box.
struct MapperParams {
  MapBackend backend = MapBackend::kIkdTree;  ///< the map's data structure
  double voxel = 0.15;                        ///< m, one map point per voxel (> 0; original: 0.2)
  /// Which point a voxel keeps: the first it received (default), or the one nearest its
  /// centre (the ikd-Tree paper's and the original's rule). voxel_key.hpp says why; the
  /// measurements are in docs/core-parameters.md.
  VoxelKeep voxel_keep = VoxelKeep::kFirst;
  double local_map_half_size = 100.0;  ///< m, half side of the box kept around the car
  double box_move_margin = 20.0;       ///< m, the box moves when the car is this close to its side
  bool offline = true;  ///< true: map a rotation once it ended (seed §5.1.2); false: every slice
  /// voxel_hash: cells (2 x 2 x 2 voxels, 128 bytes each) kept at most; the least recently
  /// updated are dropped beyond it (Faster-LIO's iVox capacity). >= 1
  std::size_t hash_max_cells = 1000000;
  /// voxel_hash: shells of cells searched around the query's cell, 1-4 (r: exact when the k-th
  /// neighbour is within 2 r voxels; 1 = the 27 cells around it, iVox's NEARBY26). 3: with 1,
  /// lap_nominal failed (max error 0.67 m, registration p95 0.41 m); 2 and 3 passed it
  int hash_search_rings = 3;
};

/// The fused map (fused_map.hpp): the map as a product, per small voxel the mean of every
/// mapped point, apart from the localisation map.
struct FusedMapParams {
  bool enabled = true;  ///< false: no fused map (nothing is added)
  double voxel = 0.05;  ///< m, edge of a fused voxel (> 0)
  /// m, points farther from the sensor are left out (> 0): the near ones are the best measured
  /// (beam footprint, deskew error and the sparse far ground all grow with range), and every
  /// cone of a track (a few metres either side of the line) passes within it. lap_nominal,
  /// seed 1: 0.05 m / 12 m gave 703 k voxels, cones p95 1.8 cm, colours all right; 0.05 m /
  /// 20 m 826 k voxels; 0.1 m / 20 m 314 k voxels but 23 % of the colours wrong (the stripe is
  /// 8 cm high: 10 cm voxels blur it). Two FSG laps fill 1.6 M voxels at 12 m
  double max_range = 8.0;
  /// voxels held at most (>= 1): the table is allocated for them at the first point (32 bytes
  /// a slot, 4/3 slots a voxel rounded up to a power of two: 64 MB for 1.5 M)
  std::size_t max_voxels = 1500000;
};

/// A traffic cone's shape, as the cone map fits it (cone_map.hpp): a base plate, then a
/// frustum narrowing from bottom_radius to top_radius. FS Handbook DV cones: small 228 x 228 x
/// 325 mm, big 285 x 285 x 505 mm (base plate x height); the body radii as the simulator
/// models them (0.82 of the plate's half side at the bottom, sim/world/src/scene.cpp).
struct ConeShape {
  double height = 0.325;          ///< m, ground to tip
  double plate = 0.02;            ///< m, base plate thickness
  double bottom_radius = 0.0935;  ///< m, body radius on the plate
  double top_radius = 0.025;      ///< m, body radius at the tip
  /// m, the body's radius at height h above the ground (the plate's top radius below it)
  double radius_at(double h) const {
    const double s = (h - plate) / (height - plate);
    const double c = s < 0 ? 0 : (s > 1 ? 1 : s);
    return bottom_radius + c * (top_radius - bottom_radius);
  }
};

/// Cone extraction from the fused map (cone_map.hpp).
struct ConeMapParams {
  double ground_cell = 1.0;      ///< m, cells of the ground height estimate (> 0)
  double min_height = 0.04;      ///< m above the ground: lower points are ground (or plate)
  double max_height = 0.7;       ///< m above the ground: higher points are not cones
  double cluster_radius = 0.12;  ///< m, points this close join one cluster (> 0)
  int min_points = 8;            ///< fused points a cone needs (>= 3)
  double max_extent = 0.45;      ///< m, a cluster wider (its box's diagonal in x-y) is not a cone
  double min_cone_height = 0.2;  ///< m, a cluster lower than this is not a cone
  double big_height = 0.42;      ///< m, clusters reaching higher are big cones
  /// Colour from the stripe (FS rules: blue cones carry a white stripe, yellow ones a black
  /// stripe, orange ones white stripes): mean intensity over 40-65 % of the height against the
  /// body's above and below it. Below yellow_ratio: yellow; above blue_ratio: blue; between:
  /// orange (a white stripe on a brighter body); no stripe points: unknown.
  double yellow_ratio = 0.5;
  double blue_ratio = 2.3;
  ConeShape small;
  ConeShape big{0.505, 0.03, 0.117, 0.03};
};

/// The dynamic-point filter (dynamic_filter.hpp): moving objects kept out of the map and
/// their cells masked for localization (seed §5.1.2).
struct DynamicParams {
  enum class Mode {
    kOff,     ///< every point is mapped (the thesis' racing configuration)
    kDetect,  ///< the free-space detector decides
    kOracle,  ///< Point::label decides (simulation only)
  };
  Mode mode = Mode::kOff;
  int azimuth_bins = 1800;  ///< cells per ring and revolution (>= 90): 0.2 deg
  /// rotations back of the second past reference (>= 2): a marshal walking at 1.4 m/s moves 14 cm
  /// in one rotation, less than its own width, so the rotation before sees it where it stands
  /// now; five rotations back (0.5 s at 10 Hz) it stood 0.7 m away
  int lag_rotations = 5;
  double margin = 0.3;         ///< m, a reference beam must pass the point by more than this...
  double margin_per_m = 0.02;  ///< ...plus this per m of the beam's range (range noise, pose error)
  double max_range = 40.0;     ///< m, points farther from the sensor are not tested (mapped)
  double cell = 0.25;          ///< m, edge of a mask cell (> 0): a cell's points share a verdict
  double mask_seconds = 0.5;   ///< s, a cell stays masked this long after its last dynamic point
};

/// Divergence detection and recovery (recovery.hpp): a crash or a bad registration resets the
/// filter's velocity and biases and keeps the slices out of the map until it has settled.
struct RecoveryParams {
  bool enabled = true;
  int baseline_updates = 50;     ///< healthy updates in the residual baseline (their median), >= 5
  double residual_factor = 4.0;  ///< an update is suspect above this times the baseline... (> 1)
  double residual_floor = 0.06;  ///< ...and above this residual RMS (m, >= 0)
  int min_matches = 100;         ///< fewer matches say too little to suspect an update (>= 1)
  /// suspect updates in a row make a divergence (0: the residual test is off, the default: on
  /// the crash runs it fired at the first metres of motion, where the residuals rise from the
  /// standstill's, and the map it then kept out starved the run; only saturation triggers)
  int suspect_updates = 0;
  int settle_updates = 10;  ///< updates in a row with a settled velocity end a disturbance (>= 1)
  /// m/s, the velocity std (largest axis) at or below which an update counts as settled (> 0;
  /// ~0.01 m/s while driving normally, 1 m/s after a reset)
  double settle_vel_std = 0.03;
  double vel_std = 1.0;    ///< m/s, velocity std at least after a reset (> 0)
  double pos_std = 0.05;   ///< m, added to the position std after a reset (>= 0)
  double rot_std = 0.005;  ///< rad, added to the rotation std after a reset (>= 0)
  /// s, before the onset: slices kept out of the map (the drift began before it showed), and
  /// the biases restored are the last ones from before it (>= 0)
  double lookback = 0.2;
};

/// Preprocessing: which points of the stream the core uses, and how many per slice.
struct PreprocessParams {
  double min_range = 1.0;    ///< m, closer points (the car itself) are never used; >= 0
  double max_range = 150.0;  ///< m, farther points are not used; > min_range
  double voxel = 0.5;        ///< m, voxel filter on a slice before matching (first point per
                             ///< voxel, time order kept; 0 = off)
  int max_points = 0;        ///< after the voxel filter, keep at most this many (evenly; 0 = all)
  int keep_every = 1;        ///< of the points in range, keep every n-th as they arrive (>= 1)
};

/// Odometry: the pipeline's schedule and real-time rule.
struct OdometryParams {
  /// Δt schedule since start: {until_s, dt_s}, then final_dt (seed §5.1.1 "localize intensively").
  std::vector<std::pair<double, double>> dt_schedule = {{0.5, 0.1}, {1.0, 0.05}};
  double final_dt = 0.02;  ///< s, Δt once the schedule has ended
  /// true: one slice per LiDAR rotation (Δt = the sweep period, the schedule unused), as a
  /// per-scan odometry updates once at each scan's end (Fast-LIO2)
  bool slice_per_rotation = false;
  bool realtime = false;        ///< true: measure processing time and drop what cannot be processed
  double cpu_time_scale = 1.0;  ///< multiplies the measured processing time (emulates a slower CPU)
  bool output_imu_rate = false;  ///< step() also returns the IMU-rate propagated states
  double max_wait = 0.2;         ///< s, a stream this far behind the other is treated as lost
  bool map_degenerate = false;   ///< false: points of degenerate updates are kept out of the map
  /// s: once updates have been skipped (too few matches: the map has nothing there yet) for
  /// this long, the slices are mapped with the predicted pose so that a starving map can grow
  /// again; shorter gaps (e.g. a fast spin) stay out of the map. Negative: never.
  double map_unmatched_after = -1.0;
};

/// Facts about the sensors (not tunables): what the rig is, as far as the core knows it.
struct SensorSetup {
  double lidar_sweep_period = 0.1;  ///< s, one LiDAR revolution (> 0)
  /// LiDAR-IMU extrinsic prior, pose of L in B (estimated online with
  /// LocalizerParams::estimate_extrinsics).
  Eigen::Vector3d p_imu_lidar = Eigen::Vector3d::Zero();       ///< m
  Eigen::Vector3d rotvec_imu_lidar = Eigen::Vector3d::Zero();  ///< rad, rotation vector of L in B
  /// s, prior of the LiDAR-IMU time offset, LiDAR clock minus IMU clock (State::lidar_time_offset;
  /// estimated online with LocalizerParams::estimate_time_offset, else trusted as given);
  /// |value| < accumulator.horizon / 2
  double lidar_time_offset = 0.0;
};

/// Every tunable, with defaults (LIMO-Velo's; presets.hpp has the named configurations).
struct Params {
  std::string preset = "limo";  ///< the named configuration these values started from
  AccumulatorParams accumulator;
  PreprocessParams preprocess;
  ImuParams imu;
  LocalizerParams localizer;
  MapperParams mapper;
  OdometryParams odometry;
  FusedMapParams fused_map;
  ConeMapParams cone_map;
  DynamicParams dynamic;
  RecoveryParams recovery;
};

}  // namespace limo
