// A scripted run: what the world, the driver, the sensors, the faults and the core are, and
// which metrics it must meet. A Scenario is the file; its sections are the modules' own
// structs, bound to YAML once in scenario.cpp (`describe` functions, see config.hpp).
// `load_scenario` reads a file, applies `--set` overrides and checks everything, naming file,
// line and field on a mistake; `resolve` turns it into the RunSetup every verb runs from.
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
#include "limo/sim/sensors/spinning_lidar.hpp"
#include "limo/sim/world/driver.hpp"
#include "limo/sim/world/track_layouts.hpp"
#include "limo/sim/world/world.hpp"

namespace limo {
/// The core's YAML binding (scenario.cpp): `core:` of a scenario, `limo odometry --set core.*`.
void describe(sim::config::Binder& b, Params& s);
}  // namespace limo

namespace limo::sim::harness {

/// lockstep: the core sees every sample (deterministic); realtime: the core's measured
/// processing time decides what it has to drop (the seed's real-time rule, §5.1.1).
enum class RunMode { kLockstep, kRealtime };

/// Where the cones come from.
enum class TrackSource { kFile, kAcceleration, kSkidpad, kTrackdrive };

/// Where the cones come from, and how far to drive on them.
struct TrackChoice {
  TrackSource source = TrackSource::kAcceleration;  ///< file or a generated layout
  std::filesystem::path file;                       ///< FSSIM .yaml or EUFS .csv (source: file)
  double laps = 1.0;                       ///< -, closed tracks: the run ends after this many laps
  world::AccelerationParams acceleration;  ///< source: acceleration
  world::SkidpadParams skidpad;            ///< source: skidpad
  world::TrackdriveParams trackdrive;      ///< source: trackdrive
};

struct Sensors {
  /// Spinning LiDAR: a built-in model (`model:` picks its table), fields overridable.
  sensors::LidarModel lidar = sensors::lidar_model("HDL-32E");
  sensors::ImuConfig imu;  ///< IMU (its seed derives from the scenario seed)
  /// How the simulator casts the LiDAR: its `effects` are YAML `sensors.lidar_effects`; the seed
  /// derives from the scenario seed.
  sensors::SpinningLidarConfig lidar_sim;
};

/// The core's LiDAR-IMU extrinsic prior: the true mount, perturbed by this (to show online
/// extrinsic estimation). Rotation about `axis`, translation along `direction`.
struct ExtrinsicPriorError {
  double rotation = 0.0;                                        ///< rad (YAML: rotation_deg)
  Eigen::Vector3d axis = Eigen::Vector3d(1.0, 1.0, 1.0);        ///< -, normalised on use
  double translation = 0.0;                                     ///< m
  Eigen::Vector3d direction = Eigen::Vector3d(1.0, -1.0, 1.0);  ///< -, normalised on use
};

/// One pass criterion on a numeric metrics.json field, by its dotted path
/// (`error.seed_relative_pct`, `gt.peak_speed_mps`, `map.p95_to_surface_m`, ...).
struct Criterion {
  std::string metric;         ///< dotted metrics.json path
  std::optional<double> max;  ///< the metric must be <= this
  std::optional<double> min;  ///< the metric must be >= this
};

/// The run's start: the world settles, then the car stands still with the sensors on so the
/// core can initialise (its static IMU period), then the driver takes over.
struct StartPhases {
  double settle = 0.3;  ///< s, world steps before the sensors start (suspension at rest)
  double hold = 1.0;    ///< s, standing still with the sensors running (>= the core's init)
};

/// A scenario file. Its sections are the modules' own structs (world::CarParams,
/// world::DriverParams, sensors::LidarModel, sensors::FaultConfig, limo::Params, ...), bound
/// to YAML in scenario.cpp, so every default is the module's own.
struct Scenario {
  std::string name = "scenario";  ///< run folder name (results/<name>/)
  std::string description;        ///< one line for the summary and the report
  /// Non-empty: the criteria are known not to hold yet, and why. `limo run` still fails (exit 1);
  /// the suite then expects that failure and reports it as a known failure, and turns red the
  /// day the criteria hold (remove the key then). Never a way to loosen the criteria.
  std::string known_failure;
  /// false: a long run for benchmarks (scenarios/endurance.yaml), left out of the ctest suite
  /// (tests/scenarios/CMakeLists.txt reads this key's line); `limo run` treats it as any other.
  bool in_suite = true;
  std::uint64_t seed = 1;             ///< noise seed of every sensor (streams derive from it)
  double duration = 20.0;             ///< s, simulated time limit
  RunMode mode = RunMode::kLockstep;  ///< lockstep or realtime
  bool stop_when_done = true;         ///< end when the laps are done / the car has stopped
  /// Realism profile (realism.hpp, docs/realism.md): ideal (today's world), datasheet or harsh;
  /// it sets road, drivetrain vibration, IMU mount and errors, LiDAR effects, and the scenario's
  /// own keys override it.
  std::string realism = "ideal";
  StartPhases start;  ///< settle and hold phases
  TrackChoice track;  ///< cones
  /// Car and scene (YAML: `car`, `surroundings`, `ground`).
  world::WorldOptions world;
  world::DriverParams driver;                ///< pure pursuit and speed profile
  std::vector<world::Manoeuvre> manoeuvres;  ///< scripted actions
  Sensors sensors;                           ///< LiDAR and IMU
  sensors::FaultConfig faults;               ///< between the sensors and the core
  ExtrinsicPriorError extrinsic_error;       ///< perturbation of the core's extrinsic prior
  limo::Params core;                         ///< the odometry's tunables
  std::vector<Criterion> criteria;           ///< pass criteria
  std::filesystem::path source;  ///< the scenario file (not bound; set by load_scenario)
};

/// A scenario resolved for running, once: its track loaded or generated, every sensor seeded
/// from the scenario seed, the faults given the LiDAR's sweep timing, the core's real-time
/// switch set from the mode. `limo run`, `export`, `view`, `report` and `sweep` all take it.
struct RunSetup {
  Scenario scenario;   ///< the scenario, completed as above
  world::Track track;  ///< the cones

  /// The facts the core is given: the LiDAR's sweep period and the extrinsic prior (the true
  /// mount of the built world, perturbed by scenario.extrinsic_error).
  limo::SensorSetup core_sensors(const Eigen::Isometry3d& T_imu_lidar_true) const;
};

/// Every numeric metrics.json field a criterion may name.
std::span<const std::string_view> known_metrics();

/// Reads `file`, applies `overrides` ("a.b.c=value") and an optional seed, and checks the
/// result. Throws config::ConfigError ("FILE:LINE:COL: field 'a.b': ...") on any mistake,
/// including a missing track file.
Scenario load_scenario(const std::filesystem::path& file,
                       std::span<const std::string> overrides = {},
                       std::optional<std::uint64_t> seed = std::nullopt);

/// The scenario resolved (see RunSetup). Throws config::ConfigError naming the scenario file on
/// a track that cannot be loaded or generated, std::invalid_argument on inconsistent modules.
RunSetup resolve(Scenario scenario);

/// load_scenario, then resolve.
RunSetup load_run_setup(const std::filesystem::path& file,
                        std::span<const std::string> overrides = {},
                        std::optional<std::uint64_t> seed = std::nullopt);

/// The scenario as YAML (every field), for the run folder.
std::string dump_scenario(const Scenario& scenario);

/// Every scenario key with its type, default, unit and range (`limo run --help-config`).
std::string scenario_keys_help();

}  // namespace limo::sim::harness
