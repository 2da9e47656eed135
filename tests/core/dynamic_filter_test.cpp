// The dynamic-point filter on a synthetic stream where the truth is known: a spinning 16-beam
// sensor driving past a ground plane, a wall and a pillar, overtaken by a box (a car) and passing
// a slowly walking column (a marshal), every ray cast analytically here. The detector must find
// the moving points without labels, leave the static ones, and mask their cells; oracle mode
// must follow the labels exactly.
#include "limo/dynamic_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace limo {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPeriod = 0.1;  // s, 10 Hz
constexpr int kColumns = 900;    // 0.4 deg
constexpr int kRings = 16;       // -15 .. +15 deg
constexpr double kHeight = 1.0;  // m, sensor above the ground
constexpr double kSpeed = 10.0;  // m/s, the sensor along +x

struct Box {
  Eigen::Vector3d lo, hi;
};

// Entry range of a ray into an axis-aligned box (slabs), or inf.
double hit_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Box& b) {
  double t0 = 0.0, t1 = kInf;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (o[k] < b.lo[k] || o[k] > b.hi[k]) return kInf;
      continue;
    }
    double a = (b.lo[k] - o[k]) / d[k], c = (b.hi[k] - o[k]) / d[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  return t0 <= t1 && t0 > 0.0 ? t0 : kInf;
}

// The moving objects at time t: a car overtaking at 14 m/s at y = -3, a marshal walking
// across at 1.4 m/s (y from 6 down), 0.4 m wide.
Box car_at(double t) {
  return {{-12.0 + 14.0 * t, -3.9, 0.0}, {-9.0 + 14.0 * t, -2.5, 1.2}};
}
Box marshal_at(double t) {
  const double y = 6.0 - 1.4 * t;
  return {{30.0, y - 0.2, 0.0}, {30.4, y + 0.2, 1.75}};
}
const Box kPillar{{20.0, -6.0, 0.0}, {21.0, -5.0, 3.0}};

struct Ray {
  double range = kInf;
  bool moving = false;
};

Ray cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t) {
  Ray r;
  if (d.z() < 0) r.range = -o.z() / d.z();  // ground z = 0
  if (d.y() > 0) {                          // wall y = 8, 3 m high
    const double s = (8.0 - o.y()) / d.y();
    if (s < r.range && o.z() + s * d.z() <= 3.0) r.range = s;
  }
  r.range = std::min(r.range, hit_box(o, d, kPillar));
  for (const Box& b : {car_at(t), marshal_at(t)}) {
    const double s = hit_box(o, d, b);
    if (s < r.range) r = {s, true};
  }
  if (r.range > 60.0) r = {};
  return r;
}

Eigen::Isometry3d sensor_pose(double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << kSpeed * t, 0.0, kHeight;
  return T;
}

struct Stream {
  std::vector<Point> raw;
  std::vector<Eigen::Vector3d> world;
};

// The returns fired in (t_a, t_b]: one column every kPeriod / kColumns, all rings at once.
Stream scan(double t_a, double t_b) {
  Stream s;
  const double dt = kPeriod / kColumns;
  for (long c = long(std::floor(t_a / dt)) + 1; double(c) * dt <= t_b + 1e-12; ++c) {
    const double t = double(c) * dt;
    const double azimuth = 2.0 * M_PI * double(c % kColumns) / kColumns;
    const Eigen::Isometry3d T = sensor_pose(t);
    for (int ring = 0; ring < kRings; ++ring) {
      const double el = (-15.0 + 2.0 * ring) * M_PI / 180.0;
      const Eigen::Vector3d d_l(std::cos(el) * std::cos(azimuth), std::cos(el) * std::sin(azimuth),
                                std::sin(el));
      const Ray r = cast(T.translation(), T.linear() * d_l, t);
      if (!std::isfinite(r.range) || r.range < 1.0) continue;
      Point p;
      const Eigen::Vector3d q = r.range * d_l;
      p.x = float(q.x());
      p.y = float(q.y());
      p.z = float(q.z());
      p.t = t;
      p.ring = std::uint16_t(ring);
      p.label = r.moving ? kLabelMoving : 0;
      s.raw.push_back(p);
      s.world.push_back(T * q);
    }
  }
  return s;
}

struct Score {
  long moving = 0, moving_found = 0, fixed = 0, fixed_flagged = 0;
  long near = 0, near_flagged = 0;  // static points within 0.6 m of a moving object
};

double distance_to_box(const Eigen::Vector3d& p, const Box& b) {
  return (p.cwiseMax(b.lo).cwiseMin(b.hi) - p).norm();
}

