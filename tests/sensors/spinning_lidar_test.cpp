// SpinningLidar: closed-form ranges, in-sweep timing under fast motion, noise statistics,
// determinism however the time axis is cut.
#include "limo/sim/sensors/spinning_lidar.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <numbers>
#include <sstream>

#include "../common/mujoco_test.hpp"

namespace limo::sim::sensors {
namespace {

using test::load_mjcf;

constexpr double kDeg = std::numbers::pi / 180.0;

// A closed box room of half-sizes (6, 8, 3) centred at the origin.
static constexpr char kRoom[] = R"(<mujoco><worldbody>
    <geom name="room" type="box" size="6 8 3"/>
  </worldbody></mujoco>)";
const Eigen::Vector3d kRoomHalf(6, 8, 3);

double range_in_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& h) {
  double t = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i)
    if (d[i] != 0) t = std::min(t, ((d[i] > 0 ? h[i] : -h[i]) - o[i]) / d[i]);
  return t;
}

Eigen::Isometry3d pose(const Eigen::Vector3d& p, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = p;
  return T;
}

// Scans [t0, t1] in steps of dt from a pose function, as the harness does each physics step.
template <class PoseAt>
std::vector<limo::Point> scan_steps(const SpinningLidar& lidar, PoseAt pose_at, double t0,
                                    double t1, double dt, std::vector<PointTag>* tags = nullptr) {
  std::vector<limo::Point> out;
  const int steps = int(std::llround((t1 - t0) / dt));
  for (int k = 0; k < steps; ++k) {
    const double ta = t0 + k * dt, tb = t0 + (k + 1) * dt;
    lidar.scan(pose_at(ta), ta, pose_at(tb), tb, out, tags);
  }
  return out;
}

// Brute-force number of rays of `m` fired in (t0, t1].
std::size_t rays_in(const LidarModel& m, double t0, double t1) {
  std::size_t n = 0;
  const double tc = 1.0 / (m.rotation_rate * m.columns);
  for (std::int64_t g = std::int64_t(std::floor(t0 / tc)) - 2; g * tc <= t1 + tc; ++g)
    for (std::size_t b = 0; b < m.beams(); ++b) {
      const double t =
          m.phase + double(g) / (m.rotation_rate * m.columns) + m.beam_firing_offset(b);
      if (t > t0 && t <= t1) ++n;
    }
  return n;
}

class StaticInRoom : public testing::TestWithParam<const char*> {};

TEST_P(StaticInRoom, RangesAreTheBoxRangesAndEveryRayReturns) {
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  LidarModel m = lidar_model(GetParam());
  m.range_noise_sigma = 0;
  m.min_range = 0.1;
  SpinningLidar lidar(scene, m);
  const Eigen::Vector3d o(0.7, -1.1, 0.4);
  const Eigen::Isometry3d T = pose(o, 0.3);
  std::vector<PointTag> tags;
  auto pts = scan_steps(
      lidar, [&](double) { return T; }, -0.0004, 0.1006, 0.001, &tags);
  ASSERT_EQ(pts.size(), rays_in(m, -0.0004, 0.1006));
  ASSERT_EQ(tags.size(), pts.size());
  double max_err = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p = pts[i].xyz();
    const Eigen::Vector3d d_w = T.linear() * p.normalized();
    max_err = std::max(max_err, std::abs(p.norm() - range_in_box(o, d_w, kRoomHalf)));
    if (i > 0) {
      ASSERT_GE(pts[i].t, pts[i - 1].t) << "points not in time order at " << i;
    }
    // The ray's elevation is its ring's vertical angle, its time its column's plus the offset.
    ASSERT_NEAR(std::asin(p.z() / p.norm()), m.vertical_angle[pts[i].ring], 1e-5);
    ASSERT_NEAR(pts[i].t,
                lidar.column_time(tags[i].sweep * m.columns + tags[i].column) +
                    m.beam_firing_offset(pts[i].ring),
                1e-12);
    ASSERT_EQ(lidar.sweep_index(pts[i].t), tags[i].sweep);
  }
  EXPECT_LT(max_err, 1e-4);
  std::cout << GetParam() << ": " << pts.size() << " points, max range error " << max_err << " m\n";
}

INSTANTIATE_TEST_SUITE_P(Models, StaticInRoom,
                         testing::Values("VLP-16", "HDL-32E", "HDL-64E", "OS1-128"),
                         [](const auto& info) {
                           std::string s = info.param;
                           for (char& c : s)
                             if (c == '-') c = '_';
                           return s;
                         });

// ---- In-sweep timing: a sensor driving past a wall while yawing fast. ----

struct Motion {
  const char* name;
  double speed;     // m/s along world x
  double yaw_rate;  // rad/s
};

class PastAWall : public testing::TestWithParam<Motion> {};

// Two walls: a side wall with face y = 5 and a front wall with face x = 40.
static constexpr char kWalls[] = R"(<mujoco><worldbody>
    <geom name="side_wall" type="box" size="150 0.25 30" pos="0 5.25 0"/>
    <geom name="front_wall" type="box" size="0.25 77.5 30" pos="40.25 -72.5 0"/>
  </worldbody></mujoco>)";

