#include "report/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <vector>

#include "common/process.hpp"
#include "common/scripts.hpp"
#include "harness/config.hpp"
#include "harness/run_folder.hpp"
#include "harness/runner.hpp"
#include "harness/scenario.hpp"
#include "limo/sim/metrics/trajectory_io.hpp"
#include "limo/sim/render/offscreen_renderer.hpp"
#include "limo/sim/render/run_renders.hpp"
#include "limo/sim/sensors/moving_bodies.hpp"
#include "limo/sim/world/mujoco_util.hpp"
#include "limo/sim/world/scene.hpp"

namespace limo::sim::report {
namespace {

namespace fs = std::filesystem;
namespace h = limo::sim::harness;
namespace r = limo::sim::render;

fs::path require_file(const fs::path& dir, const char* name) {
  const fs::path p = dir / name;
  if (!fs::is_regular_file(p)) {
    throw ReportInputError(
        p.string() + (fs::is_directory(p) ? ": is a directory, not a file" : ": file not found"));
  }
  return p;
}

/// map.ply as written by harness::write_ply: binary little-endian float x, y, z.
std::vector<Eigen::Vector3f> read_map_ply(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReportInputError(path.string() + ": cannot open");
  std::string line;
  std::size_t vertices = 0;
  int line_no = 0, properties = 0;
  bool binary_le = false, header_done = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (line == "end_header") {
      header_done = true;
      break;
    }
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string fmt;
      ls >> fmt;
      binary_le = fmt == "binary_little_endian";
    } else if (word == "element") {
      std::string what;
      ls >> what >> vertices;
      if (what != "vertex" || !ls) {
        throw ReportInputError(path.string() + ":" + std::to_string(line_no) +
                               ": expected 'element vertex N'");
      }
    } else if (word == "property") {
      std::string type;
      ls >> type;
      if (type != "float") {
        throw ReportInputError(path.string() + ":" + std::to_string(line_no) +
                               ": only float x, y, z properties are read");
      }
      ++properties;
    }
  }
  if (!header_done || !binary_le || properties != 3) {
    throw ReportInputError(path.string() +
                           ": not a binary little-endian PLY with float x, y, z (as limo writes)");
  }
  std::vector<Eigen::Vector3f> points(vertices);
  for (Eigen::Vector3f& p : points) {
    in.read(reinterpret_cast<char*>(p.data()), 12);
  }
  if (!in) {
    throw ReportInputError(path.string() + ": truncated (header says " + std::to_string(vertices) +
                           " vertices)");
  }
  return points;
}

/// The columns of timeseries.csv the chase moments need.
struct Timeseries {
  std::vector<double> t, yaw_rate_dps, pos_err_m;
};

Timeseries read_timeseries(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw ReportInputError(path.string() + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw ReportInputError(path.string() + ": empty");
  std::vector<std::string> header;
  {
    std::istringstream ls(line);
    std::string col;
    while (std::getline(ls, col, ',')) header.push_back(col);
  }
  auto column = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
      throw ReportInputError(path.string() + ":1: missing column '" + name + "'");
    }
    return std::size_t(it - header.begin());
  };
  const std::size_t ct = column("t"), cy = column("yaw_rate_dps"), ce = column("pos_err_m");
  Timeseries ts;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<double> v;
    std::istringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) {
      char* end = nullptr;
      const double x = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0' || !std::isfinite(x)) {
        throw ReportInputError(path.string() + ":" + std::to_string(line_no) + ": '" + cell +
                               "' is not a finite number");
      }
      v.push_back(x);
    }
    if (v.size() != header.size()) {
      throw ReportInputError(path.string() + ":" + std::to_string(line_no) + ": " +
                             std::to_string(v.size()) + " fields, header has " +
                             std::to_string(header.size()));
    }
    ts.t.push_back(v[ct]);
    ts.yaw_rate_dps.push_back(v[cy]);
    ts.pos_err_m.push_back(v[ce]);
  }
  return ts;
}

std::vector<Eigen::Vector3f> positions(const metrics::Trajectory& traj) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(traj.size());
  for (const Eigen::Isometry3d& T : traj.poses) out.push_back(T.translation().cast<float>());
  return out;
}

/// Index of the trajectory sample nearest to time t.
std::size_t nearest_sample(const metrics::Trajectory& traj, double t) {
  const auto it = std::lower_bound(traj.stamps.begin(), traj.stamps.end(), t);
  if (it == traj.stamps.end()) return traj.size() - 1;
  const std::size_t i = std::size_t(it - traj.stamps.begin());
  if (i > 0 && t - traj.stamps[i - 1] < *it - t) return i - 1;
  return i;
}

