// A scripted run: what the world, the driver, the sensors, the faults and the core are, and
// which metrics it must meet. Plain structs with in-class defaults, bound to YAML once in
// scenario.cpp (`describe` functions, see config.hpp); `load_scenario` reads a file, applies
// `--set` overrides and checks everything, naming file, line and field on a mistake.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "harness/config.hpp"
#include "limo/params.hpp"
#include "limo/sim/sensors/fault_injector.hpp"
#include "limo/sim/sensors/imu_model.hpp"
#include "limo/sim/sensors/lidar_model.hpp"
#include "limo/sim/world/driver.hpp"
#include "limo/sim/world/track_layouts.hpp"
#include "limo/sim/world/world.hpp"

namespace limo::sim::harness {

/// lockstep: the core sees every sample (deterministic); realtime: the core's measured
/// processing time decides what it has to drop (the seed's real-time rule, §5.1.1).
enum class RunMode { kLockstep, kRealtime };

/// Where the cones come from.
enum class TrackSource { kFile, kAcceleration, kSkidpad, kTrackdrive };

struct TrackSpec {
  TrackSource source = TrackSource::kAcceleration;  ///< file or a generated layout
  std::filesystem::path file;                       ///< FSSIM .yaml or EUFS .csv (source: file)
  double laps = 1.0;                       ///< -, closed tracks: the run ends after this many laps
  world::AccelerationParams acceleration;  ///< source: acceleration
  world::SkidpadParams skidpad;            ///< source: skidpad
  world::TrackdriveParams trackdrive;      ///< source: trackdrive
};

/// A rectangle of the ground with its own grip (wet paint, ice: the aggressive runs).
struct FrictionPatchSpec {
  Eigen::Vector2d min_xy = Eigen::Vector2d::Zero();  ///< m, world
  Eigen::Vector2d max_xy = Eigen::Vector2d::Zero();  ///< m, world
  double mu = 0.1;                                   ///< -, friction coefficient inside
};

struct GroundSpec {
  double mu = 1.3;                         ///< -, friction outside the patches
  std::vector<FrictionPatchSpec> patches;  ///< low-grip zones
};

/// A rigid mount on the chassis (chassis frame: x forward, y left, z up, origin on the ground
/// below the rear axle centre).
struct MountSpec {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  ///< m
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();  ///< rad (YAML: rpy_deg), roll, pitch, yaw
};

/// Car: the few parameters a scenario changes; the rest are world::CarParams defaults.
struct CarSpec {
  double chassis_mass = 240.0;                              ///< kg
  double max_wheel_torque = 400.0;                          ///< N m per wheel
  double max_power = 80000.0;                               ///< W
  double max_steer = 0.45;                                  ///< rad (YAML: max_steer_deg)
  bool traction_control = true;                             ///< cut drive torque past the slip peak
  bool abs = true;                                          ///< cut brake torque past the slip peak
  MountSpec imu_mount{{0.75, 0.0, 0.30}, {0.0, 0.0, 0.0}};  ///< IMU (body frame B)
  MountSpec lidar_mount{{1.70, 0.0, 0.25}, {0.0, 0.0, 0.0}};  ///< LiDAR (frame L)
};

/// One scripted driver action (world::Maneuver).
struct ManoeuvreSpec {
  world::Maneuver::Trigger trigger = world::Maneuver::Trigger::kTime;  ///< time or distance
  double at = 0.0;        ///< s of simulated time, or m driven
  double duration = 1e9;  ///< s
  world::Maneuver::Kind kind = world::Maneuver::Kind::kTargetSpeed;  ///< what it does
  double value = 0.0;  ///< m/s, rad, 0..1 or N m (see world::Maneuver::Kind)
};

struct LidarSpec {
  std::string model = "HDL-32E";              ///< built-in table name (sensors::lidar_model)
  std::optional<double> rotation_rate;        ///< Hz, override of the model's
  std::optional<int> columns;                 ///< firing sequences per revolution, override
  std::optional<double> max_range;            ///< m, override
  std::optional<double> range_noise_sigma;    ///< m, override
  std::optional<double> dropout_probability;  ///< -, override
};

struct SensorsSpec {
  LidarSpec lidar;         ///< spinning LiDAR
  sensors::ImuConfig imu;  ///< IMU (the seed is derived from the scenario seed)
};

struct FaultsSpec {
  std::vector<std::array<double, 2>> lidar_loss;  ///< s, [t0, t1] windows without points
  std::vector<std::array<double, 2>> imu_loss;    ///< s, [t0, t1] windows without IMU
  int lidar_keep_every = 1;                       ///< -, keep every n-th point (downsampling)
  double imu_rate = 0.0;           ///< Hz, reduce the IMU rate by averaging (0 = unchanged)
  double lidar_time_offset = 0.0;  ///< s, added to every LiDAR stamp
  std::vector<std::array<double, 2>> lost_sectors;  ///< rad (YAML: deg), [from, to) azimuths
  bool drop_point_time = false;                     ///< every point stamped with its sweep's start
};

/// The core's LiDAR-IMU extrinsic prior: the true mount, perturbed by this (to show online
/// extrinsic estimation). Rotation about `axis`, translation along `direction`.
struct ExtrinsicErrorSpec {
  double rotation = 0.0;                                        ///< rad (YAML: rotation_deg)
  Eigen::Vector3d axis = Eigen::Vector3d(1.0, 1.0, 1.0);        ///< -, normalised on use
  double translation = 0.0;                                     ///< m
  Eigen::Vector3d direction = Eigen::Vector3d(1.0, -1.0, 1.0);  ///< -, normalised on use
};

/// One pass criterion on a numeric metrics.json field, by its dotted path
/// (`error.seed_relative_pct`, `gt.peak_speed_mps`, `map.p95_to_surface_m`, ...).
struct CriterionSpec {
  std::string metric;         ///< dotted metrics.json path
  std::optional<double> max;  ///< the metric must be <= this
  std::optional<double> min;  ///< the metric must be >= this
};

/// The run's start: the world settles, then the car stands still with the sensors on so the
/// core can initialise (its static IMU period), then the driver takes over.
struct StartSpec {
  double settle = 0.3;  ///< s, world steps before the sensors start (suspension at rest)
  double hold = 1.0;    ///< s, standing still with the sensors running (>= the core's init)
};

struct ScenarioSpec {
  std::string name = "scenario";            ///< run folder name (results/<name>/)
  std::string description;                  ///< one line for the summary and the report
  std::uint64_t seed = 1;                   ///< noise seed of every sensor (streams derive from it)
  double duration = 20.0;                   ///< s, simulated time limit
  RunMode mode = RunMode::kLockstep;        ///< lockstep or realtime
  bool stop_when_done = true;               ///< end when the laps are done / the car has stopped
  StartSpec start;                          ///< settle and hold phases
  TrackSpec track;                          ///< cones
  world::SurroundingsOptions surroundings;  ///< barriers, tyre walls, buildings
  GroundSpec ground;                        ///< friction and low-grip patches
  CarSpec car;                              ///< the car
  world::DriverParams driver;               ///< pure pursuit and speed profile
  std::vector<ManoeuvreSpec> manoeuvres;    ///< scripted actions
  SensorsSpec sensors;                      ///< LiDAR and IMU
  FaultsSpec faults;                        ///< between the sensors and the core
  ExtrinsicErrorSpec extrinsic_error;       ///< perturbation of the core's extrinsic prior
  limo::Params core;                        ///< the odometry's parameters
  std::vector<CriterionSpec> criteria;      ///< pass criteria
  std::filesystem::path source;             ///< the scenario file (not bound; set by load_scenario)
};

/// Every numeric metrics.json field a criterion may name.
std::span<const std::string_view> known_metrics();

/// Reads `file`, applies `overrides` ("a.b.c=value") and an optional seed, and checks the
/// result. Throws config::ConfigError ("FILE:LINE:COL: field 'a.b': ...") on any mistake,
/// including a missing track file.
ScenarioSpec load_scenario(const std::filesystem::path& file,
                           std::span<const std::string> overrides = {},
                           std::optional<std::uint64_t> seed = std::nullopt);

/// The resolved scenario as YAML (every field), for the run folder.
std::string dump_scenario(const ScenarioSpec& spec);

/// Every scenario key with its type, default, unit and range (`limo run --help-config`).
std::string scenario_keys_help();

// --- What the spec means for each part (the run loop and `limo export` share these) ---------

world::Track make_track(const ScenarioSpec& spec);
world::WorldOptions make_world_options(const ScenarioSpec& spec);
std::vector<world::Maneuver> make_maneuvers(const ScenarioSpec& spec);
sensors::LidarModel make_lidar_model(const ScenarioSpec& spec);
sensors::ImuConfig make_imu_config(const ScenarioSpec& spec);
sensors::FaultConfig make_fault_config(const ScenarioSpec& spec);
/// The core's parameters, with the extrinsic prior from the true T_imu_lidar (perturbed as
/// the spec says), the LiDAR rotation period, and the real-time switch of the mode.
limo::Params make_core_params(const ScenarioSpec& spec, const Eigen::Isometry3d& T_imu_lidar);

}  // namespace limo::sim::harness