// m, distance of a world point from the plane of the wall it was measured on.
double off_wall(const Eigen::Vector3d& p_world, const std::string& wall) {
  return wall == "side_wall" ? std::abs(p_world.y() - 5.0) : std::abs(p_world.x() - 40.0);
}

TEST_P(PastAWall, PointsLieOnTheWallOnlyWithThePerRayPose) {
  const Motion mo = GetParam();
  auto model = load_mjcf(kWalls);
  EmbreeScene scene(model.get());
  LidarModel m = lidar_model("VLP-16");
  m.range_noise_sigma = 0;
  SpinningLidar lidar(scene, m);
  auto truth = [&](double t) { return pose({mo.speed * t, 0, 1}, mo.yaw_rate * t); };
  std::vector<PointTag> tags;
  const auto pts = scan_steps(lidar, truth, 0.0, 0.1, 0.001, &tags);
  ASSERT_GT(pts.size(), 5000u);
  const Eigen::Isometry3d T_start = truth(0.0);
  double max_err_true = 0, max_err_start = 0, sum2_start = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const std::string& wall = scene.surfaces()[tags[i].surface].name;
    max_err_true = std::max(max_err_true, off_wall(truth(pts[i].t) * pts[i].xyz(), wall));
    const double e = off_wall(T_start * pts[i].xyz(), wall);
    max_err_start = std::max(max_err_start, e);
    sum2_start += e * e;
  }
  const double rms_start = std::sqrt(sum2_start / pts.size());
  std::cout << mo.name << ": " << pts.size() << " wall points; off-wall max with per-ray pose "
            << max_err_true << " m; with sweep-start pose max " << max_err_start << " m, rms "
            << rms_start << " m\n";
  RecordProperty("max_err_per_ray_pose_m", std::to_string(max_err_true));
  RecordProperty("max_err_sweep_start_pose_m", std::to_string(max_err_start));
  EXPECT_LT(max_err_true, 1e-4);
  if (mo.speed > 0 || mo.yaw_rate > 0) {
    EXPECT_GT(max_err_start, 0.5);  // the distortion is real
  } else {
    EXPECT_LT(max_err_start, 1e-4);
  }
}

INSTANTIATE_TEST_SUITE_P(Motions, PastAWall,
                         testing::Values(Motion{"static", 0, 0}, Motion{"drive_20mps", 20, 0},
                                         Motion{"yaw_500dps", 0, 500 * kDeg},
                                         Motion{"drive_20mps_yaw_500dps", 20, 500 * kDeg}),
                         [](const auto& info) { return std::string(info.param.name); });

// ---- Noise, dropout, determinism. ----

LidarModel noisy_vlp16() {
  LidarModel m = lidar_model("VLP-16");
  m.range_noise_sigma = 0.03;
  m.dropout_probability = 0.2;
  m.min_range = 0.1;
  return m;
}

bool same_bytes(const std::vector<limo::Point>& a, const std::vector<limo::Point>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].x != b[i].x || a[i].y != b[i].y || a[i].z != b[i].z ||
        a[i].intensity != b[i].intensity || a[i].t != b[i].t || a[i].ring != b[i].ring)
      return false;
  return true;
}

TEST(SpinningLidar, RangeNoiseAndDropoutHaveTheirStatistics) {
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  const LidarModel m = noisy_vlp16();
  SpinningLidar lidar(scene, m);
  const Eigen::Vector3d o(0.7, -1.1, 0.4);
  const Eigen::Isometry3d T = pose(o, 0);
  const auto pts = scan_steps(
      lidar, [&](double) { return T; }, 0.0, 0.5, 0.001);
  const std::size_t rays = rays_in(m, 0.0, 0.5);
  const double kept = double(pts.size()) / rays;
  double sum = 0, sum2 = 0;
  for (const auto& p : pts) {
    const Eigen::Vector3d v = p.xyz();
    const double e = v.norm() - range_in_box(o, v.normalized(), kRoomHalf);
    sum += e;
    sum2 += e * e;
  }
  const double mean = sum / pts.size(), sd = std::sqrt(sum2 / pts.size() - mean * mean);
  std::cout << "kept " << kept << " of rays (expect 0.8), noise mean " << mean << " sd " << sd
            << "\n";
  EXPECT_NEAR(kept, 0.8, 0.005);
  EXPECT_NEAR(sd, 0.03, 0.03 * 0.05);
  EXPECT_NEAR(mean, 0.0, 0.001);
}

