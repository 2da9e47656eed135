#include "harness/run_metrics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "harness/map_product.hpp"
#include "limo/sim/metrics/evaluation.hpp"
#include "limo/sim/metrics/polyline.hpp"
#include "limo/sim/metrics/statistics.hpp"
#include "limo/sim/world/scene.hpp"

namespace limo::sim::harness {
namespace {

namespace m = limo::sim::metrics;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDeg = 180.0 / M_PI;

Eigen::Isometry3d mount_pose(const world::Mount& mount) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(mount.rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(mount.rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(mount.rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = mount.xyz;
  return T;
}

/// The four tyre contact points (FL, FR, RL, RR) in the chassis frame.
std::array<Eigen::Vector3d, 4> contact_points(const world::CarParams& car) {
  return {Eigen::Vector3d(car.wheelbase, car.track_front / 2, 0.0),
          Eigen::Vector3d(car.wheelbase, -car.track_front / 2, 0.0),
          Eigen::Vector3d(0.0, car.track_rear / 2, 0.0),
          Eigen::Vector3d(0.0, -car.track_rear / 2, 0.0)};
}

/// A boundary as a metrics polyline (repeated vertices dropped), if it has one.
std::optional<m::Polyline> boundary(const world::Polyline& line) {
  std::vector<Eigen::Vector2d> v;
  for (const Eigen::Vector2d& p : line.points()) {
    if (v.empty() || (p - v.back()).norm() > 1e-6) v.push_back(p);
  }
  if (line.closed() && v.size() > 2 && (v.front() - v.back()).norm() < 1e-6) v.pop_back();
  if (v.size() < 2) return std::nullopt;
  return m::Polyline(std::move(v), line.closed());
}

struct TrackLimits {
  std::vector<double> lateral_errors;  ///< m, |d_est - d_true| per wheel and sample
  std::vector<double> worst_signed;    ///< m, per sample: the wheel with the largest error
  std::size_t crossings_gt = 0, crossings_detected = 0, crossings_false = 0;
};

TrackLimits track_limits(const AlignedTrajectories& tr, const std::vector<std::size_t>& samples,
                         const world::Track& track, const world::CarParams& car) {
  TrackLimits out;
  const Eigen::Isometry3d T_imu_chassis = mount_pose(car.imu_mount).inverse();
  const auto contacts = contact_points(car);
  std::vector<double> stamps;
  std::vector<std::vector<Eigen::Vector2d>> true_xy, est_xy;  // [sample][wheel]
  for (std::size_t i : samples) {
    const double t = tr.truth.stamps[i];
    const Eigen::Isometry3d T_true = tr.truth.poses[i] * T_imu_chassis;
    const Eigen::Isometry3d T_est = m::pose_at(tr.estimate, t) * T_imu_chassis;
    stamps.push_back(t);
    true_xy.emplace_back();
    est_xy.emplace_back();
    double worst = 0.0;
    for (std::size_t w = 0; w < 4; ++w) {
      const Eigen::Vector2d a = (T_true * contacts[w]).head<2>();
      const Eigen::Vector2d b = (T_est * contacts[w]).head<2>();
      true_xy.back().push_back(a);
      est_xy.back().push_back(b);
      const double e = track.signed_distance_to_boundary(b) - track.signed_distance_to_boundary(a);
      out.lateral_errors.push_back(std::abs(e));
      if (std::abs(e) > std::abs(worst)) worst = e;
    }
    out.worst_signed.push_back(worst);
  }
  if (stamps.size() < 2) return out;
  // Crossing events of the footprint (a wheel passing a boundary line), true vs estimated.
  for (const world::Polyline* line : {&track.left_boundary(), &track.right_boundary()}) {
    const std::optional<m::Polyline> b = boundary(*line);
    if (!b) continue;
    const m::CrossingScore s =
        m::match_crossings(m::detect_footprint_crossings(*b, stamps, true_xy),
                           m::detect_footprint_crossings(*b, stamps, est_xy));
    out.crossings_gt += s.crossings_gt;
    out.crossings_detected += s.crossings_detected;
    out.crossings_false += s.crossings_false;
  }
  return out;
}

/// Separating-axis test of two convex polygons (vertices in order).
bool convex_overlap(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  for (const std::vector<Eigen::Vector2d>* poly : {&a, &b}) {
    const std::size_t n = poly->size();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d e = (*poly)[(i + 1) % n] - (*poly)[i];
      const Eigen::Vector2d axis(-e.y(), e.x());
      double a_lo = kInf, a_hi = -kInf, b_lo = kInf, b_hi = -kInf;
      for (const Eigen::Vector2d& p : a)
        a_lo = std::min(a_lo, p.dot(axis)), a_hi = std::max(a_hi, p.dot(axis));
      for (const Eigen::Vector2d& p : b)
        b_lo = std::min(b_lo, p.dot(axis)), b_hi = std::max(b_hi, p.dot(axis));
      if (a_hi < b_lo || b_hi < a_lo) return false;
    }
  }
  return true;
}

Json error_block(const AlignedTrajectories& tr, std::vector<std::string>& notes) {
  Json j;
  m::Evaluation e;
  bool ok = false;
  if (tr.estimate.size() >= 3) {
    try {
      e = m::evaluate(tr.truth_at_estimate, tr.estimate);
      ok = true;
    } catch (const std::exception& ex) {
      notes.push_back(std::string("evaluation failed: ") + ex.what());
    }
  } else {
    notes.push_back("fewer than 3 estimated poses: no trajectory metrics");
  }
  j["seed_relative_pct"] = json_number(ok ? e.incremental.relative_pct : kNaN);
  j["ate_rmse_m"] = json_number(ok ? e.ate.trans.rmse : kNaN);
  j["rpe_1s_trans_m"] = json_number(ok ? e.rpe_time.trans.rmse : kNaN);
  j["rpe_1s_rot_deg"] = json_number(ok ? e.rpe_time.rot.rmse : kNaN);
  j["kitti_short_trans_pct"] = json_number(ok ? e.kitti_short.trans_pct : kNaN);
  j["kitti_short_rot_deg_per_m"] = json_number(ok ? e.kitti_short.rot_deg_per_m : kNaN);
  j["final_pos_err_m"] = json_number(ok ? e.final_pos_err_m : kNaN);
  j["max_pos_err_m"] = json_number(ok ? e.max_pos_err_m : kNaN);
  j["max_yaw_err_deg"] = json_number(ok ? e.max_yaw_err_deg : kNaN);
  j["matched_poses"] = ok ? e.matched_poses : 0;
  return j;
}

/// m, a map point farther than this from every static surface is a ghost: 10 times the HDL-32E's
/// range noise (2 cm), beyond any registration error of a passing run.
constexpr double kGhostDistance = 0.2;

Json map_block(const Scenario& spec, const RunRecord& record, const sensors::EmbreeScene& scene,
               const std::vector<limo::FusedMap::Point>& fused_world) {
  std::vector<double> d;
  if (record.T_world_coreworld) {
    d.reserve(record.map_points.size());
    for (const Eigen::Vector3f& p : record.map_points) {
      d.push_back(scene.distance_to_surface(*record.T_world_coreworld * p.cast<double>()));
    }
  }
  Json j;
  j["points"] = record.map_points.size();
  j["rms_to_surface_m"] = json_number(m::rms(d));
  j["p95_to_surface_m"] = json_number(d.empty() ? kNaN : m::percentile(d, 95.0));
  // Ghosts: map points no static surface explains (moving objects mapped, gross misregistration).
  const auto ghosts = [](const std::vector<double>& dist) {
    return std::size_t(
        std::count_if(dist.begin(), dist.end(), [](double x) { return x > kGhostDistance; }));
  };
  j["ghost_points"] = ghosts(d);
  const std::vector<double> reg = registration_errors(record, scene, spec.core.preprocess.min_range,
                                                      spec.core.preprocess.max_range);
  j["registration_samples"] = reg.size();
  j["registration_rms_m"] = json_number(m::rms(reg));
  j["registration_p95_m"] = json_number(reg.empty() ? kNaN : m::percentile(reg, 95.0));
  // The fused map (the product): every k-th of its points scored, at most kFusedScored.
  constexpr std::size_t kFusedScored = 200000;
  const std::size_t stride = std::max<std::size_t>(1, fused_world.size() / kFusedScored + 1);
  std::vector<double> f;
  for (std::size_t i = 0; i < fused_world.size(); i += stride)
    f.push_back(scene.distance_to_surface(fused_world[i].p.cast<double>()));
  j["fused_points"] = fused_world.size();
  j["fused_rms_to_surface_m"] = json_number(m::rms(f));
  j["fused_p95_to_surface_m"] = json_number(f.empty() ? kNaN : m::percentile(f, 95.0));
  j["fused_ghost_points"] = ghosts(f) * stride;  // scored every stride-th: scaled back
  return j;
}

/// The moving actors and the dynamic-point filter: what reached the map, by the labels.
Json dynamic_block(const Scenario& spec, const RunRecord& r) {
  const limo::DynamicCounters& c = r.dynamic;
  const auto ratio = [](double a, double b) { return b > 0 ? a / b : kNaN; };
  Json j;
  using Mode = limo::DynamicParams::Mode;
  const Mode mode = spec.core.dynamic.mode;
  j["mode"] = mode == Mode::kOff ? "off" : (mode == Mode::kDetect ? "detect" : "oracle");
  j["moving_returns"] = r.moving_returns;
  j["moving_offered"] = c.labelled;
  j["moving_mapped"] = r.points_mapped_moving;
  j["moving_mapped_fraction"] =
      json_number(ratio(double(r.points_mapped_moving), double(c.labelled)));
  j["judged_dynamic"] = c.dynamic;
  j["judged_next_to_mask"] = c.near_masked;
  j["detector_recall"] = json_number(ratio(double(c.labelled_dynamic), double(c.labelled)));
  j["detector_precision"] = json_number(ratio(double(c.labelled_dynamic), double(c.dynamic)));
  j["static_removed_fraction"] =
      json_number(ratio(double(c.dynamic - c.labelled_dynamic), double(c.tested - c.labelled)));
  j["masked_points"] = c.masked;
  return j;
}

Json timing_block(const RunRecord& r) {
  std::vector<double> latency;
  for (const SliceRecord& s : r.slices) latency.push_back(s.latency_ms);
  const double span = r.estimates.size() >= 2 ? r.estimates.back().t - r.estimates.front().t : 0;
  Json j;
  j["core_cpu_s"] = r.core_cpu_s;
  j["core_wall_s"] = r.core_wall_s;
  j["core_realtime_factor"] = json_number(r.core_cpu_s > 0 ? r.sim_duration / r.core_cpu_s : kNaN);
  j["run_wall_s"] = r.wall_s;
  j["run_realtime_factor"] = json_number(r.wall_s > 0 ? r.sim_duration / r.wall_s : kNaN);
  j["update_ms_p50"] = json_number(latency.empty() ? kNaN : m::percentile(latency, 50.0));
  j["update_ms_p99"] = json_number(latency.empty() ? kNaN : m::percentile(latency, 99.0));
  j["state_rate_hz"] = json_number(span > 0 ? double(r.estimates.size() - 1) / span : kNaN);
  j["dropped_slices"] = r.dropped_slices;
  j["peak_rss_mb"] = r.peak_rss_mb;
  j["rss_end_mb"] = json_number(r.rss.empty() ? kNaN : r.rss.back().rss_mb);
  j["record_end_mb"] = json_number(r.rss.empty() ? kNaN : r.rss.back().record_mb);
  // Memory that grows with the distance after the first lap (or, off a loop, the first 100 m:
  // start-up, the map's first fill) is a leak on a long run: the process' resident set, and the
  // heap in use net of the run record's samples (the harness' scoring data, linear by design):
  // the simulator's and the core's own.
  const double from = r.lap_length_m > 0 ? r.lap_length_m : 100.0;
  j["rss_growth_mb_per_km"] = json_number(rss_growth_mb_per_km(r.rss, from, false));
  j["rss_net_growth_mb_per_km"] = json_number(rss_growth_mb_per_km(r.rss, from, true));
  // Where the core's time goes: ms per slice by pipeline stage.
  const double per_slice = r.slices.empty() ? kNaN : 1e3 / double(r.slices.size());
  Json stage;
  stage["predict"] = json_number(per_slice * r.core_stage_s.predict);
  stage["compensate"] = json_number(per_slice * r.core_stage_s.compensate);
  stage["localize"] = json_number(per_slice * r.core_stage_s.localize);
  stage["map"] = json_number(per_slice * r.core_stage_s.map);
  stage["other"] = json_number(per_slice * r.core_stage_s.other);
  j["stage_ms_per_slice"] = stage;
  return j;
}

/// The core's states in the true world (origin alignment), pose = T_world_coreworld *
/// T_world_imu * T_imu_frame(state), inside [t0, t1], time-ordered, ending at the first
/// non-finite pose (a diverged core). Empty without the alignment.
template <class Frame>
m::Trajectory placed_estimates(const RunRecord& record, Frame T_imu_frame, double t0 = -kInf,
                               double t1 = kInf) {
  m::Trajectory out;
  if (!record.T_world_coreworld) return out;
  for (const limo::State& x : record.estimates) {
    if (x.t < t0 || x.t > t1) continue;
    const Eigen::Isometry3d T = *record.T_world_coreworld * x.T_world_imu() * T_imu_frame(x);
    if (!T.matrix().allFinite()) break;
    if (!out.empty() && x.t <= out.stamps.back()) continue;
    out.push_back(x.t, T);
  }
  return out;
}

}  // namespace

std::vector<double> registration_errors(const RunRecord& record, const sensors::EmbreeScene& scene,
                                        double min_range, double max_range) {
  std::vector<double> out;
  const m::Trajectory lidar =
      placed_estimates(record, [](const limo::State& x) { return x.T_imu_lidar(); });
  if (lidar.size() < 2) return out;
  out.reserve(record.returns.size());
  for (const ReturnSample& r : record.returns) {
    if (r.t < lidar.stamps.front() || r.t > lidar.stamps.back()) continue;
    const double range = r.p_lidar.cast<double>().norm();
    if (range < min_range || range > max_range) continue;
    out.push_back(scene.distance_to_surface(m::pose_at(lidar, r.t) * r.p_lidar.cast<double>()));
  }
  return out;
}

std::size_t cone_hits(const m::Trajectory& truth, const world::Track& track,
                      const world::CarParams& car) {
  if (truth.empty() || track.cones.empty()) return 0;
  const Eigen::Isometry3d T_imu_chassis = mount_pose(car.imu_mount).inverse();
  const std::vector<world::FootprintBox> boxes = world::car_footprint(car);
  // Chassis-frame corners of each box, and a circle around the whole footprint (a cone
  // further than its radius plus a cone's base cannot touch it).
  std::vector<std::array<Eigen::Vector3d, 4>> corners;
  Eigen::Vector2d lo = boxes.front().min, hi = boxes.front().max;
  for (const world::FootprintBox& b : boxes) {
    corners.push_back(
        {Eigen::Vector3d(b.min.x(), b.min.y(), 0), Eigen::Vector3d(b.max.x(), b.min.y(), 0),
         Eigen::Vector3d(b.max.x(), b.max.y(), 0), Eigen::Vector3d(b.min.x(), b.max.y(), 0)});
    lo = lo.cwiseMin(b.min);
    hi = hi.cwiseMax(b.max);
  }
  const Eigen::Vector3d centre(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), 0.0);
  const double reach = 0.5 * (hi - lo).norm() + world::cone_base_size(world::ConeType::kBigOrange);
  std::vector<std::vector<Eigen::Vector2d>> cone_squares;
  for (const world::Cone& c : track.cones) {
    const double h = 0.5 * world::cone_base_size(c.type);
    cone_squares.push_back({c.xy + Eigen::Vector2d(-h, -h), c.xy + Eigen::Vector2d(h, -h),
                            c.xy + Eigen::Vector2d(h, h), c.xy + Eigen::Vector2d(-h, h)});
  }
  std::vector<bool> hit(track.cones.size(), false);
  const auto check = [&](const Eigen::Isometry3d& T_world_chassis) {
    const Eigen::Vector2d mid = (T_world_chassis * centre).head<2>();
    std::vector<std::vector<Eigen::Vector2d>> parts;
    for (std::size_t k = 0; k < track.cones.size(); ++k) {
      if (hit[k] || (track.cones[k].xy - mid).norm() > reach) continue;
      if (parts.empty()) {
        for (const auto& box : corners) {
          parts.emplace_back();
          for (const Eigen::Vector3d& p : box)
            parts.back().push_back((T_world_chassis * p).head<2>());
        }
      }
      for (const auto& part : parts) {
        if (convex_overlap(part, cone_squares[k])) {
          hit[k] = true;
          break;
        }
      }
    }
  };
  constexpr double kStep = 0.05, kStepRot = M_PI / 180.0;  // m, rad between checks
  check(truth.poses.front() * T_imu_chassis);
  for (std::size_t i = 1; i < truth.size(); ++i) {
    const Eigen::Isometry3d& a = truth.poses[i - 1];
    const Eigen::Isometry3d& b = truth.poses[i];
    const double moved = (b.translation() - a.translation()).norm();
    const double turned = m::rotation_angle(a.linear().transpose() * b.linear());
    const int steps = std::max(1, int(std::ceil(std::max(moved / kStep, turned / kStepRot))));
    for (int s = 1; s <= steps; ++s) {
      check(m::interpolate_se3(a, b, double(s) / steps) * T_imu_chassis);
    }
  }
  return std::size_t(std::count(hit.begin(), hit.end(), true));
}

/// Impacts, from the true motion: the horizontal acceleration of the IMU site by second
/// differences of the true positions (200 Hz), above 5 g (an FS car corners and brakes at
/// 2-3 g, so only a collision gets there); one impact per episode (0.3 s apart). And how the
/// estimate came through the first: its largest position error from 2 s after it to the end,
/// and the time after it until the error stays below 0.5 m (issue #20's crash_recovery).
Json impact_block(const RunRecord& record, const std::vector<TimeseriesRow>& rows) {
  constexpr double kImpactAcc = 5.0 * 9.80665, kEpisodeGap = 0.3, kSettle = 2.0, kBound = 0.5;
  int count = 0;
  double first = kNaN, peak = 0.0, last = -1e9;
  const std::vector<TruthSample>& g = record.truth;
  for (std::size_t k = 1; k + 1 < g.size(); ++k) {
    const double h0 = g[k].t - g[k - 1].t, h1 = g[k + 1].t - g[k].t;
    if (h0 <= 0.0 || h1 <= 0.0) continue;
    const Eigen::Vector3d v0 =
        (g[k].T_world_imu.translation() - g[k - 1].T_world_imu.translation()) / h0;
    const Eigen::Vector3d v1 =
        (g[k + 1].T_world_imu.translation() - g[k].T_world_imu.translation()) / h1;
    const double acc = (v1 - v0).head<2>().norm() / (0.5 * (h0 + h1));
    if (acc < kImpactAcc) continue;
    if (g[k].t - last > kEpisodeGap) {
      ++count;
      if (count == 1) first = g[k].t;
    }
    last = g[k].t;
    peak = std::max(peak, acc);  // over all impacts
  }
  double speed_before = kNaN, after_max = kNaN, recovery = kNaN;
  if (count > 0) {
    for (const TruthSample& s : g) {
      if (s.t <= first - 0.1) speed_before = s.speed;
    }
    double worst = 0.0, last_above = first;
    bool any = false;
    for (const TimeseriesRow& r : rows) {
      if (r.t < first) continue;
      if (r.pos_err_m >= kBound) last_above = r.t;
      if (r.t >= first + kSettle) worst = std::max(worst, r.pos_err_m), any = true;
    }
    if (any) after_max = worst;
    if (!rows.empty() && rows.back().t >= first) recovery = last_above - first;
  }
  return {{"count", count},
          {"first_t_s", json_number(first)},
          {"speed_before_mps", json_number(speed_before)},
          {"peak_acc_mps2", json_number(count > 0 ? peak : kNaN)},
          {"max_pos_err_after_2s_m", json_number(after_max)},
          {"recovery_time_s", json_number(recovery)}};
}

AlignedTrajectories align_trajectories(const RunRecord& record) {
  AlignedTrajectories out;
  for (const TruthSample& s : record.truth) {
    if (out.truth.empty() || s.t > out.truth.stamps.back()) out.truth.push_back(s.t, s.T_world_imu);
  }
  if (!record.T_world_coreworld || out.truth.size() < 2) return out;
  out.estimate = placed_estimates(
      record, [](const limo::State&) { return Eigen::Isometry3d::Identity(); },
      out.truth.stamps.front(), out.truth.stamps.back());
  for (std::size_t i = 0; i < out.estimate.size(); ++i) {
    const double t = out.estimate.stamps[i];
    out.truth_at_estimate.push_back(t, m::pose_at(out.truth, t));
  }
  return out;
}

/// What the car felt while driving (> 1 m/s): the road under its wheels, its suspension, the
/// true vertical specific force at the IMU.
Json ride_block(const RunRecord& r) {
  std::vector<double> road, travel, acc;
  double dt = 0.0, off_ground = 0.0;
  for (std::size_t k = 0; k < r.ride.size(); ++k) {
    const RideSample& s = r.ride[k];
    if (k > 0) dt = s.t - r.ride[k - 1].t;
    if (s.speed < 1.0) continue;
    for (int i = 0; i < 4; ++i)
      road.push_back(s.road_z[i]), travel.push_back(std::abs(s.suspension[i]));
    acc.push_back(s.acc_z);
    if (s.wheels_on_ground < 4) off_ground += dt;
  }
  auto stddev = [](const std::vector<double>& v) {
    if (v.size() < 2) return kNaN;
    double mean = 0, sq = 0;
    for (double x : v) mean += x / double(v.size());
    for (double x : v) sq += (x - mean) * (x - mean) / double(v.size() - 1);
    return std::sqrt(sq);
  };
  return {
      {"road_height_std_m", json_number(stddev(road))},
      {"suspension_travel_p99_m", json_number(travel.empty() ? kNaN : m::percentile(travel, 99.0))},
      {"wheel_off_ground_s", off_ground},
      {"vertical_acc_std_mps2", json_number(stddev(acc))}};
}

Scores score_run(const RunSetup& setup, const RunRecord& record, const AlignedTrajectories& tr,
                 const sensors::EmbreeScene& scene, const world::Track& track,
                 const world::CarParams& car) {
  const Scenario& spec = setup.scenario;
  Scores out;
  std::vector<std::string> notes;
  Json& j = out.metrics;
  j["scenario"] = spec.name;
  j["seed"] = spec.seed;
  j["mode"] = spec.mode == RunMode::kRealtime ? "realtime" : "lockstep";
  j["sim_duration_s"] = record.sim_duration;
  j["distance_m"] = record.distance;
  j["gt"] = {{"peak_speed_mps", record.peak_speed},
             {"peak_yaw_rate_dps", record.peak_yaw_rate * kDeg},
             {"speed_at_peak_yaw_mps", record.speed_at_peak_yaw}};
  j["error"] = error_block(tr, notes);
  out.fused_world = fused_in_world(record);
  j["map"] = map_block(spec, record, scene, out.fused_world);
  out.cones = limo::extract_cones(out.fused_world, spec.core.cone_map);
  j["cones"] = cones_block(out.cones, track,
                           match_cones(out.cones, track, tr.truth, spec.core.fused_map.max_range));

  // Truth samples inside the estimate's span: the time series and the track limits.
  std::vector<std::size_t> samples;
  if (tr.estimate.size() >= 2) {
    for (std::size_t i = 0; i < tr.truth.size(); ++i) {
      const double t = tr.truth.stamps[i];
      if (t >= tr.estimate.stamps.front() && t <= tr.estimate.stamps.back()) samples.push_back(i);
    }
  }
  const TrackLimits limits = track_limits(tr, samples, track, car);
  j["track_limits"] = {
      {"lateral_err_p95_m",
       json_number(limits.lateral_errors.empty() ? kNaN
                                                 : m::percentile(limits.lateral_errors, 95.0))},
      {"crossings_gt", limits.crossings_gt},
      {"crossings_detected", limits.crossings_detected},
      {"crossings_false", limits.crossings_false},
      {"crossings_missed", limits.crossings_gt - limits.crossings_detected},
      {"cone_hits", cone_hits(tr.truth, track, car)}};
  j["timing"] = timing_block(record);
  j["inputs"] = {
      {"lidar_points", record.lidar_points}, {"lidar_points_used", record.lidar_points_used},
      {"imu_samples", record.imu_samples},   {"lidar_lost_s", record.lidar_lost_s},
      {"imu_lost_s", record.imu_lost_s},     {"imu_saturated_steps", record.imu_saturated_steps}};

  // Extrinsics: the core's final estimate against the true mount, and its LiDAR-IMU time
  // offset (the prior when not estimated) against the faults' clock offset at its time.
  const Eigen::Isometry3d T_est = record.final_state.T_imu_lidar();
  const Eigen::Isometry3d& T_true = record.T_imu_lidar_true;
  const sensors::FaultConfig& faults = spec.faults;
  const double offset_est = record.final_state.lidar_time_offset;
  j["extrinsics"] = {
      {"final_rot_err_deg",
       json_number(m::rotation_angle(T_true.linear().transpose() * T_est.linear()) * kDeg)},
      {"final_trans_err_m", json_number((T_est.translation() - T_true.translation()).norm())},
      {"final_time_offset_s", json_number(offset_est)},
      {"final_time_offset_err_s",
       json_number(std::abs(offset_est - faults.lidar_clock_offset(record.final_state.t)))},
      {"final_time_offset_std_s", json_number(record.final_time_offset_std)}};
  j["dynamic"] = dynamic_block(spec, record);
  const limo::RecoveryCounters& rc = record.recovery;
  j["recovery"] = {
      {"enabled", spec.core.recovery.enabled},
      {"events", rc.events},
      {"saturation_events", rc.saturation_events},
      {"resets", rc.resets},
      {"recovered", rc.recovered},
      {"disturbed_s", rc.disturbed_s},
      {"first_onset_t_s", json_number(rc.first_onset_t < 0 ? kNaN : rc.first_onset_t)},
      {"last_recovered_t_s", json_number(rc.last_recovered_t < 0 ? kNaN : rc.last_recovered_t)}};
  if (!record.ride.empty()) j["ride"] = ride_block(record);
  j["notes"] = notes;

  // The time offset over the run: the prior until the first slice, then each slice's.
  out.time_offset_estimated = spec.core.localizer.estimate_time_offset;
  const double offset_prior = setup.core_sensors(record.T_imu_lidar_true).lidar_time_offset;
  std::size_t next_slice = 0;
  double offset = offset_prior, offset_std = spec.core.localizer.init_time_offset_std;
  std::size_t next_rss = 0;
  double rss_mb = record.rss.empty() ? 0.0 : record.rss.front().rss_mb;
  out.rss = !record.rss.empty();

  for (std::size_t k = 0; k < samples.size(); ++k) {
    const std::size_t i = samples[k];
    const TruthSample& g = record.truth[i];
    while (next_slice < record.slices.size() && record.slices[next_slice].t <= g.t) {
      offset = record.slices[next_slice].time_offset_s;
      offset_std = record.slices[next_slice].time_offset_std_s;
      ++next_slice;
    }
    const Eigen::Isometry3d& T_true_imu = tr.truth.poses[i];
    const Eigen::Isometry3d T_est_imu = m::pose_at(tr.estimate, g.t);
    const Eigen::Vector3d e = T_est_imu.translation() - T_true_imu.translation();
    const Eigen::Vector3d r =
        Eigen::AngleAxisd(T_true_imu.linear().transpose() * T_est_imu.linear()).angle() *
        Eigen::AngleAxisd(T_true_imu.linear().transpose() * T_est_imu.linear()).axis();
    const double yaw_err =
        m::wrap_angle(m::yaw_of(T_est_imu.linear()) - m::yaw_of(T_true_imu.linear()));
    while (next_rss < record.rss.size() && record.rss[next_rss].t <= g.t) {
      rss_mb = record.rss[next_rss].rss_mb;
      ++next_rss;
    }
    out.timeseries.push_back({g.t, g.speed, g.yaw_rate * kDeg, e.norm(), yaw_err * kDeg, e.x(),
                              e.y(), e.z(), r.x() * kDeg, r.y() * kDeg,
                              k < limits.worst_signed.size() ? limits.worst_signed[k] : 0.0, offset,
                              offset_std, faults.lidar_clock_offset(g.t), rss_mb});
  }
  j["impact"] = impact_block(record, out.timeseries);
  return out;
}

TrajectoryScore score_trajectory(const m::Trajectory& truth, const m::Trajectory& estimate) {
  TrajectoryScore out;
  AlignedTrajectories tr;
  tr.truth = truth;
  if (estimate.size() >= 1 && truth.size() >= 2) {
    const double t0 = estimate.stamps.front();
    const Eigen::Isometry3d T_world_est = m::pose_at(truth, t0) * estimate.poses.front().inverse();
    for (std::size_t i = 0; i < estimate.size(); ++i) {
      const double t = estimate.stamps[i];
      if (t < truth.stamps.front() || t > truth.stamps.back()) continue;
      if (!estimate.poses[i].matrix().allFinite()) break;  // a diverged method
      tr.estimate.push_back(t, T_world_est * estimate.poses[i]);
      tr.truth_at_estimate.push_back(t, m::pose_at(truth, t));
    }
  }
  out.error = error_block(tr, out.notes);
  out.estimate_in_world = tr.estimate;
  if (tr.estimate.size() < 2) return out;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double t = truth.stamps[i];
    if (t < tr.estimate.stamps.front() || t > tr.estimate.stamps.back()) continue;
    const Eigen::Isometry3d& T_true = truth.poses[i];
    const Eigen::Isometry3d T_est = m::pose_at(tr.estimate, t);
    const Eigen::Vector3d e = T_est.translation() - T_true.translation();
    const Eigen::AngleAxisd r(T_true.linear().transpose() * T_est.linear());
    const double yaw_err = m::wrap_angle(m::yaw_of(T_est.linear()) - m::yaw_of(T_true.linear()));
    // Speed and yaw rate of the truth, by central differences.
    const std::size_t a = i > 0 ? i - 1 : i, b = i + 1 < truth.size() ? i + 1 : i;
    const double dt = truth.stamps[b] - truth.stamps[a];
    const Eigen::Vector3d dp = truth.poses[b].translation() - truth.poses[a].translation();
    const double dyaw =
        m::wrap_angle(m::yaw_of(truth.poses[b].linear()) - m::yaw_of(truth.poses[a].linear()));
    out.timeseries.push_back({t, dt > 0 ? dp.head<2>().norm() / dt : 0.0,
                              dt > 0 ? dyaw / dt * kDeg : 0.0, e.norm(), yaw_err * kDeg, e.x(),
                              e.y(), e.z(), r.angle() * r.axis().x() * kDeg,
                              r.angle() * r.axis().y() * kDeg, 0.0, 0.0, 0.0, 0.0});
  }
  return out;
}

