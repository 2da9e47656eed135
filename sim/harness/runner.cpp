#include "harness/runner.hpp"

#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>

#include "limo/sim/metrics/trajectory.hpp"

namespace limo::sim::harness {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// s, CPU time of the calling thread, where the core's calls run: around them, the core's
/// CPU time (free of preemption by other jobs, unlike their wall time).
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// MB, the process' peak resident set (VmHWM in /proc/self/status, else getrusage).
double peak_rss_mb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream in(line.substr(6));
      double kb = 0.0;
      in >> kb;
      return kb / 1024.0;
    }
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;
}

/// MB, the process' resident set now (/proc/self/statm: resident pages).
double current_rss_mb() {
  std::ifstream statm("/proc/self/statm");
  double size = 0.0, resident = 0.0;
  if (!(statm >> size >> resident)) return 0.0;
  return resident * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

/// MB, the heap's blocks in use (glibc's mallinfo2: arena blocks plus mmap'd ones), exact where
/// the resident set lags and leads allocations (pages kept after free, pages not yet touched).
double heap_in_use_mb() {
  const struct mallinfo2 mi = mallinfo2();
  return double(mi.uordblks + mi.hblkhd) / (1024.0 * 1024.0);
}

}  // namespace

Runner::Runner(const RunSetup& setup, RunnerOptions options)
    : setup_(setup), scenario_(setup_.scenario), options_(std::move(options)) {
  world_ = std::make_unique<world::World>(setup_.track, scenario_.world);
  driver_ = std::make_unique<world::Driver>(world_->track(), world_->options().car,
                                            scenario_.driver, scenario_.manoeuvres);
  // The LiDAR sees the static scene: ground, cones (visual-only geoms: the car drives
  // through them), decals and surroundings; never the car itself (group 2).
  sensors::EmbreeSceneConfig scene_config;
  scene_config.include_visual_only = true;
  scene_config.excluded_groups = {world::kGroupCar};
  scene_ = std::make_unique<sensors::EmbreeScene>(world_->model(), scene_config);
  lidar_ = std::make_unique<sensors::SpinningLidar>(*scene_, scenario_.sensors.lidar,
                                                    scenario_.sensors.lidar_sim);
  // The moving actors (mocap bodies): the rays meet them at their scripted pose per ray.
  if (world_->actors().size() > 0) {
    moving_ = std::make_unique<sensors::MovingBodies>(world_->model());
    lidar_->set_moving_bodies(moving_.get());
  }
  imu_ = std::make_unique<sensors::ImuModel>(scenario_.sensors.imu);
  faults_ = std::make_unique<sensors::FaultInjector>(scenario_.faults);
  rec_.T_imu_lidar_true = world_->T_imu_lidar();
  if (options_.run_core) {
    core_ = std::make_unique<limo::Odometry>(scenario_.core,
                                             setup_.core_sensors(rec_.T_imu_lidar_true));
    core_->set_logger([this](const std::string& line) { rec_.log.push_back("core: " + line); });
  }

  const world::CarParams& car = scenario_.world.car;
  record_ride_ = scenario_.world.scene.road.modelled() || car.drivetrain_vibration.enabled ||
                 car.imu_isolator.enabled;
  t_sensors_ = scenario_.start.settle;
  t_drive_ = scenario_.start.settle + scenario_.start.hold;
  next_truth_ = t_sensors_;
  next_rss_ = t_sensors_;
  rec_.lap_length_m = track().closed ? track().centreline().length() : 0.0;
}

Runner::~Runner() = default;

RunRecord Runner::run() {
  while (step()) {
  }
  return take_record();
}

void Runner::start() {
  started_ = true;
  wall_start_ = last_progress_ = Clock::now();
  rec_.log.push_back("scenario " + scenario_.name + " (" + scenario_.source.string() + "), seed " +
                     std::to_string(scenario_.seed));
}

bool Runner::step() {
  if (!started_) start();
  if (stopped_ || finished()) {
    stopped_ = true;
    return false;
  }
  try {
    physics_step();
  } catch (const std::exception& e) {
    // A diverging physics or core ends the run; it is scored as it stands and fails.
    rec_.aborted =
        std::string("run stopped at t = ") + std::to_string(world_->time()) + " s: " + e.what();
    rec_.log.push_back(*rec_.aborted);
    stopped_ = true;
    return false;
  }
  return true;
}