TEST(SpinningLidar, RangeDependentDropoutGrowsToMaxRange) {
  // Ground plane seen from 2 m: the range of ring r is fixed, so its return rate is known.
  auto model =
      load_mjcf(R"(<mujoco><worldbody><geom type="plane" size="0 0 1"/></worldbody></mujoco>)");
  EmbreeScene scene(model.get());
  LidarModel m = lidar_model("HDL-64E");
  m.range_noise_sigma = 0;
  m.max_range = 60;
  m.dropout_range_start = 10;
  SpinningLidar lidar(scene, m);
  const auto pts = scan_steps(
      lidar,
      [](double) {
        return pose({0, 0, 2}, 0);
      },
      0.0, 0.5, 0.001);
  std::vector<int> count(m.beams(), 0);
  for (const auto& p : pts) ++count[p.ring];
  const double rays_per_ring = 0.5 * m.rotation_rate * m.columns;
  int checked = 0;
  for (std::size_t r = 0; r < m.beams(); ++r) {
    if (m.vertical_angle[r] >= 0) continue;
    const double range = 2.0 / std::sin(-m.vertical_angle[r]);
    double expected = range > m.max_range ? 0.0 : 1.0;
    if (range > m.dropout_range_start && range <= m.max_range)
      expected = 1.0 - (range - m.dropout_range_start) / (m.max_range - m.dropout_range_start);
    EXPECT_NEAR(count[r] / rays_per_ring, expected, 0.02) << "ring " << r << " range " << range;
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(SpinningLidar, SameOutputHoweverTheTimeAxisIsCut) {
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  SpinningLidar lidar(scene, noisy_vlp16());
  auto truth = [](double t) { return pose({3 * t, 0.2 * t, 0.1}, 2.0 * t); };
  const auto steps_1ms = scan_steps(lidar, truth, 0.0, 0.2, 0.001);
  std::vector<limo::Point> one_call;  // 0.2 s in one call: the parallel (TBB) path
  lidar.scan(truth(0.0), 0.0, truth(0.2), 0.2, one_call);
  // Uneven cuts, including cuts inside a firing sequence.
  std::vector<limo::Point> uneven;
  double t = 0.0;
  for (int k = 0; t < 0.2; ++k) {
    const double tb = std::min(0.2, t + 1e-6 * (1 + (k * 7919) % 3000));
    lidar.scan(truth(t), t, truth(tb), tb, uneven);
    t = tb;
  }
  ASSERT_GT(steps_1ms.size(), 20000u);
  // Noise and dropout are identical; points differ only through the pose interpolation, which
  // for this motion (constant velocity and yaw rate) is exact: compare in the world frame.
  ASSERT_EQ(steps_1ms.size(), uneven.size());
  for (std::size_t i = 0; i < uneven.size(); ++i) {
    ASSERT_EQ(steps_1ms[i].t, uneven[i].t);
    ASSERT_EQ(steps_1ms[i].ring, uneven[i].ring);
    ASSERT_LT((steps_1ms[i].xyz() - uneven[i].xyz()).norm(), 1e-4);
  }
  // A static pose removes the interpolation: then all three must be the same bytes.
  auto still = [](double) { return pose({0.5, 0.5, 0}, 0.1); };
  const auto a = scan_steps(lidar, still, 0.0, 0.2, 0.001);
  std::vector<limo::Point> b;
  lidar.scan(still(0), 0.0, still(0), 0.2, b);
  EXPECT_TRUE(same_bytes(a, b));
  EXPECT_EQ(one_call.size(), steps_1ms.size());
}

TEST(SpinningLidar, SeedSelectsTheNoise) {
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  auto run = [&](std::uint64_t seed) {
    SpinningLidarConfig c;
    c.seed = seed;
    SpinningLidar lidar(scene, noisy_vlp16(), c);
    return scan_steps(
        lidar,
        [](double) {
          return pose({0, 0, 0}, 0);
        },
        0.0, 0.05, 0.001);
  };
  EXPECT_TRUE(same_bytes(run(5), run(5)));
  EXPECT_FALSE(same_bytes(run(5), run(6)));
}

TEST(SpinningLidar, RejectsTimeGoingBackwards) {
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  SpinningLidar lidar(scene, lidar_model("VLP-16"));
  std::vector<limo::Point> out;
  const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  EXPECT_THROW(lidar.scan(T, 1.0, T, 0.5, out), std::invalid_argument);
  EXPECT_THROW(lidar.scan(T, 0.0, T, std::nan(""), out), std::invalid_argument);
  LidarModel bad = lidar_model("VLP-16");
  bad.columns = 0;
  EXPECT_THROW(SpinningLidar(scene, bad), std::invalid_argument);
}

TEST(SpinningLidar, InterpolatePoseIsExactForConstantTwist) {
  const Eigen::Isometry3d a = pose({1, 2, 3}, 0.1), b = pose({2, 4, 3}, 0.6);
  const Eigen::Isometry3d mid = interpolate_pose(a, 10.0, b, 11.0, 10.25);
  EXPECT_LT((mid.translation() - Eigen::Vector3d(1.25, 2.5, 3)).norm(), 1e-12);
  EXPECT_LT((mid.linear() - pose({0, 0, 0}, 0.225).linear()).norm(), 1e-12);
}

// The per-ray poses of a scan call (small rotations, the series branch) and of long calls (the
// sine branch) against Eigen's slerp, on a rotation about a tilted axis.
TEST(SpinningLidar, InterpolatePoseIsEigensSlerp) {
  const Eigen::Quaterniond q_a(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  for (const double angle : {0.0, 1e-9, 1e-4, 0.01, 0.0199, 0.0201, 0.3, 3.0}) {
    const Eigen::Quaterniond q_b = q_a * Eigen::Quaterniond(Eigen::AngleAxisd(
                                             angle, Eigen::Vector3d(-2, 1, 0.5).normalized()));
    Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = Eigen::Isometry3d::Identity();
    a.linear() = q_a.toRotationMatrix();
    b.linear() = q_b.toRotationMatrix();
    for (const double s : {0.0, 0.1, 0.5, 0.93, 1.0}) {
      const Eigen::Isometry3d T = interpolate_pose(a, 2.0, b, 3.0, 2.0 + s);
      EXPECT_LT((T.linear() - q_a.slerp(s, q_b).toRotationMatrix()).norm(), 2e-15)
          << "angle " << angle << " s " << s;
    }
  }
}

}  // namespace
}  // namespace limo::sim::sensors

namespace limo::sim::sensors {
namespace {

// Cone stripes: a 325 mm box-shaped "cone" 2 m ahead, scanned by a dense fan of beams.
TEST(SpinningLidar, ConeStripesChangeTheIntensity) {
  auto model = load_mjcf(R"(<mujoco><asset>
      <mesh name="block" vertex="-0.1 -0.1 0  0.1 -0.1 0  -0.1 0.1 0  0.1 0.1 0
                                 -0.1 -0.1 0.325  0.1 -0.1 0.325  -0.1 0.1 0.325  0.1 0.1 0.325"/>
    </asset><worldbody>
      <geom name="cone_blue_1" type="mesh" mesh="block" pos="2.1 0 0"/>
      <geom name="cone_yellow_1" type="mesh" mesh="block" pos="-2.1 0 0"/>
    </worldbody></mujoco>)");
  EmbreeScene scene(model.get());
  ASSERT_NEAR(scene.surfaces()[0].z_min, 0.0, 1e-6);
  ASSERT_NEAR(scene.surfaces()[0].z_max, 0.325, 1e-6);
  LidarModel m;
  m.name = "fan";
  for (int b = 0; b < 49; ++b) m.vertical_angle.push_back((-6.0 + 0.25 * b) * kDeg);
  m.columns = 3600;
  SpinningLidar lidar(scene, m);
  std::vector<limo::Point> pts;
  std::vector<PointTag> tags;
  const Eigen::Isometry3d T = pose({0, 0, 0.16}, 0);
  lidar.scan(T, 0.0, T, 0.1, pts, &tags);
  // Per cone: intensity / (|cos incidence| at the face x = +-2) in and out of the middle band.
  int in_band[2] = {0, 0}, out_band[2] = {0, 0};
  double ratio_in[2] = {0, 0}, ratio_out[2] = {0, 0};
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d p = pts[i].xyz();
    if (std::abs(std::abs(p.x()) - 2.0) > 1e-3) continue;  // front faces only
    const int cone = int(tags[i].surface);
    const double h = (p.z() + 0.16) / 0.325;
    const double cos_inc = std::abs(p.x()) / p.norm();
    const double refl = pts[i].intensity / (255.0 * cos_inc);
    if (h > 0.42 && h < 0.63) {
      ratio_in[cone] += refl;
      ++in_band[cone];
    } else if (h < 0.38 || h > 0.67) {
      ratio_out[cone] += refl;
      ++out_band[cone];
    }
  }
  ASSERT_GT(in_band[0], 10);
  ASSERT_GT(out_band[0], 10);
  ASSERT_GT(in_band[1], 10);
  ASSERT_GT(out_band[1], 10);
  EXPECT_NEAR(ratio_in[0] / in_band[0], 1.0, 1e-3);    // blue cone: white retro-reflective band
  EXPECT_NEAR(ratio_out[0] / out_band[0], 0.3, 1e-3);  // blue body
  EXPECT_NEAR(ratio_in[1] / in_band[1], 0.05, 1e-3);   // yellow cone: black band
  EXPECT_NEAR(ratio_out[1] / out_band[1], 0.7, 1e-3);  // yellow body
}

}  // namespace
}  // namespace limo::sim::sensors