/// The chase moments: start, peak |yaw rate|, largest position error (distinct times).
std::vector<double> chase_times(const Timeseries& ts) {
  std::vector<double> times;
  if (ts.t.empty()) return times;
  auto argmax = [](const std::vector<double>& v, auto f) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < v.size(); ++i) {
      if (f(v[i]) > f(v[best])) best = i;
    }
    return best;
  };
  times.push_back(ts.t.front());
  times.push_back(ts.t[argmax(ts.yaw_rate_dps, [](double x) { return std::abs(x); })]);
  times.push_back(ts.t[argmax(ts.pos_err_m, [](double x) { return x; })]);
  std::vector<double> distinct;
  for (double t : times) {
    if (std::none_of(distinct.begin(), distinct.end(),
                     [t](double u) { return std::abs(u - t) < 0.5; })) {
      distinct.push_back(t);
    }
  }
  return distinct;
}

/// A copy of the world's state with the car's free joint set so that its IMU site is at
/// T_world_imu; the rest of the car (wheels, suspension) keeps the copied joint values.
world::DataPtr pose_car(const mjModel* m, const mjData* src, const Eigen::Isometry3d& T_world_imu,
                        const world::ActorPaths& actors, double t) {
  const int chassis = mj_name2id(m, mjOBJ_BODY, world::CarNames::kChassis);
  const int imu = mj_name2id(m, mjOBJ_SITE, world::CarNames::kImuSite);
  if (chassis < 0 || imu < 0) throw std::runtime_error("report: the model has no car chassis/imu");
  int free_joint = -1;
  for (int j = m->body_jntadr[chassis];
       j >= 0 && j < m->body_jntadr[chassis] + m->body_jntnum[chassis]; ++j) {
    if (m->jnt_type[j] == mjJNT_FREE) free_joint = j;
  }
  if (free_joint < 0) throw std::runtime_error("report: the car chassis has no free joint");
  world::DataPtr posed(mj_makeData(m));
  mj_copyData(posed.get(), m, src);
  mj_forward(m, posed.get());
  const mjData* d = posed.get();
  // The IMU's mount on the chassis, from the copied state (a rigid offset).
  auto pose_of = [](const mjtNum* pos, const mjtNum* mat) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(pos[0], pos[1], pos[2]);
    T.linear() = Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(mat);
    return T;
  };
  const Eigen::Isometry3d T_chassis_imu =
      pose_of(d->xpos + 3 * chassis, d->xmat + 9 * chassis).inverse() *
      pose_of(d->site_xpos + 3 * imu, d->site_xmat + 9 * imu);
  const Eigen::Isometry3d T_world_chassis = T_world_imu * T_chassis_imu.inverse();
  mjtNum* q = posed->qpos + m->jnt_qposadr[free_joint];
  const Eigen::Quaterniond rot(T_world_chassis.linear());
  q[0] = T_world_chassis.translation().x();
  q[1] = T_world_chassis.translation().y();
  q[2] = T_world_chassis.translation().z();
  q[3] = rot.w();
  q[4] = rot.x();
  q[5] = rot.y();
  q[6] = rot.z();
  // The moving actors where their paths put them at t.
  world::pose_actor_bodies(posed.get(), world::actor_mocap_ids(m, actors), actors, t);
  mj_forward(m, posed.get());
  return posed;
}

/// One LiDAR revolution cast from a standing pose: what the sensor saw at that moment.
/// One LiDAR revolution cast from a standing pose: what the sensor saw at that moment (the
/// returns off moving actors apart, when `moving` is given: posed over the revolution).
void scan_at(const sensors::SpinningLidar& lidar, const Eigen::Isometry3d& T_world_lidar, double t,
             std::vector<Eigen::Vector3f>& world_pts, std::vector<Eigen::Vector3f>& moving_pts,
             sensors::MovingBodies* moving, const world::ActorPaths& actors) {
  const double t0 = t - lidar.model().sweep_period();
  if (moving) moving->set_motion(actors.poses(t0), t0, actors.poses(t), t);
  std::vector<limo::Point> pts;
  lidar.scan(T_world_lidar, t0, T_world_lidar, t, pts);
  world_pts.reserve(pts.size());
  const Eigen::Isometry3f T = T_world_lidar.cast<float>();
  for (const limo::Point& p : pts) {
    (p.label == limo::kLabelMoving ? moving_pts : world_pts)
        .push_back(T * Eigen::Vector3f(p.x, p.y, p.z));
  }
}