RunRecord Runner::take_record() {
  if (!started_) start();
  finish();
  return std::move(rec_);
}

// One physics step of the loop (DESIGN.md "Data flow").
void Runner::physics_step() {
  const world::GroundTruthSample before = world_->ground_truth();
  // 1. Driver: stands still until the core has had its static start-up, then drives.
  drive();
  // 2. World: one 1 kHz MuJoCo step; ground truth at the step's time.
  world_->step();
  const world::GroundTruthSample& now = world_->ground_truth();
  if (before.t < t_sensors_) return;  // settle phase: the world only
  // 3. LiDAR: the rays fired in (before.t, now.t], each from the pose at its own time.
  sense_lidar(before, now);
  // 4. IMU: this step's specific force and angular rate, decimated and corrupted.
  sense_imu(now);
  // 5. Ground truth, then the core gets what the faults left (and maybe starts).
  record(now);
  if (options_.on_sensor_step) options_.on_sensor_step({now, points_, imu_out_});
  if (core_) feed_core();
  if (options_.progress) show_progress(false);
}

void Runner::drive() {
  const double t = world_->time();
  if (t + 1e-9 < t_drive_) {
    world::CarCommand hold;
    hold.brake = 1.0;
    world_->set_command(hold);
    return;
  }
  if (t + 1e-9 >= next_control_) {
    world_->set_command(driver_->update(*world_));
    next_control_ = t + 1.0 / options_.control_rate;
  }
}

void Runner::sense_lidar(const world::GroundTruthSample& before,
                         const world::GroundTruthSample& now) {
  points_.clear();
  if (moving_) {  // the actors over this step, for the rays fired in it
    moving_->set_motion(world_->actors().poses(before.t), before.t, world_->actors().poses(now.t),
                        now.t);
  }
  lidar_->scan(before.T_world_lidar, before.t, now.T_world_lidar, now.t, points_);
  const std::size_t produced = points_.size();
  rec_.lidar_points += produced;
  if (core_ && core_->initialized()) sample_returns(before, now);
  // Faults between the sensor and the core: loss windows, sectors, downsampling, offsets.
  faults_->filter_lidar(points_);
  rec_.lidar_points_fed += points_.size();
  if (moving_) {
    for (const limo::Point& p : points_) rec_.moving_returns += p.label == limo::kLabelMoving;
  }
  if (produced > 0 && points_.empty()) rec_.lidar_lost_s += now.t - before.t;
}

void Runner::sample_returns(const world::GroundTruthSample& before,
                            const world::GroundTruthSample& now) {
  constexpr std::size_t kMaxReturns = 400000;
  const double span = now.t - before.t;
  for (const limo::Point& p : points_) {
    if (p.label == limo::kLabelMoving) continue;  // the static scene scores the map
    if (returns_seen_++ % return_every_ != 0) continue;
    // The ray again, from the true pose at the firing time, without the range noise.
    const double u = span > 0.0 ? (p.t - before.t) / span : 1.0;
    const Eigen::Isometry3d T =
        metrics::interpolate_se3(before.T_world_lidar, now.T_world_lidar, u);
    const Eigen::Vector3d d = p.xyz().normalized();
    const sensors::RayHit hit = scene_->intersect(T.translation(), T.linear() * d);
    if (hit.hit) rec_.returns.push_back({p.t, (hit.range * d).cast<float>()});
  }
  if (rec_.returns.size() >= kMaxReturns) {
    // Bounded memory: keep every other sample, and sample half as often from now on.
    std::size_t k = 0;
    for (std::size_t i = 0; i < rec_.returns.size(); i += 2) rec_.returns[k++] = rec_.returns[i];
    rec_.returns.resize(k);
    return_every_ *= 2;
  }
}