// ---- Realistic effects (LidarEffects) against analytic geometry. ----
namespace limo::sim::sensors {
namespace {

// One horizontal beam at elevation 0, counter-clockwise, `columns` per revolution.
LidarModel single_beam(int columns, double div_h, double div_v) {
  LidarModel m;
  m.name = "one-beam";
  m.vertical_angle = {0.0};
  m.columns = columns;
  m.min_range = 0.1;
  m.max_range = 200.0;
  m.beam_divergence_horizontal = div_h;
  m.beam_divergence_vertical = div_v;
  return m;
}

SpinningLidarConfig with_footprint(int rays) {
  SpinningLidarConfig c;
  c.effects.footprint_rays = rays;
  return c;
}

TEST(LidarEffects, FootprintIsRangeTimesDivergenceStretchedByOneOverCosIncidence) {
  // The footprint rays of a beam meet a plane at range R: for a uniform elliptical spot of full
  // angles (a, b) the rms extent is R a / 4 along the scan and R b / 4 across (E[x^2] = 1/4 of
  // the unit disc), the along-scan one divided by cos(i) on a plane turned by i about z.
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  const double a = 3e-3, b = 1.5e-3, R = 20.0;
  for (int rays : {7, 19, 37}) {
    SpinningLidar lidar(scene, single_beam(360, a, b), with_footprint(rays));
    for (double inc_deg : {0.0, 45.0, 70.0}) {
      const double inc = inc_deg * kDeg;
      // Plane through (R, 0, 0) with normal (cos i, sin i, 0); the beam along +x.
      const Eigen::Vector3d n(std::cos(inc), std::sin(inc), 0), p0(R, 0, 0);
      double s2_along = 0, s2_across = 0;
      const auto dirs = lidar.footprint_directions(Eigen::Vector3d::UnitX());
      ASSERT_EQ(dirs.size(), std::size_t(rays));
      const Eigen::Vector3d along = Eigen::Vector3d::UnitZ().cross(n).normalized();
      for (const Eigen::Vector3d& d : dirs) {
        const Eigen::Vector3d q = d * (p0.dot(n) / d.dot(n));  // ray-plane intersection
        s2_along += std::pow((q - p0).dot(along), 2) / rays;
        s2_across += q.z() * q.z() / rays;
      }
      const double tol = rays == 7 ? 0.03 : 0.02;
      EXPECT_NEAR(std::sqrt(s2_along) / (R * a / 4 / std::cos(inc)), 1.0, tol + 0.02 * inc_deg / 70)
          << rays << " rays, incidence " << inc_deg;
      EXPECT_NEAR(std::sqrt(s2_across) / (R * b / 4), 1.0, tol) << rays << " rays";
    }
  }
}

// A near wall (x = 10 m, y < 0) with its edge at y = 0 in front of a far wall (x = 10 + gap).
std::string step_edge(double gap) {
  std::ostringstream x;
  x << "<mujoco><worldbody>"
    << "<geom name=\"near\" type=\"box\" size=\"0.05 2 2\" pos=\"10.05 -2 0\"/>"
    << "<geom name=\"far\" type=\"box\" size=\"0.05 4 2\" pos=\"" << 10.05 + gap << " 0 0\"/>"
    << "</worldbody></mujoco>";
  return x.str();
}

// Share of the unit disc beyond the chord at signed offset x (x >= 1: none, x <= -1: all).
double disc_share_beyond(double x) {
  if (x >= 1) return 0.0;
  if (x <= -1) return 1.0;
  return (std::acos(x) - x * std::sqrt(1 - x * x)) / std::numbers::pi;
}

struct EdgeScan {
  std::vector<double> azimuth, range;
  std::vector<bool> mixed;
};

EdgeScan scan_edge(double gap, int rays, double div) {
  auto model = load_mjcf(step_edge(gap));
  EmbreeScene scene(model.get());
  SpinningLidar lidar(scene, single_beam(200000, div, div), with_footprint(rays));
  std::vector<limo::Point> pts;
  std::vector<PointTag> tags;
  const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Azimuths within +-4 mrad of the edge (y = 0 at x = 10): columns around 0 and the wrap.
  const double tc = 1.0 / (10.0 * 200000);
  lidar.scan(T, -140 * tc, T, 140 * tc, pts, &tags);
  EdgeScan e;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    e.azimuth.push_back(std::atan2(pts[i].y, pts[i].x));
    e.range.push_back(pts[i].xyz().norm());
    e.mixed.push_back(tags[i].mixed);
  }
  return e;
}

TEST(LidarEffects, MixedPixelsAtAStepEdgeFollowTheFootprintOverlap) {
  // Gap 0.5 m < the 1 m echo separation: one merged echo whose range is the power-weighted mean,
  // power share of the near wall w = f P_n / (f P_n + (1 - f) P_f), P = refl cos(i) / r^2, f the
  // share of the footprint disc on the near wall (the chord at the edge's offset).
  const double gap = 0.5, div = 3e-3, half = div / 2;
  const EdgeScan e = scan_edge(gap, 37, div);
  ASSERT_GT(e.range.size(), 200u);
  int mixed = 0, checked = 0;
  double max_err = 0;
  for (std::size_t i = 0; i < e.range.size(); ++i) {
    // Edge seen at azimuth 0: near wall for negative azimuth (y < 0).
    const double f = disc_share_beyond(e.azimuth[i] / half);
    const double rn = 10.0 / std::cos(e.azimuth[i]), rf = (10.0 + gap) / std::cos(e.azimuth[i]);
    const double pn = f / (rn * rn), pf = (1 - f) / (rf * rf);  // same reflectivity and incidence
    const double expected = (pn * rn + pf * rf) / (pn + pf);
    max_err = std::max(max_err, std::abs(e.range[i] - expected));
    ASSERT_GE(e.range[i], rn - 1e-3);
    ASSERT_LE(e.range[i], rf + 1e-3);
    if (e.range[i] > rn + 0.01 && e.range[i] < rf - 0.01) {
      ++mixed;
      EXPECT_TRUE(e.mixed[i]) << "a return between the walls must be tagged mixed";
    }
    ++checked;
  }
  // Discrete rays (37) approximate the disc: within 6 % of the 0.5 m step.
  EXPECT_LT(max_err, 0.06 * gap);
  // Share of returns in between: the footprint's width over the column step (+- the rings).
  const double step = 2 * std::numbers::pi / 200000, expected_mixed = div / step;
  std::cout << "step edge: " << mixed << " of " << checked << " returns mixed (continuous disc "
            << expected_mixed << "), max range error " << max_err << " m\n";
  EXPECT_GT(mixed, 0.7 * expected_mixed);
  EXPECT_LT(mixed, 1.05 * expected_mixed);
}

TEST(LidarEffects, SeparateEchoesGiveTheStrongerWallNeverARangeBetween) {
  // Gap 3 m > the echo separation: two echoes; the stronger is returned, so no range lies in
  // between; the switch happens where f / rn^2 = (1 - f) / rf^2.
  const double gap = 3.0, div = 3e-3, half = div / 2;
  const EdgeScan e = scan_edge(gap, 37, div);
  for (std::size_t i = 0; i < e.range.size(); ++i) {
    const double rn = 10.0 / std::cos(e.azimuth[i]), rf = (10.0 + gap) / std::cos(e.azimuth[i]);
    const bool near = std::abs(e.range[i] - rn) < 1e-3, far = std::abs(e.range[i] - rf) < 1e-3;
    ASSERT_TRUE(near || far) << "range " << e.range[i] << " between the walls";
    const double f = disc_share_beyond(e.azimuth[i] / half);
    const double margin = 0.35;  // 37 discrete rays: the share is known to ~ +-0.05 near the switch
    if (f / (rn * rn) > (1 + margin) * (1 - f) / (rf * rf)) {
      EXPECT_TRUE(near) << "azimuth " << e.azimuth[i];
    } else if (f / (rn * rn) < (1 - margin) * (1 - f) / (rf * rf)) {
      EXPECT_TRUE(far) << "azimuth " << e.azimuth[i];
    }
  }
}

TEST(LidarEffects, IntensityIsLambertianCosIncidenceAndFallsAsOneOverRangeSquared) {
  // A wall of reflectivity 0.4 (an unnamed box): intensity = 255 * 0.4 * cos(i) * min(1, (10/r)^2)
  // with the whole footprint on it, at incidence i (the wall turned about z) and range r.
  for (double inc_deg : {0.0, 30.0, 60.0, 75.0}) {
    for (double range : {5.0, 20.0, 40.0}) {
      const double inc = inc_deg * kDeg;
      std::ostringstream x;
      x << "<mujoco><worldbody><geom type=\"box\" size=\"0.05 8 4\" pos=\""
        << range + 0.05 * std::cos(inc) << ' ' << 0.05 * std::sin(inc) << " 0\" euler=\"0 0 " << inc
        << "\"/></worldbody></mujoco>";
      auto model = load_mjcf("<mujoco><compiler angle=\"radian\"/>" + x.str().substr(8));
      EmbreeScene scene(model.get());
      SpinningLidar lidar(scene, single_beam(3600, 3e-3, 1.5e-3), with_footprint(19));
      std::vector<limo::Point> pts;
      const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      const double tc = 1.0 / (10.0 * 3600);
      lidar.scan(T, -0.5 * tc, T, 0.5 * tc, pts);  // the column at azimuth 0 only
      ASSERT_EQ(pts.size(), 1u) << inc_deg << " deg, " << range << " m";
      EXPECT_NEAR(pts[0].xyz().norm(), range, 2e-3);
      const double expected = 255 * 0.4 * std::cos(inc) * std::min(1.0, std::pow(10.0 / range, 2));
      EXPECT_NEAR(pts[0].intensity / expected, 1.0, 0.01) << inc_deg << " deg, " << range << " m";
    }
  }
}

TEST(LidarEffects, DetectionThresholdIsTheDatasheetRangeAtItsReflectivity) {
  // OS1: 40 m at 10 %. Received power refl * cos(i) / r^2 against 0.1 / 40^2: a 0.4 wall head-on
  // is seen to 80 m; at 40 m it is seen while cos(i) >= 0.25 (i <= 75.5 deg).
  LidarModel os1 = lidar_model("OS1-64");
  ASSERT_EQ(os1.detection_range, 40.0);
  ASSERT_EQ(os1.detection_reflectivity, 0.10);
  auto seen = [&](double range, double inc_deg) {
    const double inc = inc_deg * kDeg;
    std::ostringstream x;
    x << "<mujoco><compiler angle=\"radian\"/><worldbody><geom type=\"box\" size=\"0.05 40 40\" "
         "pos=\""
      << range + 0.05 * std::cos(inc) << ' ' << 0.05 * std::sin(inc) << " 0\" euler=\"0 0 " << inc
      << "\"/></worldbody></mujoco>";
    auto model = load_mjcf(x.str());
    EmbreeScene scene(model.get());
    LidarModel m = single_beam(3600, os1.beam_divergence_horizontal, os1.beam_divergence_vertical);
    m.detection_range = os1.detection_range;
    m.detection_reflectivity = os1.detection_reflectivity;
    SpinningLidarConfig c = with_footprint(7);
    c.effects.detection_threshold = true;
    SpinningLidar lidar(scene, m, c);
    std::vector<limo::Point> pts;
    const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const double tc = 1.0 / (10.0 * 3600);
    lidar.scan(T, -0.5 * tc, T, 0.5 * tc, pts);
    return !pts.empty();
  };
  EXPECT_TRUE(seen(79.0, 0));
  EXPECT_FALSE(seen(81.0, 0));
  EXPECT_TRUE(seen(40.0, 74.0));
  EXPECT_FALSE(seen(40.0, 77.0));
}

TEST(LidarEffects, FootprintRangeNoiseIsThePulseWidenedByTheFootprintSpread) {
  // On a plane tilted by i the footprint's ranges spread by s = r (a/2) tan(i) / 2 (rms of x over
  // a uniform disc: half its radius). The echo is the pulse convolved with that spread, of width
  // sqrt(w^2 + s^2) with w = echo_separation / 2.3548 (the pulse's FWHM in range), and the jitter
  // grows with the width: sigma = sigma0 sqrt(1 + s^2 / w^2). The same normal draws feed both
  // sensors, so noisy - clean = (sigma - sigma0) z: its sd is sigma0 (sqrt(1 + s^2 / w^2) - 1).
  const double R = 20.0, a = 0.05, sigma0 = 0.02, sep = 1.0;  // a wide 50 mrad beam
  for (double inc_deg : {0.0, 60.0}) {
    const double inc = inc_deg * kDeg;
    std::ostringstream x;
    x << "<mujoco><compiler angle=\"radian\"/><worldbody><geom type=\"box\" size=\"0.05 60 40\" "
         "pos=\""
      << R << " 0 0\" euler=\"0 0 " << inc << "\"/></worldbody></mujoco>";
    auto model = load_mjcf(x.str());
    EmbreeScene scene(model.get());
    LidarModel m = single_beam(36000, a, 0.0);
    m.range_noise_sigma = sigma0;
    m.echo_separation = sep;
    SpinningLidarConfig c = with_footprint(37);
    c.effects.footprint_range_noise = true;
    SpinningLidar lidar(scene, m, c);
    SpinningLidar exact(scene, m, with_footprint(37));
    std::vector<limo::Point> noisy, clean;
    const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const double tc = 1.0 / (10.0 * 36000);
    for (int rev = 0; rev < 40; ++rev) {
      const double t0 = rev * 0.1 - 5 * tc, t1 = rev * 0.1 + 5 * tc;  // 10 columns around az 0
      lidar.scan(T, t0, T, t1, noisy);
      exact.scan(T, t0, T, t1, clean);
    }
    ASSERT_EQ(noisy.size(), clean.size());
    ASSERT_GT(noisy.size(), 300u);
    double s2 = 0;
    for (std::size_t i = 0; i < noisy.size(); ++i)
      s2 += std::pow(noisy[i].xyz().norm() - clean[i].xyz().norm(), 2);
    const double sd = std::sqrt(s2 / noisy.size());
    const double spread = R * (a / 2) * std::tan(inc) / 2, w = sep / 2.3548;
    const double expected = sigma0 * (std::sqrt(1 + spread * spread / (w * w)) - 1);
    std::cout << "incidence " << inc_deg << " deg: footprint spread " << spread
              << " m, extra range noise " << sd << " m, expected " << expected << " m\n";
    if (inc_deg == 0)
      EXPECT_LT(sd, 1e-6);
    else
      EXPECT_NEAR(sd / expected, 1.0, 0.15);
  }
  // Without the pulse's width the effect is undefined: the sensor says so.
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  LidarModel m = single_beam(360, a, 0.0);
  m.echo_separation = 0;
  SpinningLidarConfig c = with_footprint(7);
  c.effects.footprint_range_noise = true;
  EXPECT_THROW(SpinningLidar(scene, m, c), std::invalid_argument);
}

TEST(LidarEffects, SpinPhaseJitterMovesTheAzimuthsWithItsSigma) {
  // Knots N(0, s^2) per revolution, linear in between: Var = s^2 ((1-u)^2 + u^2), mean 2/3 s^2.
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  LidarModel m = single_beam(360, 0, 0);
  SpinningLidarConfig c;
  c.effects.spin_phase_jitter = 0.01;
  SpinningLidar lidar(scene, m, c);
  SpinningLidar ideal(scene, m);
  std::vector<limo::Point> a, b;
  const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  lidar.scan(T, 0.0, T, 20.0, a);
  ideal.scan(T, 0.0, T, 20.0, b);
  ASSERT_EQ(a.size(), b.size());
  double s2 = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    double d = std::atan2(a[i].y, a[i].x) - std::atan2(b[i].y, b[i].x);
    d = std::remainder(d, 2 * std::numbers::pi);
    s2 += d * d;
  }
  // 200 revolutions: the variance estimate has ~7 % error (knots shared by neighbours).
  EXPECT_NEAR(std::sqrt(s2 / a.size()) / (0.01 * std::sqrt(2.0 / 3.0)), 1.0, 0.15);
  // Points stay on the room's walls (the encoder reports the true angle).
  for (const limo::Point& p : a) {
    const Eigen::Vector3d v = p.xyz();
    ASSERT_NEAR(v.norm(), range_in_box(Eigen::Vector3d::Zero(), v.normalized(), kRoomHalf), 1e-3);
  }
}