/// The cone with the most map points within 0.4 m of its axis (a well mapped cone), and the
/// trajectory point nearest to it (the camera looks from there). Falls back to the first cone.
void choose_cone_closeup(const world::Track& track, const std::vector<Eigen::Vector3f>& map,
                         const std::vector<Eigen::Vector3f>& gt_path, r::RunRenderInputs& in) {
  if (track.cones.empty()) return;
  std::size_t best = 0;
  std::size_t best_count = 0;
  for (std::size_t c = 0; c < track.cones.size(); ++c) {
    const Eigen::Vector2f xy = track.cones[c].xy.cast<float>();
    std::size_t count = 0;
    for (const Eigen::Vector3f& p : map) {
      if (p.z() > 0.02F && p.z() < 0.6F && (p.head<2>() - xy).squaredNorm() < 0.16F) ++count;
    }
    if (count > best_count) {
      best_count = count;
      best = c;
    }
  }
  const Eigen::Vector2d cone = track.cones[best].xy;
  in.cones_lookat = Eigen::Vector3d(cone.x(), cone.y(), 0.2);
  if (!gt_path.empty()) {
    const auto nearest = std::min_element(gt_path.begin(), gt_path.end(), [&](auto& a, auto& b) {
      return (a.template head<2>().template cast<double>() - cone).squaredNorm() <
             (b.template head<2>().template cast<double>() - cone).squaredNorm();
    });
    const Eigen::Vector2d from = nearest->head<2>().cast<double>();
    const Eigen::Vector2d dir = cone - from;
    // Seen from the path, turned 35 degrees off the perpendicular: the neighbours along the
    // cone row (<= 5 m apart) are in the picture too.
    if (dir.norm() > 0.1) in.cones_azimuth = std::atan2(dir.y(), dir.x()) + 0.6;
    in.cones_distance = 8.0;
  }
}

/// One LiDAR revolution (with the run's effects) from the ground-truth pose nearest to the
/// close-up cone: its returns within 2 m of the cone, each flagged mixed or not (PointTag).
void cone_scan_near(const sensors::EmbreeScene& scene, const h::RunSetup& setup,
                    const Eigen::Isometry3d& T_imu_lidar, const metrics::Trajectory& gt,
                    r::RunRenderInputs& in) {
  if (gt.empty()) return;
  const Eigen::Vector2d cone = in.cones_lookat.head<2>();
  std::size_t nearest = 0;
  for (std::size_t i = 1; i < gt.size(); ++i) {
    if ((gt.poses[i].translation().head<2>() - cone).squaredNorm() <
        (gt.poses[nearest].translation().head<2>() - cone).squaredNorm()) {
      nearest = i;
    }
  }
  const sensors::SpinningLidar lidar(scene, setup.scenario.sensors.lidar,
                                     setup.scenario.sensors.lidar_sim);
  const Eigen::Isometry3d T = gt.poses[nearest] * T_imu_lidar;
  const double t = gt.stamps[nearest];
  std::vector<limo::Point> pts;
  std::vector<sensors::PointTag> tags;
  lidar.scan(T, t - lidar.model().sweep_period(), T, t, pts, &tags);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p = T * pts[i].xyz().cast<double>();
    if ((p.head<2>() - cone).norm() > 2.0) continue;
    in.cone_scan.push_back(p.cast<float>());
    in.cone_scan_mixed.push_back(tags[i].mixed);
  }
}

}  // namespace

ReportKind classify_report_folder(const fs::path& dir) {
  if (!fs::is_directory(dir)) {
    throw ReportInputError(dir.string() +
                           (fs::exists(dir) ? ": not a folder" : ": no such folder"));
  }
  if (fs::is_regular_file(dir / "metrics.json")) return ReportKind::kRun;
  if (fs::is_regular_file(dir / "sweep.csv")) return ReportKind::kSweep;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (e.is_directory() && fs::is_regular_file(e.path() / "metrics.json")) {
      return ReportKind::kResults;
    }
  }
  throw ReportInputError(dir.string() +
                         ": neither a run folder (metrics.json), a sweep folder (sweep.csv) nor "
                         "a results folder (sub-folders with metrics.json)");
}