void Runner::sense_imu(const world::GroundTruthSample& now) {
  imu_out_.clear();
  const std::optional<limo::ImuSample> sample =
      imu_->push(now.t, now.specific_force_imu, now.gyro_imu);
  if (!sample) return;
  const std::optional<limo::ImuSample> passed = faults_->filter_imu(*sample);
  if (!passed) return;
  const double rate =
      scenario_.faults.imu_rate > 0.0 ? scenario_.faults.imu_rate : scenario_.sensors.imu.rate;
  if (last_imu_t_ >= 0.0 && passed->t - last_imu_t_ > 1.5 / rate) {
    rec_.imu_lost_s += passed->t - last_imu_t_ - 1.0 / rate;
  }
  last_imu_t_ = passed->t;
  imu_out_.push_back(*passed);
  if (rec_.imu_fed.size() < RunRecord::kMaxImuRecorded) rec_.imu_fed.push_back(*passed);
}

void Runner::feed_core() {
  const Clock::time_point t0 = Clock::now();
  const double cpu0 = thread_cpu_s();
  const bool was_initialized = core_->initialized();
  for (const limo::ImuSample& s : imu_out_) core_->add(s);
  rec_.imu_samples += imu_out_.size();
  if (!was_initialized && core_->initialized()) anchor_core_world();
  if (!points_.empty()) core_->add(points_);
  std::vector<limo::State> states = core_->step();
  rec_.core_cpu_s += thread_cpu_s() - cpu0;
  rec_.core_wall_s += seconds_since(t0);

  // Per-slice figures: the core reports its last slice; several slices in one call share
  // the processing time evenly (only with a Δt below the IMU period).
  const limo::OdometryDiagnostics& d = core_->diagnostics();
  const std::uint64_t n = d.slices - slices_seen_;
  if (n > 0) {
    for (std::uint64_t i = 0; i < n; ++i) {
      SliceRecord s;
      s.t = states.size() >= n ? states[states.size() - n + i].t : world_->ground_truth().t;
      s.latency_ms =
          n == 1 ? d.last_slice_ms : 1e3 * (d.total_processing_s - total_processing_s_) / double(n);
      if (i + 1 == n && d.updates > updates_seen_) {
        const limo::LocalizerResult& u = d.last_update;
        s.iterations = u.iterations;
        s.matches = u.matches;
        s.degenerate_dirs = u.degenerate_directions;
        s.residual_m = u.residual_rms;
        s.points = u.points;
        s.correction = u.correction;
      }
      s.time_offset_s = d.lidar_time_offset;
      s.time_offset_std_s = d.lidar_time_offset_std;
      if (states.size() >= n) {
        const limo::State& x = states[states.size() - n + i];
        s.velocity = x.v_world;
        s.bias_acc = x.bias_acc;
        s.bias_gyr = x.bias_gyr;
      }
      rec_.slices.push_back(s);
    }
    slices_seen_ = d.slices;
    updates_seen_ = d.updates;
    total_processing_s_ = d.total_processing_s;
  }
  for (limo::State& x : states) {
    if (!rec_.estimates.empty() && x.t <= rec_.estimates.back().t) continue;
    rec_.estimates.push_back(std::move(x));
  }
}

void Runner::anchor_core_world() {
  // The core's world frame: gravity-aligned, at the IMU's start. It is placed in the true
  // world so that its initial pose coincides with the true one (origin alignment); the car
  // stands still during the start-up, so the current true pose is the pose at its start.
  const std::optional<limo::State> x0 = core_->latest_state();
  if (!x0) return;
  rec_.T_world_coreworld = world_->ground_truth().T_world_imu * x0->T_world_imu().inverse();
  rec_.log.push_back("core initialised at t = " + std::to_string(x0->t) + " s");
}

void Runner::record(const world::GroundTruthSample& now) {
  rec_.peak_speed = std::max(rec_.peak_speed, now.speed);
  if (std::abs(now.yaw_rate) > rec_.peak_yaw_rate) {
    rec_.peak_yaw_rate = std::abs(now.yaw_rate);
    rec_.speed_at_peak_yaw = now.speed;
  }
  rec_.distance += now.speed * world_->timestep();
  moved_ = moved_ || now.speed > 2.0;
  rec_.sim_duration = now.t - t_sensors_;
  acc_z_sum_ += now.specific_force_imu.z();
  ++acc_z_count_;
  if (now.t + 1e-9 >= next_rss_) {
    rec_.rss.push_back(
        {now.t, rec_.distance, current_rss_mb(), heap_in_use_mb(), rec_.sample_mb()});
    next_rss_ += 1.0;
  }
  if (now.t + 1e-9 >= next_truth_) {
    rec_.truth.push_back({now.t, now.T_world_imu, now.speed, now.yaw_rate});
    if (record_ride_) {
      RideSample r;
      r.t = now.t;
      r.distance = rec_.distance;
      r.speed = now.speed;
      r.wheels_on_ground = 0;
      for (int i = 0; i < 4; ++i) {
        const world::WheelState& w = world_->wheels()[i];
        r.road_z[i] = w.road_height;
        r.suspension[i] = w.suspension;
        r.wheels_on_ground += w.in_contact;
      }
      r.acc_z = acc_z_sum_ / acc_z_count_;  // mean over the row's interval (no aliasing)
      rec_.ride.push_back(r);
    }
    acc_z_sum_ = 0.0;
    acc_z_count_ = 0;
    next_truth_ += 1.0 / options_.truth_rate;
  }
}

