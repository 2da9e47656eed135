// Cone map against analytic geometry: surface points of the known cone shape (a frustum on a
// plate) around known axes, whole or seen from one side, on a sloped ground with a wall and a
// kerb beside them; the stripes' intensities as the FS rules colour the cones.
#include "limo/cone_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using limo::ConeColour;
using limo::ConeMapParams;
using limo::ConeShape;
using limo::FusedMap;
using limo::MappedCone;

constexpr double kPi = 3.14159265358979323846;

/// The ground of the synthetic scenes: a gentle slope (2 % in x).
double ground_at(double x, double /*y*/) {
  return 0.3 + 0.02 * x;
}

/// Surface points of `shape` around axis c, every 1 cm of height and `step_deg` of azimuth
/// over [a0, a1] (deg), with Gaussian radial noise; intensity `body`, `stripe` over 40-65 % of
/// the height.
void add_cone(std::vector<FusedMap::Point>& out, const ConeShape& shape, Eigen::Vector2d c,
              double a0, double a1, float body, float stripe, double noise = 0.0,
              std::mt19937* rng = nullptr, double step_deg = 6.0) {
  std::normal_distribution<double> n(0.0, noise > 0 ? noise : 1.0);
  const double z0 = ground_at(c.x(), c.y());
  for (double h = shape.plate + 0.005; h <= shape.height; h += 0.01) {
    const double f = h / shape.height;
    for (double a = a0; a <= a1 + 1e-9; a += step_deg) {
      const double r = shape.radius_at(h) + (noise > 0 ? n(*rng) : 0.0);
      FusedMap::Point q;
      q.p = Eigen::Vector3f(float(c.x() + r * std::cos(a * kPi / 180)),
                            float(c.y() + r * std::sin(a * kPi / 180)), float(z0 + h));
      q.intensity = (f >= 0.40 && f <= 0.65) ? stripe : body;
      q.count = 4;
      out.push_back(q);
    }
  }
}

std::vector<Eigen::Vector3d> xyz_of(const std::vector<FusedMap::Point>& pts) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& q : pts) out.push_back(q.p.cast<double>());
  return out;
}

TEST(ConeFit, RecoversTheAxisOfAWholeAndOfAOneSidedCone) {
  const ConeShape shape;  // small FS cone
  const Eigen::Vector2d axis(12.34, -5.67);
  for (const auto& [a0, a1] : {std::pair{0.0, 354.0}, std::pair{150.0, 270.0}}) {
    std::vector<FusedMap::Point> pts;
    add_cone(pts, shape, axis, a0, a1, 1.f, 1.f);
    const std::vector<Eigen::Vector3d> xyz = xyz_of(pts);
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (const auto& p : xyz) centroid += p.head<2>();
    centroid /= double(xyz.size());
    double rms = 0;
    const Eigen::Vector2d c =
        limo::fit_cone_axis(xyz, ground_at(axis.x(), axis.y()), shape, centroid, &rms);
    // Float storage of the points (7 digits at 12 m) is the only error.
    EXPECT_LT((c - axis).norm(), 2e-6) << "arc " << a0 << "-" << a1;
    EXPECT_LT(rms, 2e-6);
    if (a1 - a0 < 180) {
      EXPECT_GT((centroid - axis).norm(), 0.04);  // what the fit removes
    }
  }
}

TEST(ConeFit, NoisyOneSidedViewStaysWithinAFewMillimetres) {
  // 120 degrees of a cone, 1 cm radial noise (the fused map's is below that): the axis within
  // a few millimetres (the closed-form standard error of a mean offset from ~560 points of
  // 1 cm noise is ~0.6 mm; the one-sided geometry inflates it).
  std::mt19937 rng(5);
  const ConeShape shape;
  const Eigen::Vector2d axis(-3.0, 7.0);
  std::vector<FusedMap::Point> pts;
  add_cone(pts, shape, axis, 180.0, 300.0, 1.f, 1.f, 0.01, &rng, 4.0);
  const Eigen::Vector2d c = limo::fit_cone_axis(xyz_of(pts), ground_at(axis.x(), axis.y()), shape,
                                                axis + Eigen::Vector2d(0.08, -0.05));
  EXPECT_LT((c - axis).norm(), 0.004);
}