void render_run_folder(const fs::path& run_dir, const RunRenderOptions& options) {
  // Inputs first, so that a missing file is reported before anything heavy starts.
  const fs::path scenario_file = require_file(run_dir, "scenario.yaml");
  const fs::path gt_file = require_file(run_dir, "gt.tum");
  const fs::path est_file = require_file(run_dir, "est.tum");
  const fs::path map_file = require_file(run_dir, "map.ply");
  const fs::path ts_file = require_file(run_dir, "timeseries.csv");

  metrics::Trajectory gt, est;
  try {
    gt = metrics::read_tum(gt_file.string());
    est = metrics::read_tum(est_file.string());
  } catch (const std::exception& e) {
    throw ReportInputError(e.what());
  }
  if (gt.empty()) throw ReportInputError(gt_file.string() + ": no poses");
  const std::vector<Eigen::Vector3f> map = read_map_ply(map_file);
  const Timeseries ts = read_timeseries(ts_file);

  h::RunSetup setup;
  try {
    setup = h::load_run_setup(scenario_file);
  } catch (const std::exception& e) {
    throw ReportInputError(e.what());
  }
  // The world and the scene exactly as the run had them (the core is not built).
  world::install_mujoco_handlers();
  h::RunnerOptions runner_options;
  runner_options.run_core = false;
  std::unique_ptr<h::Runner> runner;
  try {
    runner = std::make_unique<h::Runner>(setup, runner_options);
  } catch (const std::invalid_argument& e) {
    throw ReportInputError(scenario_file.string() + ": " + e.what());
  }
  const mjModel* model = runner->world().model();
  const mjData* data = runner->world().data();

  r::RunRenderInputs in;
  in.gt_path = positions(gt);
  in.est_path = positions(est);
  in.map_points = map;
  in.map_distance_max = options.map_distance_max;
  in.map_distance.reserve(map.size());
  for (const Eigen::Vector3f& p : map) {
    in.map_distance.push_back(float(runner->scene().distance_to_surface(p.cast<double>())));
  }
  choose_cone_closeup(runner->track(), map, in.gt_path, in);
  cone_scan_near(runner->scene(), setup, runner->world().T_imu_lidar(), gt, in);

  // Chase frames: the car posed at its ground truth of each moment, with one revolution of
  // the LiDAR cast from there.
  const Eigen::Isometry3d T_imu_lidar = runner->world().T_imu_lidar();
  sensors::SpinningLidar lidar(runner->scene(), setup.scenario.sensors.lidar,
                               setup.scenario.sensors.lidar_sim);
  const world::ActorPaths& actors = runner->world().actors();
  std::unique_ptr<sensors::MovingBodies> moving;
  if (actors.size() > 0) {
    moving = std::make_unique<sensors::MovingBodies>(model);
    lidar.set_moving_bodies(moving.get());
  }
  std::vector<world::DataPtr> posed;
  for (double t : chase_times(ts)) {
    const Eigen::Isometry3d& T_world_imu = gt.poses[nearest_sample(gt, t)];
    posed.push_back(pose_car(model, data, T_world_imu, actors, t));
    r::ChaseFrame f;
    f.position = T_world_imu.translation();
    const Eigen::Vector3d fwd = T_world_imu.linear().col(0);
    f.yaw = std::atan2(fwd.y(), fwd.x());
    scan_at(lidar, T_world_imu * T_imu_lidar, t, f.scan, f.scan_moving, moving.get(), actors);
    f.data = posed.back().get();
    in.chase_frames.push_back(std::move(f));
  }
  // Top view, map and close-up show the car where the run ended.
  const world::DataPtr at_end = pose_car(model, data, gt.poses.back(), actors, gt.stamps.back());
  r::OffscreenRenderer renderer(model, options.width, options.height);
  r::write_run_renders(renderer, at_end.get(), in, run_dir);
}

int run_report_script(const std::string& mode_flag, const fs::path& dir) {
  std::vector<std::string> args = {common::python(),
                                   (common::scripts_dir() / "report" / "report.py").string()};
  if (!mode_flag.empty()) args.push_back(mode_flag);
  args.push_back(dir.string());
  const int rc = common::run_and_wait(args);
  if (rc < 0) throw std::runtime_error("report: cannot start " + args[0]);
  return rc;
}

fs::path write_report(const fs::path& dir, const RunRenderOptions& options) {
  const ReportKind kind = classify_report_folder(dir);
  if (kind == ReportKind::kRun) {
    harness::remove_stale_report(dir);  // e.g. chase frames of an earlier report
    render_run_folder(dir, options);
  }
  const char* flag = kind == ReportKind::kRun     ? ""
                     : kind == ReportKind::kSweep ? "--sweep"
                                                  : "--summary";
  const int status = run_report_script(flag, dir);
  if (status == 2) throw ReportInputError("report.py rejected " + dir.string() + " (see above)");
  // --summary exits 1 when some run folder could not be read; the page is still written.
  if (status != 0 && !(kind == ReportKind::kResults && status == 1)) {
    throw std::runtime_error("report.py failed on " + dir.string() + " (exit " +
                             std::to_string(status) + ")");
  }
  return dir / (kind == ReportKind::kResults ? "summary.html" : "report.html");
}

}  // namespace limo::sim::report
