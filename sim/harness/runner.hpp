// The scenario runner: the simulation-in-the-loop of DESIGN.md "Data flow". A World at
// 1 kHz driven by the Driver; after each physics step the LiDAR fires the rays of that step
// from the poses along it, the IMU samples its specific force and rate, the faults act, and
// the core gets what is left. Ground truth and estimates are recorded for scoring.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "harness/run_record.hpp"
#include "harness/scenario.hpp"
#include "limo/odometry.hpp"
#include "limo/sim/sensors/embree_scene.hpp"
#include "limo/sim/sensors/fault_injector.hpp"
#include "limo/sim/sensors/imu_model.hpp"
#include "limo/sim/sensors/spinning_lidar.hpp"
#include "limo/sim/world/driver.hpp"
#include "limo/sim/world/world.hpp"

namespace limo::sim::harness {

/// What reached the core in one physics step (after the faults), for observers.
struct SensorStep {
  const world::GroundTruthSample& truth;    ///< ground truth at the step's time
  const std::vector<limo::Point>& points;   ///< LiDAR points of the step
  const std::vector<limo::ImuSample>& imu;  ///< IMU samples of the step (0 or 1)
};

struct RunnerOptions {
  bool progress = false;        ///< print sim time and real-time factor to stderr
  double truth_rate = 200.0;    ///< Hz, ground-truth recording rate (<= physics rate)
  double control_rate = 100.0;  ///< Hz, driver updates
  bool run_core = true;         ///< false: sensors only (`limo export`)
  std::function<void(const SensorStep&)> on_sensor_step;  ///< called after every sensor step
};

class Runner {
 public:
  /// Builds the world, the sensors and the core from the setup. Throws on bad input
  /// (std::invalid_argument, world::MujocoError).
  explicit Runner(const RunSetup& setup, RunnerOptions options = {});
  ~Runner();

  /// Runs the scenario to its end and returns the record.
  RunRecord run();

  /// Stepwise alternative to run() (a live viewer): one physics step; returns false once the
  /// scenario has ended (or stopped on an error), then call take_record().
  bool step();
  /// Ends a stepwise run and returns the record (as run() would).
  RunRecord take_record();
  /// The record so far (ground truth, estimates; the map is filled at the end).
  const RunRecord& record() const { return rec_; }
  /// The core (nullptr with run_core = false), e.g. to show its map while running.
  const limo::Odometry* core() const { return core_.get(); }

  const world::World& world() const { return *world_; }
  const sensors::EmbreeScene& scene() const { return *scene_; }
  const world::Track& track() const { return world_->track(); }
  const RunSetup& setup() const { return setup_; }

 private:
  void physics_step();
  void drive();
  void sense_lidar(const world::GroundTruthSample& before, const world::GroundTruthSample& now);
  void sample_returns(const world::GroundTruthSample& before, const world::GroundTruthSample& now);
  void sense_imu(const world::GroundTruthSample& now);
  void feed_core();
  void record(const world::GroundTruthSample& now);
  bool finished() const;
  void finish();
  void anchor_core_world();
  void show_progress(bool last);
  void start();

  RunSetup setup_;
  const Scenario& scenario_;  ///< setup_.scenario
  RunnerOptions options_;
  std::unique_ptr<world::World> world_;
  std::unique_ptr<world::Driver> driver_;
  std::unique_ptr<sensors::EmbreeScene> scene_;
  std::unique_ptr<sensors::SpinningLidar> lidar_;
  std::unique_ptr<sensors::MovingBodies> moving_;  ///< the actors (null without any)
  std::unique_ptr<sensors::ImuModel> imu_;
  std::unique_ptr<sensors::FaultInjector> faults_;
  std::unique_ptr<limo::Odometry> core_;
  RunRecord rec_;

  std::vector<limo::Point> points_;       ///< this step's points (reused buffer)
  std::vector<limo::ImuSample> imu_out_;  ///< this step's IMU samples for the core
  double t_sensors_ = 0.0;                ///< s, the sensors start (end of the settle phase)
  double t_drive_ = 0.0;                  ///< s, the driver starts (end of the hold phase)
  double next_control_ = 0.0;             ///< s
  double next_truth_ = 0.0;               ///< s
  double next_rss_ = 0.0;                 ///< s, next resident-set sample (1 Hz)
  double last_imu_t_ = -1.0;              ///< s, last IMU sample fed
  bool moved_ = false;                    ///< the car has driven
  bool record_ride_ = false;              ///< road or vibration modelled: RunRecord::ride
  double acc_z_sum_ = 0.0;                ///< m/s^2, IMU z specific force since the last row
  int acc_z_count_ = 0;                   ///< physics steps in acc_z_sum_
  bool started_ = false;                  ///< start() has run
  bool stopped_ = false;                  ///< the scenario ended or stopped on an error
  std::uint64_t returns_seen_ = 0;        ///< returns since the core started (registration sample)
  std::uint64_t return_every_ = 16;       ///< one return in this many is sampled
  std::uint64_t slices_seen_ = 0, updates_seen_ = 0;  ///< core counters at the last call
  double total_processing_s_ = 0.0;                   ///< s, core's total at the last call
  std::chrono::steady_clock::time_point wall_start_, last_progress_;
};

}  // namespace limo::sim::harness