bool Runner::finished() const {
  const double t = world_->time();
  if (t >= scenario_.duration) return true;
  if (!scenario_.stop_when_done || t < t_drive_) return false;
  const world::GroundTruthSample& g = world_->ground_truth();
  if (track().closed && driver_->diagnostics().laps >= scenario_.track.laps) return true;
  return moved_ && g.speed < 0.05 && std::abs(g.yaw_rate) < 0.05;
}

void Runner::finish() {
  if (options_.progress) show_progress(true);
  if (last_imu_t_ >= 0.0 && !rec_.truth.empty()) {
    const double rate =
        scenario_.faults.imu_rate > 0.0 ? scenario_.faults.imu_rate : scenario_.sensors.imu.rate;
    const double tail = rec_.truth.back().t - last_imu_t_;
    if (tail > 1.5 / rate) rec_.imu_lost_s += tail - 1.0 / rate;
  }
  rec_.wall_s = seconds_since(wall_start_);
  rec_.peak_rss_mb = peak_rss_mb();
  if (!core_) return;
  rec_.lidar_points_used = core_->counters().points_accepted;
  rec_.imu_saturated_steps = core_->counters().imu_saturated_steps;
  rec_.dropped_slices = core_->diagnostics().slices_realtime_late;
  rec_.core_stage_s = core_->diagnostics().stage_s;
  if (const std::optional<limo::State> x = core_->latest_state()) rec_.final_state = *x;
  rec_.final_time_offset_std = core_->diagnostics().lidar_time_offset_std;
  rec_.map_points = core_->map().points();
  rec_.fused_points = core_->fused_map().points();
  rec_.dynamic = core_->diagnostics().dynamic;
  rec_.recovery = core_->diagnostics().recovery;
  rec_.points_mapped = core_->diagnostics().points_mapped;
  rec_.points_mapped_moving = core_->diagnostics().points_mapped_labelled;
  const limo::InputCounters& c = core_->counters();
  const limo::OdometryDiagnostics& d = core_->diagnostics();
  std::ostringstream os;
  os << "core: slices " << d.slices << ", updates " << d.updates << ", skipped "
     << d.updates_skipped << ", degenerate " << d.updates_degenerate << ", unreliable "
     << d.updates_unreliable << ", late (realtime) " << d.slices_realtime_late
     << ", rotations mapped " << d.rotations_mapped;
  rec_.log.push_back(os.str());
  os.str("");
  os << "core inputs: imu accepted " << c.imu_accepted << ", points accepted " << c.points_accepted
     << ", before start " << c.points_before_start << ", out of range " << c.points_out_of_range
     << ", dropped (realtime) " << c.points_dropped_realtime << ", imu gap steps "
     << c.imu_gap_steps << ", imu saturated steps " << c.imu_saturated_steps;
  rec_.log.push_back(os.str());
}

void Runner::show_progress(bool last) {
  if (!last && seconds_since(last_progress_) < 0.5) return;
  last_progress_ = Clock::now();
  const double wall = seconds_since(wall_start_);
  const double t = world_->time();
  std::fprintf(stderr, "\r%s: t = %6.2f / %.1f s, v = %5.1f m/s, real-time factor %.2fx   %s",
               scenario_.name.c_str(), t, scenario_.duration, world_->ground_truth().speed,
               wall > 0 ? t / wall : 0.0, last ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace limo::sim::harness
