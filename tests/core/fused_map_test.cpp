// FusedMap against independent references: a brute-force grouping of the points by voxel
// (std::map of floor indices, means in long double), the 1/sqrt(n) law of a mean of Gaussian
// noise on a plane, the voxel bound, and the batch insert against one-by-one inserts.
#include "limo/fused_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>
#include <tuple>
#include <vector>

namespace {

using limo::FusedMap;
using limo::FusedMapParams;

using Index = std::array<long long, 3>;

struct Sum {
  long double x = 0, y = 0, z = 0, i = 0;
  unsigned n = 0;
};

std::map<Index, Sum> group(const std::vector<Eigen::Vector3d>& pts,
                           const std::vector<float>& intensity, double v) {
  std::map<Index, Sum> out;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const Index key{(long long)std::floor(pts[k].x() / v), (long long)std::floor(pts[k].y() / v),
                    (long long)std::floor(pts[k].z() / v)};
    Sum& s = out[key];
    s.x += pts[k].x(), s.y += pts[k].y(), s.z += pts[k].z(), s.i += intensity[k];
    ++s.n;
  }
  return out;
}

TEST(FusedMap, EachVoxelHoldsTheMeanOfItsPoints) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), w(0.0, 255.0);
  std::vector<Eigen::Vector3d> pts;
  std::vector<float> intensity;
  for (int k = 0; k < 20000; ++k) {  // a dense little box: many points per voxel
    pts.emplace_back(50.0 + u(rng), -20.0 + u(rng), 0.3 * u(rng));
    intensity.push_back(float(w(rng)));
  }
  FusedMapParams params;
  params.voxel = 0.1;
  FusedMap map(params);
  for (std::size_t k = 0; k < pts.size(); ++k) map.add(pts[k], intensity[k]);
  const auto ref = group(pts, intensity, params.voxel);
  const std::vector<FusedMap::Point> got = map.points();
  ASSERT_EQ(got.size(), ref.size());
  EXPECT_EQ(map.size(), ref.size());
  EXPECT_EQ(map.fused(), pts.size());
  std::size_t total = 0;
  for (const FusedMap::Point& q : got) {
    const Index key{(long long)std::floor(double(q.p.x()) / params.voxel),
                    (long long)std::floor(double(q.p.y()) / params.voxel),
                    (long long)std::floor(double(q.p.z()) / params.voxel)};
    const auto it = ref.find(key);
    ASSERT_NE(it, ref.end()) << q.p.transpose();
    const Sum& s = it->second;
    EXPECT_EQ(q.count, s.n);
    EXPECT_NEAR(q.p.x(), double(s.x / s.n), 2e-5);
    EXPECT_NEAR(q.p.y(), double(s.y / s.n), 2e-5);
    EXPECT_NEAR(q.p.z(), double(s.z / s.n), 2e-5);
    EXPECT_NEAR(q.intensity, double(s.i / s.n), 1e-3);
    total += q.count;
  }
  EXPECT_EQ(total, pts.size());
  // min_count leaves out the sparser voxels, exactly.
  std::size_t dense = 0;
  for (const auto& [key, s] : ref) dense += s.n >= 5 ? 1 : 0;
  EXPECT_EQ(map.points(5).size(), dense);
}

TEST(FusedMap, TheMeanOfNoisyPointsOnAPlaneScattersAsOneOverSqrtN) {
  // Points on z = 0 with Gaussian noise sigma in z: a voxel's mean lies off the plane by
  // sigma / sqrt(n) (rms over voxels), the closed form for a mean of n independent draws.
  const double sigma = 0.004, v = 0.05;  // the plane mid-voxel: 6 sigma to either face
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, sigma);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n : {4, 16, 64}) {
    FusedMapParams params;
    params.voxel = v;
    FusedMap map(params);
    const double z0 = 0.5 * v;
    for (int cx = 0; cx < 20; ++cx)
      for (int cy = 0; cy < 20; ++cy)
        for (int k = 0; k < n; ++k)
          map.add({(cx + u(rng)) * v, (cy + u(rng)) * v, z0 + noise(rng)}, 0.f);
    ASSERT_EQ(map.size(), 400u);
    double sq = 0;
    for (const FusedMap::Point& q : map.points()) sq += (q.p.z() - z0) * (q.p.z() - z0);
    const double rms = std::sqrt(sq / 400.0), expected = sigma / std::sqrt(double(n));
    // 400 voxels: the rms of 400 draws is within ~3.5 % (1 sigma) of its expectation.
    EXPECT_NEAR(rms, expected, 0.12 * expected) << "n = " << n;
  }
}

TEST(FusedMap, NeverHoldsMoreThanMaxVoxels) {
  FusedMapParams params;
  params.voxel = 1.0;
  params.max_voxels = 100;
  FusedMap map(params);
  for (int k = 0; k < 1000; ++k) map.add({double(k) + 0.5, 0.5, 0.5}, 1.f);
  EXPECT_EQ(map.size(), 100u);
  EXPECT_EQ(map.refused(), 900u);
  map.add({3.5, 0.5, 0.5}, 1.f);  // a held voxel still fuses
  EXPECT_EQ(map.refused(), 900u);
  EXPECT_EQ(map.fused(), 101u);
}

TEST(FusedMap, BatchInsertEqualsOneByOne) {
  // The batch takes the sensor's points beside their world positions and fuses those within
  // max_range of the sensor: every third point here lies beyond it.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-30.0, 30.0);
  std::vector<Eigen::Vector3d> pts;
  std::vector<limo::Point> sensor;
  std::vector<char> use;
  const double range = FusedMapParams{}.max_range;
  for (int k = 0; k < 50000; ++k) {
    pts.emplace_back(u(rng), u(rng), 0.1 * u(rng));
    limo::Point q;
    q.x = float(k % 3 != 0 ? 0.5 * range : 1.5 * range);
    q.intensity = float(k % 256);
    sensor.push_back(q);
    use.push_back(k % 3 != 0);
  }
  pts[5] = Eigen::Vector3d(std::nan(""), 0, 0);  // ignored either way
  FusedMap batch, single;
  batch.add(sensor, pts);
  for (std::size_t k = 0; k < pts.size(); ++k)
    if (use[k]) single.add(pts[k], sensor[k].intensity);
  auto a = batch.points(), b = single.points();
  ASSERT_EQ(a.size(), b.size());
  auto order = [](const FusedMap::Point& p, const FusedMap::Point& q) {
    return std::tie(p.p.x(), p.p.y(), p.p.z()) < std::tie(q.p.x(), q.p.y(), q.p.z());
  };
  std::sort(a.begin(), a.end(), order);
  std::sort(b.begin(), b.end(), order);
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].p, b[k].p);
    EXPECT_EQ(a[k].count, b[k].count);
  }
  EXPECT_THROW(batch.add(std::span<const limo::Point>(sensor).first(3), pts),
               std::invalid_argument);
}

TEST(FusedMap, BadParametersNameTheField) {
  FusedMapParams p;
  p.voxel = 0;
  try {
    FusedMap m(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fused_map.voxel"), std::string::npos);
  }
  p = {};
  p.max_range = -1;
  EXPECT_THROW(FusedMap{p}, std::invalid_argument);
  p = {};
  p.max_voxels = 0;
  EXPECT_THROW(FusedMap{p}, std::invalid_argument);
}

}  // namespace
