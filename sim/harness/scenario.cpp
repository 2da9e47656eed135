#include "harness/scenario.hpp"

#include <algorithm>
#include <cmath>

#include "harness/realism.hpp"
#include "limo/presets.hpp"
#include "limo/sim/sensors/random.hpp"
#include "limo/sim/world/track_io.hpp"
#include "limo/so3.hpp"

// The YAML binding of every struct a scenario holds. Each `describe` lives in its struct's
// namespace (found by argument-dependent lookup) and names each field once; units are in the
// key names where they are not SI base units (`_deg`, `_hz`).

namespace limo {
namespace cfg = limo::sim::config;
using cfg::Binder;
using cfg::Check;
using cfg::Range;

constexpr auto enum_names(Rematch) {
  return std::array<std::pair<Rematch, std::string_view>, 2>{{
      {Rematch::kEveryIteration, "every_iteration"},
      {Rematch::kAfterConvergence, "after_convergence"},
  }};
}
constexpr auto enum_names(ResidualGate) {
  return std::array<std::pair<ResidualGate, std::string_view>, 2>{{
      {ResidualGate::kAbsolute, "absolute"},
      {ResidualGate::kRangeScaled, "range_scaled"},
  }};
}

constexpr auto enum_names(MapBackend) {
  return std::array<std::pair<MapBackend, std::string_view>, 2>{{
      {MapBackend::kIkdTree, "ikd_tree"},
      {MapBackend::kVoxelHash, "voxel_hash"},
  }};
}
constexpr auto enum_names(VoxelKeep) {
  return std::array<std::pair<VoxelKeep, std::string_view>, 2>{{
      {VoxelKeep::kFirst, "first"},
      {VoxelKeep::kNearestCentre, "nearest_centre"},
  }};
}

constexpr auto enum_names(DynamicParams::Mode) {
  return std::array<std::pair<DynamicParams::Mode, std::string_view>, 3>{{
      {DynamicParams::Mode::kOff, "off"},
      {DynamicParams::Mode::kDetect, "detect"},
      {DynamicParams::Mode::kOracle, "oracle"},
  }};
}

void describe(Binder& b, AccumulatorParams& s) {
  b.field("horizon", s.horizon, Range::above(0), "s, data kept before release");
}
void describe(Binder& b, PreprocessParams& s) {
  b.field("min_range", s.min_range, Range::at_least(0), "m, closer points are not used");
  b.field("max_range", s.max_range, Range::above(0), "m, farther points are not used");
  b.field("voxel", s.voxel, Range::at_least(0), "m, slice voxel filter before matching (0 = off)");
  b.field("max_points", s.max_points, Range::at_least(0),
          "per slice after the voxel filter (0 = all)");
  b.field("keep_every", s.keep_every, Range::at_least(1), "keep every n-th point in range");
  b.require(s.min_range < s.max_range, "min_range must be below max_range");
}
void describe(Binder& b, ImuParams& s) {
  b.field("gyr_noise_density", s.gyr_noise_density, Range::above(0), "rad/s/sqrt(Hz)");
  b.field("acc_noise_density", s.acc_noise_density, Range::above(0), "m/s^2/sqrt(Hz)");
  b.field("gyr_random_walk", s.gyr_random_walk, Range::above(0), "rad/s^2/sqrt(Hz)");
  b.field("acc_random_walk", s.acc_random_walk, Range::above(0), "m/s^3/sqrt(Hz)");
  b.field("gyr_range", s.gyr_range, Range::above(0), "rad/s, full scale");
  b.field("acc_range", s.acc_range, Range::above(0), "m/s^2, full scale");
  b.field("saturation_margin", s.saturation_margin, Range{0.5, 1.0}, "share of the range");
  b.field("gyr_saturated_density", s.gyr_saturated_density, Range::above(0), "rad/s/sqrt(Hz)");
  b.field("acc_saturated_density", s.acc_saturated_density, Range::above(0), "m/s^2/sqrt(Hz)");
  b.field("init_duration", s.init_duration, Range::above(0), "s, static start-up");
  b.field("max_gap", s.max_gap, Range::above(0), "s, longer spacing is an IMU gap");
  b.field("gyr_gap_density", s.gyr_gap_density, Range::at_least(0), "rad/s/sqrt(Hz), in a gap");
  b.field("acc_gap_density", s.acc_gap_density, Range::at_least(0), "m/s^2/sqrt(Hz), in a gap");
  b.field("bridge_with_lidar", s.bridge_with_lidar,
          "in a gap, the LiDAR-corrected motion stands in for the IMU (else the last sample)");
  b.field("bridge_rate", s.bridge_rate, Range::above(0), "Hz, rate of the bridging samples");
  b.field("bridge_slices", s.bridge_slices, Range{1, 100}, "the rate over this many last slices");
}
void describe(Binder& b, LocalizerParams& s) {
  b.field("num_neighbours", s.num_neighbours, Range{3, 50}, "map points per plane");
  b.field("max_neighbour_distance", s.max_neighbour_distance, Range::above(0), "m");
  b.field("plane_threshold", s.plane_threshold, Range::above(0), "m");
  b.field("min_plane_spread", s.min_plane_spread, Range::at_least(0), "m, across the main line");
  b.field("max_residual", s.max_residual, Range::above(0), "m, residual_gate: absolute");
  b.field("residual_gate", s.residual_gate,
          "absolute (|r| <= max_residual) or range_scaled (|r| < sqrt(range)/9, Fast-LIO2)");
  b.field("rematch", s.rematch,
          "every_iteration (LIMO-Velo) or after_convergence (Fast-LIO2's IKFoM rule)");
  b.field("wide_neighbours", s.wide_neighbours, Range::at_least(0),
          "second, wider plane fit when the first neighbours lie on a line (0 = off)");
  b.field("rematch_distance", s.rematch_distance, Range::at_least(0),
          "m, an iteration searches again the neighbours of points that moved this far (0 = all)");
  b.field("robust_scale", s.robust_scale, Range::at_least(0),
          "m, Cauchy residual weights (0 = off)");
  b.field("lidar_noise", s.lidar_noise, Range::above(0), "m^2");
  b.field("map_noise", s.map_noise, Range::at_least(0), "m^2, map points across their surface");
  b.field("angular_noise", s.angular_noise, Range::at_least(0),
          "rad, ray direction error (weights edge-on planes by range)");
  b.field("max_iterations", s.max_iterations, Range{1, 50}, "IEKF iterations");
  b.field("convergence", s.convergence, Range::above(0), "error-state step norm");
  b.field("min_matches", s.min_matches, Range::at_least(1), "fewer: no update");
  b.field("degeneracy_threshold", s.degeneracy_threshold, Range::at_least(0), "seed §5.1.1");
  b.field("estimate_extrinsics", s.estimate_extrinsics, "online LiDAR-IMU extrinsics");
  b.field("lever_arm_start_coupling", s.lever_arm_start_coupling,
          "start position as uncertain as the lever arm (calibration runs with roll/pitch)");
  b.field("init_rot_std", s.init_rot_std, Range::above(0), "rad");
  b.field("init_pos_std", s.init_pos_std, Range::above(0), "m");
  b.field("init_vel_std", s.init_vel_std, Range::above(0), "m/s");
  b.field("init_bias_gyr_std", s.init_bias_gyr_std, Range::above(0), "rad/s");
  b.field("init_bias_acc_std", s.init_bias_acc_std, Range::above(0), "m/s^2");
  b.field("init_gravity_std", s.init_gravity_std, Range::above(0), "m/s^2");
  b.field("init_ext_rot_std", s.init_ext_rot_std, Range::above(0), "rad");
  b.field("init_ext_pos_std", s.init_ext_pos_std, Range::above(0), "m");
  b.field("estimate_time_offset", s.estimate_time_offset,
          "online LiDAR-IMU time offset (LiDAR clock minus IMU clock)");
  b.field("init_time_offset_std", s.init_time_offset_std, Range::above(0), "s");
  b.field("time_offset_random_walk", s.time_offset_random_walk, Range::at_least(0),
          "s/sqrt(s), lets the offset follow a clock drift");
  b.field("max_rms_reliable", s.max_rms_reliable, Range::above(0), "m");
}
void describe(Binder& b, MapperParams& s) {
  b.field("backend", s.backend,
          "ikd_tree (incremental kd-tree, exact k-NN) or voxel_hash (hash of small voxels, "
          "k-NN over the 27 cells around the query)");
  b.field("voxel", s.voxel, Range::above(0), "m, one map point per voxel");
  b.field("voxel_keep", s.voxel_keep,
          "which point a map voxel keeps: first (the first it received) or nearest_centre (the "
          "ikd-Tree paper's: replaced by any point nearer the voxel's centre)");
  b.field("local_map_half_size", s.local_map_half_size, Range::above(0), "m");
  b.field("box_move_margin", s.box_move_margin, Range::above(0), "m");
  b.field("offline", s.offline, "map a rotation once it ended (seed §5.1.2)");
  b.field("hash_max_cells", s.hash_max_cells, Range::at_least(1),
          "voxel_hash: cells of 2 x 2 x 2 voxels kept at most (least recently updated dropped)");
  b.field("hash_search_rings", s.hash_search_rings, Range{1, 4},
          "voxel_hash: shells of cells searched around the query's (exact within 2 x this voxels)");
}
void describe(Binder& b, FusedMapParams& s) {
  b.field("enabled", s.enabled, "keep the fused map (the map as a product: map_fused.ply, cones)");
  b.field("voxel", s.voxel, Range::above(0), "m, one fused point (the mean) per voxel");
  b.field("max_range", s.max_range, Range::above(0), "m, farther points are not fused");
  b.field("max_voxels", s.max_voxels, Range{1, 1e8},
          "voxels held at most (the table, 43 bytes a voxel, is allocated at the first point)");
}
void describe(Binder& b, ConeShape& s) {
  b.field("height", s.height, Range::above(0), "m, ground to tip");
  b.field("plate", s.plate, Range::at_least(0), "m, base plate thickness");
  b.field("bottom_radius", s.bottom_radius, Range::above(0), "m, body radius on the plate");
  b.field("top_radius", s.top_radius, Range::at_least(0), "m, body radius at the tip");
}
void describe(Binder& b, ConeMapParams& s) {
  b.field("ground_cell", s.ground_cell, Range::above(0), "m, cells of the ground height");
  b.field("min_height", s.min_height, Range::at_least(0), "m above ground, lower is ground");
  b.field("max_height", s.max_height, Range::above(0), "m above ground, higher is not a cone");
  b.field("cluster_radius", s.cluster_radius, Range::above(0), "m, cluster linkage in x-y");
  b.field("min_points", s.min_points, Range::at_least(3), "fused points a cone needs");
  b.field("max_extent", s.max_extent, Range::above(0), "m, widest cluster (x-y box diagonal)");
  b.field("min_cone_height", s.min_cone_height, Range::above(0), "m, lowest cone");
  b.field("big_height", s.big_height, Range::above(0), "m, clusters this tall are big cones");
  b.field("yellow_ratio", s.yellow_ratio, Range::above(0), "stripe/body intensity: below: yellow");
  b.field("blue_ratio", s.blue_ratio, Range::above(0), "stripe/body intensity: above: blue");
  b.field("small", s.small);
  b.field("big", s.big);
}
void describe(Binder& b, DynamicParams& s) {
  b.field("mode", s.mode,
          "off (map every point), detect (free-space test) or oracle (the simulator's labels)");
  b.field("azimuth_bins", s.azimuth_bins, Range{90, 36000}, "detector cells per ring and turn");
  b.field("lag_rotations", s.lag_rotations, Range{2, 50}, "rotations back of the slow-mover test");
  b.field("margin", s.margin, Range::at_least(0), "m, a beam must pass a point by this much");
  b.field("margin_per_m", s.margin_per_m, Range{0, 0.99}, "m per m of the beam's range, added");
  b.field("max_range", s.max_range, Range::above(0), "m, farther points are not tested");
  b.field("cell", s.cell, Range::above(0), "m, mask cell edge (one verdict per cell)");
  b.field("mask_seconds", s.mask_seconds, Range::at_least(0),
          "s, a cell stays out of localization after its last dynamic point");
}
void describe(Binder& b, RecoveryParams& s) {
  b.field("enabled", s.enabled, "detect divergence (saturated IMU, bad registration) and recover");
  b.field("baseline_updates", s.baseline_updates, Range{5, 100000},
          "healthy updates in the residual baseline");
  b.field("residual_factor", s.residual_factor, Range::above(1), "suspect above this x baseline");
  b.field("residual_floor", s.residual_floor, Range::at_least(0), "m, and above this RMS");
  b.field("min_matches", s.min_matches, Range{1, 1000000}, "matches to suspect an update");
  b.field("suspect_updates", s.suspect_updates, Range{0, 1000},
          "suspect in a row: diverged (0: residual test off)");
  b.field("settle_updates", s.settle_updates, Range{1, 100000}, "settled in a row: recovered");
  b.field("settle_vel_std", s.settle_vel_std, Range::above(0),
          "m/s, an update counts as settled at or below this velocity std");
  b.field("vel_std", s.vel_std, Range::above(0), "m/s, velocity std at least after a reset");
  b.field("pos_std", s.pos_std, Range::at_least(0), "m, added to the position std at a reset");
  b.field("rot_std", s.rot_std, Range::at_least(0), "rad, added to the rotation std at a reset");
  b.field("lookback", s.lookback, Range::at_least(0),
          "s before the onset kept out of the map; biases restored from before it");
}
void describe(Binder& b, OdometryParams& s) {
  // The schedule is stored as pairs in the core; YAML shows [[until_s, dt_s], ...].
  std::vector<std::array<double, 2>> schedule;
  for (const auto& [until, dt] : s.dt_schedule) schedule.push_back({until, dt});
  b.field("dt_schedule", schedule, Range::above(0), "[[until_s, dt_s], ...] since start");
  s.dt_schedule.clear();
  for (const auto& e : schedule) s.dt_schedule.emplace_back(e[0], e[1]);
  b.field("final_dt", s.final_dt, Range::above(0), "s, slice length after the schedule");
  b.field("slice_per_rotation", s.slice_per_rotation,
          "one slice per LiDAR rotation (per-scan odometry; the schedule unused)");
  b.field("cpu_time_scale", s.cpu_time_scale, Range::above(0), "realtime: slower CPU");
  b.field("output_imu_rate", s.output_imu_rate, "also output IMU-rate states");
  b.field("max_wait", s.max_wait, Range::above(0), "s, a stream this late counts as lost");
  b.field("map_degenerate", s.map_degenerate, "map the points of degenerate updates");
  b.field("map_unmatched_after", s.map_unmatched_after, Range{},
          "s without updates after which unmatched slices are mapped (< 0: never)");
  // realtime follows the scenario's mode (resolve).
}
namespace {
bool is_preset_name(const std::string& name) {
  const std::vector<std::string> names = preset_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}
}  // namespace

void describe(Binder& b, Params& s) {
  // `preset` picks a named configuration (presets.hpp); the keys below it override it.
  std::string preset = s.preset;
  b.field("preset", preset,
          Check{is_preset_name, "must be a core preset (limo, fastlio2; see presets.hpp)"},
          "named configuration; the other core keys override it");
  if (preset != s.preset) s = preset_params(preset);
  b.field("accumulator", s.accumulator);
  b.field("preprocess", s.preprocess);
  b.field("imu", s.imu);
  b.field("localizer", s.localizer);
  b.field("mapper", s.mapper);
  b.field("odometry", s.odometry);
  b.field("fused_map", s.fused_map);
  b.field("cone_map", s.cone_map);
  b.field("dynamic", s.dynamic);
  b.field("recovery", s.recovery);
}
}  // namespace limo