TEST(LidarEffects, DeterministicHoweverTheTimeAxisIsCutAndThreaded) {
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  SpinningLidarConfig c;
  c.effects.footprint_rays = 7;
  c.effects.detection_threshold = true;
  c.effects.footprint_range_noise = true;
  c.effects.spin_phase_jitter = 0.002;
  LidarModel m = lidar_model("OS1-64");
  m.min_range = 0.1;
  SpinningLidar lidar(scene, m, c);
  auto still = [](double) { return pose({0.5, 0.5, 0}, 0.1); };
  const auto steps = scan_steps(lidar, still, 0.0, 0.2, 0.001);
  std::vector<limo::Point> one_call;  // the parallel (TBB) path
  lidar.scan(still(0), 0.0, still(0), 0.2, one_call);
  std::vector<limo::Point> uneven;
  double t = 0.0;
  for (int k = 0; t < 0.2; ++k) {
    const double tb = std::min(0.2, t + 1e-6 * (1 + (k * 7919) % 3000));
    lidar.scan(still(t), t, still(tb), tb, uneven);
    t = tb;
  }
  ASSERT_GT(steps.size(), 10000u);
  EXPECT_TRUE(same_bytes(steps, one_call));
  EXPECT_TRUE(same_bytes(steps, uneven));
}