TEST(ConeFit, FusedVoxelsWeighedByTheirCountsAreNotPulledTowardsTheSensor) {
  // A cone seen from one side by a sensor 4 m away, 2 cm range noise along each beam, its
  // returns fused into 5 cm voxels: the voxels outside the curved surface outnumber those
  // inside, so unweighted means sit out by ~sigma^2 / r and pull the axis towards the sensor;
  // weighed by their counts (the raw points' least squares) they do not.
  const ConeShape shape;
  const Eigen::Vector2d axis(10.0, 3.0);
  const Eigen::Vector3d sensor(10.0, -1.0, 0.3 + 0.6);  // 4 m on -y, 0.6 m up
  const double z0 = ground_at(axis.x(), axis.y());
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0.0, 0.02);
  limo::FusedMapParams fp;
  fp.voxel = 0.05;
  limo::FusedMap fused(fp);
  for (int pass = 0; pass < 40; ++pass) {  // many sweeps of the same view
    for (double h = shape.plate + 0.005; h < shape.height; h += 0.004) {
      for (double a = 200.0; a <= 340.0; a += 1.0) {  // the side facing the sensor
        const double r = shape.radius_at(h);
        const Eigen::Vector3d s(axis.x() + r * std::cos(a * kPi / 180),
                                axis.y() + r * std::sin(a * kPi / 180), z0 + h);
        const Eigen::Vector3d beam = (s - sensor).normalized();
        fused.add(s + noise(rng) * beam, 1.f);
      }
    }
  }
  std::vector<Eigen::Vector3d> xyz;
  std::vector<double> w;
  for (const FusedMap::Point& q : fused.points()) {
    xyz.push_back(q.p.cast<double>());
    w.push_back(double(q.count));
  }
  const Eigen::Vector2d start = axis + Eigen::Vector2d(0.0, -0.05);
  const Eigen::Vector2d weighted = limo::fit_cone_axis(xyz, z0, shape, start, nullptr, w);
  const Eigen::Vector2d plain = limo::fit_cone_axis(xyz, z0, shape, start);
  EXPECT_LT((weighted - axis).norm(), 0.003);
  EXPECT_LT(plain.y() - axis.y(), -0.005);  // unweighted: pulled towards the sensor (-y)
  EXPECT_THROW(limo::fit_cone_axis(xyz, z0, shape, start, nullptr, std::span(w).first(2)),
               std::invalid_argument);
}