namespace limo::sim::world {
using config::Binder;
using config::Range;

constexpr auto enum_names(Manoeuvre::Trigger) {
  return std::array<std::pair<Manoeuvre::Trigger, std::string_view>, 2>{{
      {Manoeuvre::Trigger::kTime, "time"},
      {Manoeuvre::Trigger::kDistance, "distance"},
  }};
}
constexpr auto enum_names(ActorKind) {
  return std::array<std::pair<ActorKind, std::string_view>, 2>{{
      {ActorKind::kCar, "car"},
      {ActorKind::kMarshal, "marshal"},
  }};
}
void describe(Binder& b, ActorSpec& s) {
  b.field("kind", s.kind, "car (drives along the centreline) or marshal (walks back and forth)");
  b.field("s", s.s, Range{}, "m, centreline arc length of the start (negative: before the line)");
  b.field("lateral", s.lateral, Range{}, "m, to the left of the centreline (negative: right)");
  b.field("speed", s.speed, Range{0, 99}, "m/s");
  b.field("span", s.span, Range::above(0), "m, marshal: length of the walk along the track");
  b.field("start_time", s.start_time, Range::at_least(0), "s of simulated time the motion starts");
}
constexpr auto enum_names(Manoeuvre::Kind) {
  return std::array<std::pair<Manoeuvre::Kind, std::string_view>, 7>{{
      {Manoeuvre::Kind::kTargetSpeed, "target_speed"},
      {Manoeuvre::Kind::kSteer, "steer"},
      {Manoeuvre::Kind::kThrottle, "throttle"},
      {Manoeuvre::Kind::kBrake, "brake"},
      {Manoeuvre::Kind::kYawImpulse, "yaw_impulse"},
      {Manoeuvre::Kind::kCoast, "coast"},
      {Manoeuvre::Kind::kReverse, "reverse"},
  }};
}

void describe(Binder& b, AccelerationParams& s) {
  b.field("length", s.length, Range::above(0), "m, start to finish");
  b.field("braking_length", s.braking_length, Range::above(0), "m, after the finish");
  b.field("track_width", s.track_width, Range::above(0), "m");
  b.field("cone_spacing", s.cone_spacing, Range::above(0), "m");
  b.field("start_offset", s.start_offset, Range::at_least(0), "m, behind the start line");
}
void describe(Binder& b, SkidpadParams& s) {
  b.field("centre_distance", s.centre_distance, Range::above(0), "m");
  b.field("inner_diameter", s.inner_diameter, Range::above(0), "m");
  b.field("track_width", s.track_width, Range::above(0), "m");
  b.field("cone_spacing", s.cone_spacing, Range::above(0), "m");
  b.field("lead_in", s.lead_in, Range::above(0), "m");
}
void describe(Binder& b, TrackdriveParams& s) {
  b.field("mean_radius", s.mean_radius, Range::above(5), "m");
  b.field("radius_variation", s.radius_variation, Range{0, 0.6}, "relative");
  b.field("harmonics", s.harmonics, Range{1, 12}, "random harmonics");
  b.field("track_width", s.track_width, Range::above(0), "m");
  b.field("cone_spacing", s.cone_spacing, Range::above(0), "m");
  b.field("min_radius", s.min_radius, Range::above(0), "m");
  b.field("seed", s.seed, "layout RNG seed");
}
void describe(Binder& b, SurroundingsOptions& s) {
  b.field("enabled", s.enabled, "barriers, tyre walls, buildings");
  b.field("barriers", s.barriers);
  b.field("tyre_walls", s.tyre_walls);
  b.field("buildings", s.buildings);
  b.field("margin", s.margin, Range::above(0), "m, outside the cones' bounding box");
  b.field("seed", s.seed, "building placement seed");
}
void describe(Binder& b, DriverParams& s) {
  b.field("lookahead_min", s.lookahead_min, Range::above(0), "m");
  b.field("lookahead_gain", s.lookahead_gain, Range::at_least(0), "s");
  b.field("max_speed", s.max_speed, Range::above(0), "m/s");
  b.field("max_lateral_acc", s.max_lateral_acc, Range::above(0), "m/s^2");
  b.field("max_long_acc", s.max_long_acc, Range::above(0), "m/s^2");
  b.field("max_long_dec", s.max_long_dec, Range::above(0), "m/s^2");
  b.field("speed_kp", s.speed_kp, Range::at_least(0), "1/(m/s)");
  b.field("speed_ki", s.speed_ki, Range::at_least(0), "1/m");
  b.field("brake_at_end", s.brake_at_end, "open tracks: stop after the end");
}
void describe(Binder& b, Manoeuvre& s) {
  b.field("trigger", s.trigger, "time (s of sim time) or distance (m driven)");
  b.field("at", s.at, Range::at_least(0), "s or m");
  b.field("duration", s.duration, Range::above(0), "s (.inf: for good)");
  b.field("kind", s.kind, "target_speed, steer, throttle, brake, yaw_impulse, coast, reverse");
  b.field("value", s.value, "m/s, rad, 0..1 or N m");
}
void describe(Binder& b, Mount& s) {
  b.field("xyz", s.xyz, "m, chassis frame");
  b.angle_deg("rpy_deg", s.rpy, Range{-180, 180}, "roll, pitch, yaw, deg");
}
void describe(Binder& b, ImuIsolator& s) {
  b.field("enabled", s.enabled, "false: the IMU bolted to the chassis");
  b.field("natural_frequency", s.natural_frequency, Range{1, 250}, "Hz, of each of its six modes");
  b.field("damping_ratio", s.damping_ratio, Range{0, 2}, "-");
  b.field("mass", s.mass, Range::above(0), "kg, IMU and bracket");
  b.field("size", s.size, Range::above(0), "m, edge of the IMU block (rotational inertia)");
}
void describe(Binder& b, DrivetrainVibration& s) {
  b.field("enabled", s.enabled, "rotating unbalance of motor rotors and wheels");
  b.field("gear_ratio", s.gear_ratio, Range::above(0), "motor turns per wheel turn");
  b.field("rotor_mass", s.rotor_mass, Range::at_least(0), "kg");
  b.field("rotor_balance_grade", s.rotor_balance_grade, Range::at_least(0),
          "mm/s, ISO 21940-11 grade G");
  b.field("rotor_max_rpm", s.rotor_max_rpm, Range::above(0), "rpm, the grade's service speed");
  b.field("wheel_balance_grade", s.wheel_balance_grade, Range::at_least(0),
          "mm/s, ISO 21940-11 grade G of wheel and tyre");
  b.field("wheel_max_speed", s.wheel_max_speed, Range::above(0),
          "m/s, car speed at the wheel grade's service speed");
  b.field("rotor_harmonics", s.rotor_harmonics, Range::at_least(0),
          "[[order, share of the 1x force], ...]");
}
void describe(Binder& b, CarParams& s) {
  // The parameters a scenario changes; the rest keep CarParams' defaults.
  b.field("chassis_mass", s.chassis_mass, Range::above(0), "kg");
  b.field("max_wheel_torque", s.max_wheel_torque, Range::above(0), "N m per wheel");
  b.field("max_power", s.max_power, Range::above(0), "W");
  b.angle_deg("max_steer_deg", s.max_steer, Range{1, 60}, "deg");
  b.field("traction_control", s.traction_control, "cut drive torque past the slip peak");
  b.field("abs", s.abs, "cut brake torque past the slip peak");
  b.field("imu_mount", s.imu_mount, "IMU on the chassis (body frame B)");
  b.field("lidar_mount", s.lidar_mount, "LiDAR on the chassis (frame L)");
  b.field("tyre_vertical_stiffness", s.tyre_vertical_stiffness, Range::above(0),
          "N/m, tyre radial rate (on a modelled road)");
  b.field("tyre_vertical_damping", s.tyre_vertical_damping, Range::at_least(0),
          "N s/m (on a modelled road)");
  b.field("imu_isolator", s.imu_isolator);
  b.field("drivetrain_vibration", s.drivetrain_vibration);
}
constexpr auto enum_names(RoadClass) {
  return std::array<std::pair<RoadClass, std::string_view>, 10>{{
      {RoadClass::kNone, "none"},
      {RoadClass::kSmooth, "smooth"},
      {RoadClass::kA, "A"},
      {RoadClass::kB, "B"},
      {RoadClass::kC, "C"},
      {RoadClass::kD, "D"},
      {RoadClass::kE, "E"},
      {RoadClass::kF, "F"},
      {RoadClass::kG, "G"},
      {RoadClass::kH, "H"},
  }};
}
void describe(Binder& b, KerbProfile& s) {
  b.field("offset", s.offset, Range::at_least(0), "m, boundary line to the kerb's inner edge");
  b.field("rise", s.rise, Range::above(0), "m, inner ramp");
  b.field("top", s.top, Range::at_least(0), "m, flat top");
  b.field("fall", s.fall, Range::above(0), "m, outer ramp");
  b.field("height", s.height, Range{0, 0.3}, "m");
}
void describe(Binder& b, RoadOptions& s) {
  b.field("class", s.road_class,
          "none (the ideal plane), smooth (tyre model, flat), or ISO 8608 class A-H");
  b.field("gd_n0", s.gd_n0, Range::at_least(0), "m^3, Gd(0.1 cycles/m) instead of the class's");
  b.field("waviness", s.waviness, Range{1, 4}, "PSD exponent (ISO: 2)");
  b.field("min_frequency", s.min_frequency, Range::at_least(1e-3), "cycles/m");
  b.field("max_frequency", s.max_frequency, Range::above(0),
          "cycles/m (capped at 1 / (4 resolution))");
  b.field("resolution", s.resolution, Range::above(0), "m, height-field grid spacing");
  b.field("margin", s.margin, Range::at_least(0), "m, grid beyond the track's bounding box");
  b.field("taper", s.taper, Range::at_least(0), "m, outer margin where the roughness fades");
  b.field("seed", s.seed, "roughness seed (null: from the scenario seed)");
  b.field("kerbs", s.kerbs, "kerbs along both boundary lines");
  b.field("kerb", s.kerb);
  b.require(s.taper <= s.margin, "taper must not exceed margin");
  b.require(!s.gd_n0 || s.modelled(), "gd_n0 needs a road class other than none");
}
void describe(Binder& b, FrictionPatch& s) {
  b.field("polygon", s.polygon, "m, world [x, y] vertices, any winding");
  b.field("mu", s.mu, Range::above(0), "friction inside");
  b.require(s.polygon.size() >= 3, "a patch polygon needs at least 3 vertices");
}
void describe(Binder& b, GroundFriction& s) {
  b.field("mu", s.mu_default, Range::above(0), "friction outside the patches");
  b.field("patches", s.patches, "low-grip polygons (the last one containing a point wins)");
}
}  // namespace limo::sim::world