// Drives the filter as Odometry does: every 10 ms slice observed once localized, each slice
// classified one rotation later.
Score run(DynamicFilter& filter, double duration) {
  Score score;
  std::vector<Stream> slices;
  const double dt = 0.01;
  for (int k = 0; double(k + 1) * dt <= duration + 1e-9; ++k) {
    const double t_end = double(k + 1) * dt;
    slices.push_back(scan(double(k) * dt, t_end));
    filter.observe(slices.back().raw, slices.back().world, sensor_pose(t_end), t_end);
    const int due = k - int(std::lround(kPeriod / dt));
    if (due < 0) continue;
    const Stream& s = slices[std::size_t(due)];
    const std::vector<bool> verdict = filter.classify(s.raw, s.world);
    if (double(due) * dt < 1.0) continue;  // score after the first second (history built)
    for (std::size_t i = 0; i < s.raw.size(); ++i) {
      const bool moving = s.raw[i].label == kLabelMoving;
      // The lowest 0.3 m of an object are out of reach of a free-space test above the ground
      // for this sensor (the beam below passes within its margin of the ground).
      if (moving && s.world[i].z() < 0.3) continue;
      // Static points the mask keeps out by design: within 0.6 m (two mask cells) of where a
      // moving object was during the last mask_seconds (the ground under a car's wake).
      bool near = false;
      for (double a = 0.0; a <= filter.params().mask_seconds + 1e-9 && !near; a += 0.02) {
        const double t = s.raw[i].t - a;
        near = std::min(distance_to_box(s.world[i], car_at(t)),
                        distance_to_box(s.world[i], marshal_at(t))) < 0.6;
      }
      if (!moving && near) {
        ++score.near;
        score.near_flagged += verdict[i];
        continue;
      }
      (moving ? score.moving : score.fixed) += 1;
      (moving ? score.moving_found : score.fixed_flagged) += verdict[i];
    }
  }
  return score;
}

DynamicParams detect_params() {
  DynamicParams p;
  p.mode = DynamicParams::Mode::kDetect;
  p.azimuth_bins = kColumns;
  return p;
}

TEST(DynamicFilterTest, FindsTheMovingPointsOfASyntheticStreamWithoutLabels) {
  DynamicFilter filter(detect_params(), kPeriod);
  const Score s = run(filter, 3.0);
  ASSERT_GT(s.moving, 2000);
  ASSERT_GT(s.fixed, 100000);
  const double recall = double(s.moving_found) / double(s.moving);
  const double false_rate = double(s.fixed_flagged) / double(s.fixed);
  RecordProperty("recall", std::to_string(recall));
  EXPECT_GT(recall, 0.9) << s.moving_found << " of " << s.moving;
  EXPECT_LT(false_rate, 0.005) << s.fixed_flagged << " of " << s.fixed << " static points";
  std::printf("near-masked %lu of %lu\n", (unsigned long)filter.counters().near_masked,
              (unsigned long)filter.counters().dynamic);
  std::printf("recall %.4f, static flagged %.5f (%ld of %ld), near objects %ld of %ld\n", recall,
              false_rate, s.fixed_flagged, s.fixed, s.near_flagged, s.near);
  EXPECT_GT(filter.counters().labelled, 0u);
}

TEST(DynamicFilterTest, MasksTheMovingObjectsCellsAndTheMaskExpires) {
  // The seed's mask: the cells of the car's recent points are masked (the Localizer skips points
  // in them), the pillar's never, and a cell is free again mask_seconds after its last mark.
  DynamicFilter filter(detect_params(), kPeriod);
  run(filter, 2.0);
  const double t = 1.85;  // the last classified slice's time is about 1.89
  const Box car = car_at(t);
  const Eigen::Vector3d car_side((car.lo.x() + car.hi.x()) / 2, car.hi.y() + 0.01, 0.8);
  EXPECT_TRUE(filter.masked(car_side, t + 0.05)) << "the car's cells are masked";
  EXPECT_FALSE(filter.masked({20.5, -5.0, 1.0}, t + 0.05)) << "the pillar's are not";
  EXPECT_FALSE(filter.masked(car_side, t + 2.0)) << "the mask expires (mask_seconds)";
  EXPECT_GT(filter.mask_cells(), 0u);
}

TEST(DynamicFilterTest, OracleFollowsTheLabelsExactlyAndOffMapsEverything) {
  DynamicParams oracle = detect_params();
  oracle.mode = DynamicParams::Mode::kOracle;
  DynamicFilter by_label(oracle, kPeriod);
  const Score s = run(by_label, 2.0);
  EXPECT_EQ(s.moving_found, s.moving);
  EXPECT_EQ(s.fixed_flagged, 0);
  DynamicFilter off(DynamicParams{}, kPeriod);
  const Score none = run(off, 2.0);
  EXPECT_EQ(none.moving_found + none.fixed_flagged, 0);
  EXPECT_GT(off.counters().labelled, 0u) << "the labels are still counted";
}

TEST(DynamicFilterTest, BadParametersNameTheField) {
  DynamicParams p;
  p.cell = 0.0;
  try {
    DynamicFilter f(p, kPeriod);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dynamic.cell"), std::string::npos) << e.what();
  }
  p = DynamicParams{};
  p.lag_rotations = 1;
  EXPECT_THROW(DynamicFilter(p, kPeriod), std::invalid_argument);
  p = DynamicParams{};
  p.azimuth_bins = 10;
  EXPECT_THROW(DynamicFilter(p, kPeriod), std::invalid_argument);
}

}  // namespace
}  // namespace limo
