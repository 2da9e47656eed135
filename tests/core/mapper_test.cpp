// Mapper: kNN against brute force, one point per voxel (the first it received, the default,
// or the one nearest the centre), and the local box that follows the car.
#include "limo/mapper.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace {

using Eigen::Vector3d;

class MapperKnn : public ::testing::TestWithParam<double> {};  // max distance

TEST_P(MapperKnn, MatchesBruteForce) {
  limo::MapperParams params;
  params.voxel = 0.0;  // no downsampling: compare every point
  limo::Mapper map(params);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-10, 10);
  std::vector<Vector3d> pts;
  for (int i = 0; i < 5000; ++i) pts.emplace_back(u(rng), u(rng), 0.2 * u(rng));
  map.add(pts, Vector3d::Zero());
  ASSERT_EQ(map.size(), pts.size());
  const double max_d = GetParam();
  std::vector<Vector3d> got;
  for (int q = 0; q < 300; ++q) {
    const Vector3d query(u(rng), u(rng), 0.2 * u(rng));
    map.nearest(query, 5, max_d, got);
    std::vector<double> d;
    for (const Vector3d& p : pts) {
      const double dist = (p - query).norm();
      if (dist <= max_d) d.push_back(dist);
    }
    std::sort(d.begin(), d.end());
    ASSERT_EQ(got.size(), std::min<std::size_t>(5, d.size()));
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR((got[i] - query).norm(), d[i], 1e-5);
  }
}
INSTANTIATE_TEST_SUITE_P(Radii, MapperKnn, ::testing::Values(0.3, 1.0, 2.0, 5.0));

// Both backends keep the same points and trim the same box.
class MapperBackend : public ::testing::TestWithParam<limo::MapBackend> {};

/// 4000 random points in a 2 m cube (4 x 4 x 4 voxels of 0.5 m), added in batches of 500 to
/// a Mapper with the given backend and rule; returns the points in input order.
std::vector<Vector3d> fill_cube(limo::Mapper& map, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 2.0);
  std::vector<Vector3d> pts;
  for (int i = 0; i < 4000; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  for (std::size_t i = 0; i < pts.size(); i += 500) {
    map.add(std::span<const Vector3d>(pts).subspan(i, 500), Vector3d::Zero());
  }
  return pts;
}

bool same_voxel(const Vector3d& p, const Eigen::Vector3f& m) {
  return ((p / 0.5).array().floor() == (m.cast<double>() / 0.5).array().floor()).all();
}

TEST_P(MapperBackend, KeepsOnePointPerVoxelNearestItsCentre) {
  limo::MapperParams params;
  params.backend = GetParam();
  params.voxel = 0.5;
  params.voxel_keep = limo::VoxelKeep::kNearestCentre;
  limo::Mapper map(params);
  const std::vector<Vector3d> pts = fill_cube(map, 6);
  ASSERT_EQ(map.size(), 64u);  // 4 x 4 x 4 voxels
  for (const Eigen::Vector3f& m : map.points()) {
    const Vector3d c = ((m.cast<double>() / 0.5).array().floor() + 0.5) * 0.5;
    double best = 1e9;
    for (const Vector3d& p : pts)
      if (same_voxel(p, m)) best = std::min(best, (p - c).norm());
    EXPECT_NEAR((m.cast<double>() - c).norm(), best, 1e-6);
  }
}

TEST_P(MapperBackend, KeepsEachVoxelsFirstPointByDefault) {
  limo::MapperParams params;
  params.backend = GetParam();
  params.voxel = 0.5;
  ASSERT_EQ(params.voxel_keep, limo::VoxelKeep::kFirst);
  limo::Mapper map(params);
  const std::vector<Vector3d> pts = fill_cube(map, 7);
  ASSERT_EQ(map.size(), 64u);
  for (const Eigen::Vector3f& m : map.points()) {
    const auto first =
        std::find_if(pts.begin(), pts.end(), [&](const Vector3d& p) { return same_voxel(p, m); });
    ASSERT_NE(first, pts.end());
    EXPECT_NEAR((m.cast<double>() - *first).norm(), 0.0, 1e-6);  // float storage
  }
}

TEST_P(MapperBackend, LocalBoxFollowsTheCarAndBoundsMemory) {
  limo::MapperParams params;
  params.backend = GetParam();
  params.voxel = 0.5;
  params.local_map_half_size = 30.0;
  params.box_move_margin = 10.0;
  limo::Mapper map(params);
  std::size_t max_size = 0;
  for (int k = 0; k < 200; ++k) {  // drive 1 km along x, mapping a wall at y = 5
    const double x = 5.0 * k;
    std::vector<Vector3d> wall;
    for (double dx = -20; dx <= 20; dx += 0.25)
      for (double z = 0; z <= 3; z += 0.25) wall.emplace_back(x + dx, 5.0, z);
    map.add(wall, Vector3d(x, 0, 0));
    max_size = std::max(max_size, map.size());
    const limo::Mapper::Box& b = map.local_box();
    EXPECT_GE(x, b.min.x() + params.box_move_margin - 5.0);
    EXPECT_LE(x, b.max.x() - params.box_move_margin + 5.0);
    for (const Eigen::Vector3f& p : map.points()) {
      ASSERT_GE(p.x(), b.min.x() - 1e-3);
      ASSERT_LE(p.x(), b.max.x() + 1e-3);
    }
  }
  // At most a 60 m box of wall: 120 x 7 voxels (+ the just-inserted).
  EXPECT_LT(max_size, 1200u);
}

TEST_P(MapperBackend, NearestMatchesBruteForceOnADownsampledWall) {
  // A wall and the ground sampled finer than the voxel; brute force over the kept points
  // (checked above to be one per voxel), queries near the surfaces, k-th neighbour well
  // within the voxel hash's exact radius (2 voxels).
  limo::MapperParams params;
  params.backend = GetParam();
  params.voxel = 0.15;
  limo::Mapper map(params);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-10, 10), n(-0.01, 0.01);
  std::vector<Vector3d> pts;
  for (int i = 0; i < 20000; ++i) {
    pts.emplace_back(u(rng), u(rng), n(rng));
    pts.emplace_back(u(rng), 3.0 + n(rng), 0.15 * (u(rng) + 10));
  }
  map.add(pts, Vector3d::Zero());
  std::vector<Vector3d> kept;
  for (const Eigen::Vector3f& m : map.points()) kept.push_back(m.cast<double>());
  std::vector<Vector3d> got;
  int compared = 0;
  for (int q = 0; q < 500; ++q) {
    const Vector3d query = kept[rng() % kept.size()] + Vector3d(n(rng), n(rng), n(rng)) * 5;
    map.nearest(query, 5, 2.0, got);
    std::vector<double> d;
    for (const Vector3d& p : kept) d.push_back((p - query).norm());
    std::sort(d.begin(), d.end());
    ASSERT_EQ(got.size(), 5u);
    if (d[4] >= 0.3) continue;  // the wall's edges: beyond the voxel hash's exact radius
    ++compared;
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR((got[i] - query).norm(), d[i], 1e-5);
  }
  EXPECT_GT(compared, 450);
}

INSTANTIATE_TEST_SUITE_P(Backends, MapperBackend,
                         ::testing::Values(limo::MapBackend::kIkdTree,
                                           limo::MapBackend::kVoxelHash),
                         [](const auto& info) {
                           return info.param == limo::MapBackend::kIkdTree ? "ikd_tree"
                                                                           : "voxel_hash";
                         });

}  // namespace