namespace limo::sim::sensors {
using config::Binder;
using config::Check;
using config::Range;

void describe(Binder& b, ImuNoise& s) {
  b.field("accelerometer_noise_density", s.accelerometer_noise_density, Range::at_least(0),
          "m/s^2/sqrt(Hz)");
  b.field("accelerometer_random_walk", s.accelerometer_random_walk, Range::at_least(0),
          "m/s^3/sqrt(Hz)");
  b.field("gyroscope_noise_density", s.gyroscope_noise_density, Range::at_least(0),
          "rad/s/sqrt(Hz)");
  b.field("gyroscope_random_walk", s.gyroscope_random_walk, Range::at_least(0), "rad/s^2/sqrt(Hz)");
  b.field("accelerometer_turn_on_bias", s.accelerometer_turn_on_bias, Range::at_least(0),
          "m/s^2, 1-sigma");
  b.field("gyroscope_turn_on_bias", s.gyroscope_turn_on_bias, Range::at_least(0), "rad/s, 1-sigma");
}
void describe(Binder& b, ImuErrors& s) {
  b.field("accelerometer_scale_factor", s.accelerometer_scale_factor, Range{0, 0.5},
          "-, 1-sigma per axis, one draw per unit");
  b.field("gyroscope_scale_factor", s.gyroscope_scale_factor, Range{0, 0.5}, "-, 1-sigma per axis");
  b.field("accelerometer_misalignment", s.accelerometer_misalignment, Range{0, 0.5},
          "rad, 1-sigma of each cross-axis term");
  b.field("gyroscope_misalignment", s.gyroscope_misalignment, Range{0, 0.5},
          "rad, 1-sigma of each cross-axis term");
  b.field("gyroscope_g_sensitivity", s.gyroscope_g_sensitivity, Range::at_least(0),
          "rad/s per m/s^2, 1-sigma of each term");
  b.field("accelerometer_bias_instability", s.accelerometer_bias_instability, Range::at_least(0),
          "m/s^2, Allan-deviation minimum (Gauss-Markov)");
  b.field("gyroscope_bias_instability", s.gyroscope_bias_instability, Range::at_least(0),
          "rad/s, Allan-deviation minimum (Gauss-Markov)");
  b.field("accelerometer_bias_correlation_time", s.accelerometer_bias_correlation_time,
          Range::above(0), "s, Gauss-Markov tau");
  b.field("gyroscope_bias_correlation_time", s.gyroscope_bias_correlation_time, Range::above(0),
          "s, Gauss-Markov tau");
}

namespace {
bool is_imu_profile_name(const std::string& name) {
  if (name == "custom") return true;
  try {
    imu_profile(name);
    return true;
  } catch (const std::invalid_argument&) {
    return false;
  }
}
}  // namespace

void describe(Binder& b, ImuConfig& s) {
  // `profile` picks a datasheet profile (noise, errors, ranges); the keys below override it.
  std::string profile = s.profile;
  b.field("profile", profile,
          Check{is_imu_profile_name,
                "must be custom or a known IMU profile (mti-630, mti-300, bmi270)"},
          "datasheet profile; the other keys override it");
  if (profile != s.profile) s = apply_imu_profile(s, profile);
  b.field("rate", s.rate, Range{1, 1000}, "Hz, output rate (<= the 1 kHz physics)");
  b.field("noise", s.noise);
  b.field("errors", s.errors);
  b.field("accelerometer_range", s.accelerometer_range, Range::above(0), "m/s^2, saturation");
  b.field("gyroscope_range", s.gyroscope_range, Range::above(0), "rad/s, saturation");
  b.field("accelerometer_resolution", s.accelerometer_resolution, Range::at_least(0), "m/s^2");
  b.field("gyroscope_resolution", s.gyroscope_resolution, Range::at_least(0), "rad/s");
  b.field("timestamp_jitter", s.timestamp_jitter, Range::at_least(0), "s, 1-sigma");
  // seed and stream derive from the scenario seed (resolve).
}

namespace {
bool is_lidar_model_name(const std::string& name) {
  try {
    lidar_model(name);
    return true;
  } catch (const std::invalid_argument&) {
    return false;
  }
}
}  // namespace

void describe(Binder& b, LidarModel& s) {
  // `model` picks a built-in table; the keys below it override its fields.
  std::string model = s.name;
  b.field("model", model,
          Check{is_lidar_model_name,
                "must be a known LiDAR (VLP-16, HDL-32E, HDL-64E, OS1-64, OS1-128)"},
          "built-in model; the other keys override its table");
  if (model != s.name) s = lidar_model(model);
  b.field("rotation_rate", s.rotation_rate, Range{1, 40}, "Hz");
  b.field("columns", s.columns, Range{16, 8192}, "firing sequences per revolution");
  b.field("min_range", s.min_range, Range::at_least(0), "m");
  b.field("max_range", s.max_range, Range::above(1), "m");
  b.field("range_noise_sigma", s.range_noise_sigma, Range::at_least(0), "m, 1-sigma");
  b.field("dropout_probability", s.dropout_probability, Range{0, 1}, "-");
  b.field("dropout_range_start", s.dropout_range_start, Range::at_least(0),
          "m, dropout grows to 1 at max_range from here (0 = off)");
  b.angle_deg("beam_divergence_horizontal_deg", s.beam_divergence_horizontal, Range{0, 5},
              "deg, full angle along the scan (used by lidar_effects)");
  b.angle_deg("beam_divergence_vertical_deg", s.beam_divergence_vertical, Range{0, 5},
              "deg, full angle across the scan (used by lidar_effects)");
  b.field("detection_range", s.detection_range, Range::at_least(0),
          "m, datasheet range at detection_reflectivity (0 = no threshold)");
  b.field("detection_reflectivity", s.detection_reflectivity, Range{0, 1},
          "-, reflectivity of the datasheet's detection range");
  b.field("echo_separation", s.echo_separation, Range::at_least(0),
          "m, closer echoes merge into one (mixed) return");
  b.require(s.min_range < s.max_range, "min_range must be below max_range");
  b.require((s.detection_range > 0) == (s.detection_reflectivity > 0),
            "detection_range and detection_reflectivity are set together (both 0 = no threshold)");
}

void describe(Binder& b, LidarEffects& s) {
  b.field(
      "footprint_rays", s.footprint_rays,
      Check{[](int n) { return n == 1 || n == 7 || n == 19 || n == 37; }, "must be 1, 7, 19 or 37"},
      "rays per beam over the divergence footprint (1 = a single ray)");
  b.field("detection_threshold", s.detection_threshold,
          "drop returns weaker than the datasheet's range at its reflectivity");
  b.field("footprint_range_noise", s.footprint_range_noise,
          "add the footprint's range spread (pulse stretching) to the range noise");
  b.angle_deg("spin_phase_jitter_deg", s.spin_phase_jitter, Range{0, 10},
              "deg, 1-sigma head phase error per revolution (0 = off)");
  b.field("footprint_adaptive", s.footprint_adaptive,
          "cast the footprint only where a neighbour's ray tells of an edge (else: every pixel)");
  b.field("footprint_plane_tolerance", s.footprint_plane_tolerance, Range::above(0),
          "m, a neighbour's hit this far off the pixel's plane casts the footprint");
}

void describe(Binder& b, FaultConfig& s) {
  // Windows and sectors are pairs in YAML ([[t0, t1], ...]); the module stores structs.
  const auto pairs = [](const std::vector<TimeWindow>& w) {
    std::vector<std::array<double, 2>> out;
    for (const TimeWindow& e : w) out.push_back({e.t0, e.t1});
    return out;
  };
  const auto windows = [](const std::vector<std::array<double, 2>>& p) {
    std::vector<TimeWindow> out;
    for (const auto& e : p) out.push_back({e[0], e[1]});
    return out;
  };
  const auto window_ok =
      Check{[](const std::vector<std::array<double, 2>>& w) {
              return std::all_of(w.begin(), w.end(), [](const auto& e) { return e[1] >= e[0]; });
            },
            "each window must be [t0, t1] with t1 >= t0"};
  std::vector<std::array<double, 2>> lidar_loss = pairs(s.lidar_loss);
  b.field("lidar_loss", lidar_loss, Range::at_least(0), window_ok, "s, [[t0, t1], ...]");
  s.lidar_loss = windows(lidar_loss);
  std::vector<std::array<double, 2>> imu_loss = pairs(s.imu_loss);
  b.field("imu_loss", imu_loss, Range::at_least(0), window_ok, "s, [[t0, t1], ...]");
  s.imu_loss = windows(imu_loss);
  b.field("lidar_keep_every", s.lidar_keep_every, Range{1, 256}, "keep every n-th point");
  b.field("imu_rate", s.imu_rate,
          Check{[](double v) { return v == 0.0 || v >= 12.5; }, "must be 0 or >= 12.5 Hz"},
          "Hz, 0 = unchanged");
  b.field("lidar_time_offset", s.lidar_time_offset, Range{-0.5, 0.5},
          "s, added to every LiDAR stamp (LiDAR clock late if > 0)");
  b.field("lidar_clock_drift_ppm", s.lidar_clock_drift_ppm, Range{-1000, 1000},
          "ppm, LiDAR clock rate error: stamp + lidar_time_offset + 1e-6 ppm t");
  std::vector<std::array<double, 2>> sectors;
  for (const AzimuthSector& e : s.lost_sectors) sectors.push_back({e.from, e.to});
  b.angle_deg("lost_sectors_deg", sectors, Range{-180, 180}, "[[from, to], ...] deg");
  s.lost_sectors.clear();
  for (const auto& e : sectors) s.lost_sectors.push_back({e[0], e[1]});
  b.field("drop_point_time", s.drop_point_time, "points stamped with the sweep start");
  // sweep_period and sweep_phase follow the LiDAR model (resolve).
}
}  // namespace limo::sim::sensors