std::vector<std::string> check_criteria(const std::vector<Criterion>& criteria,
                                        const Json& metrics) {
  std::vector<std::string> failures;
  for (const Criterion& c : criteria) {
    const double v = metric_at(metrics, c.metric);
    std::ostringstream os;
    os.precision(4);
    if (!std::isfinite(v)) {
      os << c.metric << " has no value (nothing measured)";
    } else if (c.max && v > *c.max) {
      os << c.metric << " = " << v << " > max " << *c.max;
    } else if (c.min && v < *c.min) {
      os << c.metric << " = " << v << " < min " << *c.min;
    } else {
      continue;
    }
    failures.push_back(os.str());
  }
  return failures;
}

double rss_growth_mb_per_km(const std::vector<RssSample>& rss, double from_distance_m,
                            bool net_of_record) {
  // Least-squares slope of the resident set against the distance driven.
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const RssSample& q : rss) {
    if (q.distance_m < from_distance_m) continue;
    const double x = q.distance_m / 1000.0;
    const double y = net_of_record ? q.heap_mb - q.record_mb : q.rss_mb;
    n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double den = n * sxx - sx * sx;
  if (n < 3 || !(den > 1e-12 * std::max(1.0, n * sxx)))
    return std::numeric_limits<double>::quiet_NaN();
  return (n * sxy - sx * sy) / den;
}

}  // namespace limo::sim::harness