TEST(ConeMap, FindsEveryConeWithItsColourAndNothingElse) {
  ConeMapParams params;
  std::vector<FusedMap::Point> pts;
  // Ground: 5 cm grid over 24 x 16 m.
  for (double x = -2.0; x < 22.0; x += 0.05)
    for (double y = -8.0; y < 8.0; y += 0.05) {
      FusedMap::Point q;
      q.p = Eigen::Vector3f(float(x), float(y), float(ground_at(x, y)));
      q.intensity = 20.f;
      q.count = 3;
      pts.push_back(q);
    }
  struct Truth {
    Eigen::Vector2d xy;
    ConeColour colour;
  };
  // Intensities as the FS colours make them: a white stripe on a dark blue body, a black
  // stripe on a bright yellow one, a white stripe on orange.
  const std::vector<Truth> truth = {{{2.0, 2.0}, ConeColour::kBlue},
                                    {{2.0, -2.0}, ConeColour::kYellow},
                                    {{7.0, 2.2}, ConeColour::kBlue},
                                    {{7.0, -1.8}, ConeColour::kYellow},
                                    {{12.0, 2.0}, ConeColour::kOrange},
                                    {{12.0, -2.0}, ConeColour::kBigOrange},
                                    {{17.0, 0.5}, ConeColour::kYellow},
                                    // A start line's pair, half a metre apart (see below).
                                    {{19.5, -4.0}, ConeColour::kBlue},
                                    {{19.5, -4.5}, ConeColour::kBigOrange}};
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const Truth& t = truth[k];
    const double a0 = 40.0 * double(k), a1 = a0 + (k % 2 ? 200.0 : 354.0);  // some one-sided
    switch (t.colour) {
      case ConeColour::kBlue:
        add_cone(pts, params.small, t.xy, a0, a1, 60.f, 200.f);
        break;
      case ConeColour::kYellow:
        add_cone(pts, params.small, t.xy, a0, a1, 150.f, 12.f);
        break;
      case ConeColour::kOrange:
        add_cone(pts, params.small, t.xy, a0, a1, 120.f, 200.f);
        break;
      default:
        add_cone(pts, params.big, t.xy, a0, a1, 120.f, 200.f);
    }
  }
  // Mixed pixels between the pair (returns between one cone's edge and the other, each seen
  // once): they join the two into one cluster too wide for a cone.
  for (double y = -4.42; y <= -4.05; y += 0.01) {
    for (double h = 0.08; h <= 0.3; h += 0.05) {
      FusedMap::Point q;
      q.p = Eigen::Vector3f(19.5f, float(y), float(ground_at(19.5, y) + h));
      q.intensity = 50.f;
      q.count = 1;
      pts.push_back(q);
    }
  }
  // A wall (5 m long, 1 m high) and a kerb (6 cm high, 3 m long, 0.5 m wide): not cones.
  for (double x = 3.0; x < 8.0; x += 0.05)
    for (double h = 0.0; h < 1.0; h += 0.05) {
      FusedMap::Point q;
      q.p = Eigen::Vector3f(float(x), 6.0f, float(ground_at(x, 6.0) + h));
      q.intensity = 80.f;
      pts.push_back(q);
    }
  for (double x = 14.0; x < 17.0; x += 0.05)
    for (double y = -6.0; y < -5.5; y += 0.05) {
      FusedMap::Point q;
      q.p = Eigen::Vector3f(float(x), float(y), float(ground_at(x, y) + 0.06));
      q.intensity = 80.f;
      pts.push_back(q);
    }

  const std::vector<MappedCone> cones = limo::extract_cones(pts, params);
  ASSERT_EQ(cones.size(), truth.size());
  for (const Truth& t : truth) {
    const auto it = std::min_element(cones.begin(), cones.end(), [&](const auto& a, const auto& b) {
      return (a.xy - t.xy).norm() < (b.xy - t.xy).norm();
    });
    EXPECT_LT((it->xy - t.xy).norm(), 0.002) << t.xy.transpose();
    EXPECT_EQ(it->colour, t.colour) << t.xy.transpose() << " ratio " << it->stripe_ratio;
    EXPECT_NEAR(it->ground_z, ground_at(t.xy.x(), t.xy.y()), 0.02);
  }

  // The same points in another order: the same cones.
  std::mt19937 rng(1);
  std::shuffle(pts.begin(), pts.end(), rng);
  const std::vector<MappedCone> again = limo::extract_cones(pts, params);
  ASSERT_EQ(again.size(), cones.size());
  for (std::size_t k = 0; k < cones.size(); ++k) {
    EXPECT_EQ(again[k].xy, cones[k].xy);
    EXPECT_EQ(again[k].colour, cones[k].colour);
  }
}

TEST(ConeMap, BadParametersNameTheField) {
  ConeMapParams p;
  p.cluster_radius = 0;
  try {
    limo::extract_cones({}, p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cone_map.cluster_radius"), std::string::npos);
  }
  p = {};
  p.min_points = 2;
  EXPECT_THROW(limo::extract_cones({}, p), std::invalid_argument);
  p = {};
  p.big.height = 0.01;  // below its plate
  EXPECT_THROW(limo::extract_cones({}, p), std::invalid_argument);
  EXPECT_TRUE(limo::extract_cones({}, ConeMapParams{}).empty());
}

TEST(ConeMap, ColourNames) {
  EXPECT_STREQ(limo::cone_colour_name(ConeColour::kBigOrange), "big_orange");
  EXPECT_STREQ(limo::cone_colour_name(ConeColour::kUnknown), "unknown");
}

}  // namespace