namespace limo::sim::harness {
using config::Binder;
using config::Check;
using config::Range;
namespace fs = std::filesystem;

constexpr auto enum_names(RunMode) {
  return std::array<std::pair<RunMode, std::string_view>, 2>{{
      {RunMode::kLockstep, "lockstep"},
      {RunMode::kRealtime, "realtime"},
  }};
}
constexpr auto enum_names(TrackSource) {
  return std::array<std::pair<TrackSource, std::string_view>, 4>{{
      {TrackSource::kFile, "file"},
      {TrackSource::kAcceleration, "acceleration"},
      {TrackSource::kSkidpad, "skidpad"},
      {TrackSource::kTrackdrive, "trackdrive"},
  }};
}

namespace {
const std::string_view kMetrics[] = {
    "sim_duration_s",
    "distance_m",
    "gt.peak_speed_mps",
    "gt.peak_yaw_rate_dps",
    "gt.speed_at_peak_yaw_mps",
    "error.seed_relative_pct",
    "error.ate_rmse_m",
    "error.rpe_1s_trans_m",
    "error.rpe_1s_rot_deg",
    "error.kitti_short_trans_pct",
    "error.kitti_short_rot_deg_per_m",
    "error.final_pos_err_m",
    "error.max_pos_err_m",
    "error.max_yaw_err_deg",
    "map.points",
    "map.rms_to_surface_m",
    "map.p95_to_surface_m",
    "map.registration_samples",
    "map.registration_rms_m",
    "map.registration_p95_m",
    "map.fused_points",
    "map.fused_rms_to_surface_m",
    "map.fused_p95_to_surface_m",
    "map.ghost_points",
    "map.fused_ghost_points",
    "dynamic.moving_returns",
    "dynamic.moving_offered",
    "dynamic.moving_mapped",
    "dynamic.moving_mapped_fraction",
    "dynamic.judged_dynamic",
    "dynamic.judged_next_to_mask",
    "dynamic.detector_recall",
    "dynamic.detector_precision",
    "dynamic.static_removed_fraction",
    "dynamic.masked_points",
    "cones.pos_err_p50_m",
    "cones.pos_err_p95_m",
    "cones.recall",
    "cones.false_cones",
    "cones.colour_accuracy",
    "cones.estimated",
    "cones.visible",
    "cones.matched",
    "track_limits.lateral_err_p95_m",
    "track_limits.crossings_gt",
    "track_limits.crossings_detected",
    "track_limits.crossings_false",
    "track_limits.crossings_missed",
    "track_limits.cone_hits",
    "timing.core_cpu_s",
    "timing.core_realtime_factor",
    "timing.run_wall_s",
    "timing.run_realtime_factor",
    "timing.update_ms_p50",
    "timing.update_ms_p99",
    "timing.state_rate_hz",
    "timing.dropped_slices",
    "timing.peak_rss_mb",
    "timing.rss_end_mb",
    "timing.rss_growth_mb_per_km",
    "timing.rss_net_growth_mb_per_km",
    "timing.record_end_mb",
    "inputs.lidar_points",
    "inputs.lidar_points_used",
    "inputs.imu_samples",
    "inputs.lidar_lost_s",
    "inputs.imu_lost_s",
    "inputs.imu_saturated_steps",
    "impact.count",
    "impact.first_t_s",
    "impact.speed_before_mps",
    "impact.peak_acc_mps2",
    "impact.max_pos_err_after_2s_m",
    "impact.recovery_time_s",
    "recovery.events",
    "recovery.saturation_events",
    "recovery.resets",
    "recovery.recovered",
    "recovery.disturbed_s",
    "recovery.first_onset_t_s",
    "recovery.last_recovered_t_s",
    "extrinsics.final_rot_err_deg",
    "extrinsics.final_trans_err_m",
    "extrinsics.final_time_offset_s",
    "extrinsics.final_time_offset_err_s",
    "extrinsics.final_time_offset_std_s",
    "ride.road_height_std_m",
    "ride.suspension_travel_p99_m",
    "ride.wheel_off_ground_s",
    "ride.vertical_acc_std_mps2",
};

bool is_known_metric(const std::string& name) {
  return std::find(std::begin(kMetrics), std::end(kMetrics), name) != std::end(kMetrics);
}

const auto kFileExists =
    Check{[](const fs::path& p) { return p.empty() || fs::exists(p); }, "file not found"};
const auto kNotADirectory =
    Check{[](const fs::path& p) { return !fs::is_directory(p); }, "is a directory, not a file"};
}  // namespace

std::span<const std::string_view> known_metrics() {
  return kMetrics;
}

void describe(Binder& b, TrackChoice& s) {
  b.field("source", s.source, "file or a generated layout");
  b.field("file", s.file, kFileExists, kNotADirectory,
          "FSSIM .yaml or EUFS .csv, relative to this file");
  b.field("laps", s.laps, Range::above(0), "closed tracks: laps to drive");
  b.field("acceleration", s.acceleration);
  b.field("skidpad", s.skidpad);
  b.field("trackdrive", s.trackdrive);
  b.require(s.source != TrackSource::kFile || !s.file.empty(), "source: file needs a 'file' path");
}
void describe(Binder& b, Sensors& s) {
  b.field("lidar", s.lidar);
  // Its own section: the effects survive a change of sensors.lidar.model, which reloads the table.
  b.field("lidar_effects", s.lidar_sim.effects);
  b.field("imu", s.imu);
}
void describe(Binder& b, ExtrinsicPriorError& s) {
  b.angle_deg("rotation_deg", s.rotation, Range{0, 45}, "deg, about 'axis'");
  b.field("axis", s.axis, "rotation axis (normalised)");
  b.field("translation", s.translation, Range{0, 1}, "m, along 'direction'");
  b.field("direction", s.direction, "translation direction (normalised)");
  b.require(s.axis.norm() > 0 && s.direction.norm() > 0, "axis and direction must be non-zero");
}
void describe(Binder& b, Criterion& s) {
  b.field("metric", s.metric,
          Check{[](const std::string& m) { return is_known_metric(m); },
                "must name a numeric metrics.json field (e.g. error.seed_relative_pct)"},
          "dotted metrics.json path");
  b.field("max", s.max, "the metric must be <= max");
  b.field("min", s.min, "the metric must be >= min");
  b.require(s.max.has_value() || s.min.has_value(), "a criterion needs 'max' or 'min'");
  b.require(!s.max || !s.min || *s.min <= *s.max, "'min' must not exceed 'max'");
}
void describe(Binder& b, StartPhases& s) {
  b.field("settle", s.settle, Range::at_least(0), "s, world only");
  b.field("hold", s.hold, Range::at_least(0), "s, standing with the sensors on");
}
namespace {
bool is_realism_name(const std::string& name) {
  const std::vector<std::string> names = realism_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

// Writes the fields a realism profile names (and only those) into the scenario.
void apply_realism(Scenario& s, const std::string& name) {
  const RealismProfile& p = realism_profile(name);
  s.realism = p.name;
  s.world.scene.road.road_class = p.road_class;
  s.world.car.drivetrain_vibration = p.drivetrain_vibration;
  s.world.car.imu_isolator.enabled = p.imu_isolator;
  sensors::ImuConfig& imu = s.sensors.imu;
  if (p.imu_profile == "custom") {  // today's IMU: ImuConfig's defaults
    const sensors::ImuConfig plain;
    imu.profile = plain.profile;
    imu.noise = plain.noise;
    imu.errors = plain.errors;
    imu.accelerometer_range = plain.accelerometer_range;
    imu.gyroscope_range = plain.gyroscope_range;
    imu.accelerometer_resolution = plain.accelerometer_resolution;
    imu.gyroscope_resolution = plain.gyroscope_resolution;
  } else {
    imu = sensors::apply_imu_profile(imu, p.imu_profile);
  }
  s.sensors.lidar_sim.effects = p.lidar_effects;
}
}  // namespace

void describe(Binder& b, Scenario& s) {
  b.field("name", s.name,
          Check{[](const std::string& n) {
                  return !n.empty() && n.find_first_of("/\\ ") == std::string::npos;
                },
                "must be a non-empty folder name (no spaces or slashes)"},
          "run folder name");
  b.field("description", s.description, "one line");
  b.field("known_failure", s.known_failure,
          "why the criteria do not hold yet (the suite expects the failure)");
  b.field("in_suite", s.in_suite, "false: a benchmark-only run, not in the ctest suite");
  b.field("seed", s.seed, "noise seed");
  b.field("duration", s.duration, Range{0.1, 3600}, "s, simulated time limit");
  b.field("mode", s.mode, "lockstep or realtime");
  b.field("stop_when_done", s.stop_when_done, "end after the laps / when the car stopped");
  // `realism` sets road, vibration, IMU and LiDAR effects; the keys below override it.
  std::string realism = s.realism;
  b.field("realism", realism,
          Check{is_realism_name, "must be a realism profile (ideal, datasheet, harsh)"},
          "ideal (today's world), datasheet or harsh (docs/realism.md); other keys override it");
  if (realism != s.realism) apply_realism(s, realism);
  b.field("start", s.start);
  b.field("track", s.track);
  b.field("surroundings", s.world.scene.surroundings);
  b.field("ground", s.world.scene.ground);
  b.field("road", s.world.scene.road);
  b.field("car", s.world.car);
  b.field("driver", s.driver);
  b.field("manoeuvres", s.manoeuvres);
  b.field("actors", s.world.scene.actors);
  b.field("sensors", s.sensors);
  b.field("faults", s.faults);
  b.field("extrinsic_error", s.extrinsic_error);
  b.field("core", s.core);
  b.field("criteria", s.criteria);
  b.require(s.start.hold >= s.core.imu.init_duration,
            "start.hold must cover the core's static start-up (core.imu.init_duration)");
}

Scenario load_scenario(const fs::path& file, std::span<const std::string> overrides,
                       std::optional<std::uint64_t> seed) {
  if (!fs::is_regular_file(file)) {
    throw config::ConfigError(
        file.string(), 0, 0, "",
        fs::is_directory(file) ? "is a directory, not a scenario file" : "scenario file not found");
  }
  Scenario scenario;
  config::load_file(file, scenario);
  config::apply_overrides(scenario, std::vector<std::string>(overrides.begin(), overrides.end()));
  if (seed) scenario.seed = *seed;
  config::validate(scenario, file.string());
  scenario.source = file;
  return scenario;
}

namespace {

/// Runs a module's own validate(), reporting its complaint against the scenario and section.
template <class Validate>
void check_module(const Scenario& scenario, const char* section, Validate&& validate) {
  try {
    validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(scenario.source.string(), 0, 0, section, e.what());
  }
}

world::Track make_track(const TrackChoice& t) {
  switch (t.source) {
    case TrackSource::kFile:
      return world::load_track(t.file.string());
    case TrackSource::kAcceleration:
      return world::make_acceleration(t.acceleration);
    case TrackSource::kSkidpad:
      return world::make_skidpad(t.skidpad);
    case TrackSource::kTrackdrive:
      return world::make_trackdrive(t.trackdrive);
  }
  throw std::logic_error("unknown track source");
}

}  // namespace

RunSetup resolve(Scenario scenario) {
  Sensors& sensors = scenario.sensors;
  check_module(scenario, "sensors.lidar", [&] { sensors.lidar.validate(); });
  check_module(scenario, "sensors.lidar_effects", [&] { sensors.lidar_sim.effects.validate(); });
  // Every noise stream derives from the one scenario seed.
  sensors.imu.seed = scenario.seed;
  sensors.imu.stream = 1;
  check_module(scenario, "sensors.imu", [&] { sensors.imu.validate(); });
  sensors.lidar_sim.seed = sensors::splitmix64(scenario.seed ^ 0x4C49444152ull);  // "LIDAR"
  scenario.faults.sweep_period = sensors.lidar.sweep_period();
  scenario.faults.sweep_phase = sensors.lidar.phase;
  check_module(scenario, "faults", [&] { scenario.faults.validate(); });
  check_module(scenario, "car", [&] { scenario.world.car.validate(); });
  world::RoadOptions& road = scenario.world.scene.road;
  if (road.modelled() && !road.seed) {
    road.seed = sensors::splitmix64(scenario.seed ^ 0x524F4144ull);  // "ROAD"
  }
  check_module(scenario, "road", [&] { road.validate(); });
  scenario.core.odometry.realtime = scenario.mode == RunMode::kRealtime;
  world::Track track;
  try {
    track = make_track(scenario.track);
  } catch (const world::TrackFileError& e) {
    throw config::ConfigError(scenario.source.string(), 0, 0, "track.file", e.what());
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(scenario.source.string(), 0, 0, "track", e.what());
  }
  check_module(scenario, "road", [&] { world::Road::check_size(road, track); });
  return RunSetup{std::move(scenario), std::move(track)};
}

RunSetup load_run_setup(const fs::path& file, std::span<const std::string> overrides,
                        std::optional<std::uint64_t> seed) {
  return resolve(load_scenario(file, overrides, seed));
}

limo::SensorSetup RunSetup::core_sensors(const Eigen::Isometry3d& T_imu_lidar_true) const {
  const ExtrinsicPriorError& e = scenario.extrinsic_error;
  const Eigen::Matrix3d R_err = so3::exp(e.rotation * e.axis.normalized());
  limo::SensorSetup s;
  s.lidar_sweep_period = scenario.sensors.lidar.sweep_period();
  s.rotvec_imu_lidar = so3::log(R_err * T_imu_lidar_true.linear());
  s.p_imu_lidar = T_imu_lidar_true.translation() + e.translation * e.direction.normalized();
  return s;
}

std::string dump_scenario(const Scenario& scenario) {
  return config::dump(scenario);
}

std::string scenario_keys_help() {
  const std::vector<config::KeyInfo> keys = config::list_keys<Scenario>();
  return config::format_keys(keys);
}

}  // namespace limo::sim::harness