TEST(LidarEffects, BadSettingsNameTheirField) {
  auto model = load_mjcf(kRoom);
  EmbreeScene scene(model.get());
  SpinningLidarConfig c;
  c.effects.footprint_rays = 5;
  try {
    SpinningLidar lidar(scene, lidar_model("VLP-16"), c);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("footprint_rays"), std::string::npos) << e.what();
  }
  LidarModel m = lidar_model("VLP-16");
  m.detection_range = 50;  // without its reflectivity
  EXPECT_THROW(m.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace limo::sim::sensors

// ---- The adaptive footprint against the full one, on the world's cone track. ----
#include <map>
#include <tuple>

#include "limo/sim/world/track_layouts.hpp"
#include "limo/sim/world/world.hpp"

namespace limo::sim::sensors {
namespace {

struct PixelReturn {
  double range;
  bool mixed;
};
using PixelKey = std::tuple<std::int64_t, std::uint32_t, std::uint16_t>;  // sweep, column, ring

std::map<PixelKey, PixelReturn> scan_cones(const EmbreeScene& scene, const LidarModel& m,
                                           bool adaptive, std::uint64_t* rays) {
  SpinningLidarConfig c;
  c.effects.footprint_rays = 7;
  c.effects.footprint_range_noise = true;
  c.effects.footprint_adaptive = adaptive;
  SpinningLidar lidar(scene, m, c);
  // Driving the acceleration straight at 15 m/s, 0.6 m over the ground, yawing at 30 deg/s.
  auto at = [](double t) { return pose({5.0 + 15.0 * t, 0.2, 0.6}, 0.5 * t); };
  std::vector<PointTag> tags;
  const std::vector<limo::Point> pts = scan_steps(lidar, at, 0.0, 0.2, 0.001, &tags);
  std::map<PixelKey, PixelReturn> out;
  for (std::size_t i = 0; i < pts.size(); ++i)
    out[{tags[i].sweep, tags[i].column, pts[i].ring}] = {pts[i].xyz().norm(), tags[i].mixed};
  *rays = lidar.rays_cast();
  return out;
}

TEST(LidarEffects, AdaptiveFootprintIsTheFullFootprintOnAConeTrack) {
  // Every pixel whose neighbours tell of no edge gets its footprint from its hit's plane; on the
  // cone track (ground plane, cones as meshes) that is exact up to float rounding, and the
  // pixels that differ are those whose edge no neighbour's central ray saw: bounded here.
  world::WorldOptions opt;
  world::World w(world::make_acceleration(), opt);
  EmbreeSceneConfig config;
  config.include_visual_only = true;
  config.excluded_groups = {world::kGroupCar};
  EmbreeScene scene(w.model(), config);
  for (const char* name : {"VLP-16", "HDL-32E"}) {
    const LidarModel m = lidar_model(name);
    std::uint64_t rays_full = 0, rays_adaptive = 0;
    const auto full = scan_cones(scene, m, false, &rays_full);
    const auto fast = scan_cones(scene, m, true, &rays_adaptive);
    std::size_t only_one = 0, differ = 0, mixed = 0, mixed_missed = 0;
    double max_same = 0;
    for (const auto& [key, r] : full) {
      mixed += r.mixed;
      const auto it = fast.find(key);
      if (it == fast.end()) {
        ++only_one;
        mixed_missed += r.mixed;
        continue;
      }
      const double d = std::abs(it->second.range - r.range);
      if (d > 1e-3)
        ++differ, mixed_missed += r.mixed && !it->second.mixed;
      else
        max_same = std::max(max_same, d);
    }
    for (const auto& [key, r] : fast) only_one += !full.count(key);
    const double share = double(only_one + differ) / double(full.size());
    std::printf(
        "[ measured ] %s: %zu returns, rays %.2f per pixel vs %.2f; %zu only in one, %zu differ "
        "by > 1 mm (%.3f %%), %zu of %zu mixed pixels missed; the rest within %.1e m\n",
        name, full.size(), double(rays_adaptive) / double(rays_full) * 7.0, 7.0, only_one, differ,
        100 * share, mixed_missed, mixed, max_same);
    EXPECT_GT(mixed, 20u);
    EXPECT_LT(share, 2e-3) << name;
    EXPECT_LE(mixed_missed, mixed / 100) << name;
    EXPECT_LT(max_same, 1e-3);
    EXPECT_LT(rays_adaptive, rays_full / 2) << name;
  }
}

}  // namespace
}  // namespace limo::sim::sensors
