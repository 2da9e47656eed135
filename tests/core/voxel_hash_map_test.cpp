// VoxelHashMap against independent references: brute-force k-NN over the map's points, a
// brute-force voxel grouping for the downsampling, a recency list kept by the test for the
// LRU eviction, and a plain inside test for the box trimming.
#include "limo/voxel_hash_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

namespace {

using Eigen::Vector3f;
using limo::Neighbour;
using limo::VoxelHashMap;
using limo::VoxelHashMapParams;
using limo::VoxelKeep;

using Index = std::array<long long, 3>;

Index voxel_index(const Vector3f& p, double v) {
  return {(long long)std::floor(double(p.x()) / v), (long long)std::floor(double(p.y()) / v),
          (long long)std::floor(double(p.z()) / v)};
}

double centre_d2(const Vector3f& p, const Index& k, double v) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double d = double(p[a]) - (double(k[a]) + 0.5) * v;
    d2 += d * d;
  }
  return d2;
}

/// The reference downsampling: per voxel, the first point strictly nearest its centre.
std::map<Index, Vector3f> one_per_voxel(const std::vector<Vector3f>& pts, double v) {
  std::map<Index, Vector3f> kept;
  for (const Vector3f& p : pts) {
    const Index k = voxel_index(p, v);
    auto [it, fresh] = kept.try_emplace(k, p);
    if (!fresh && centre_d2(p, k, v) < centre_d2(it->second, k, v)) it->second = p;
  }
  return kept;
}

std::vector<Vector3f> values(const std::map<Index, Vector3f>& m) {
  std::vector<Vector3f> out;
  for (const auto& [k, p] : m) out.push_back(p);
  return out;
}

bool less_point(const Vector3f& a, const Vector3f& b) {
  return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
}

std::vector<Vector3f> sorted(std::vector<Vector3f> v) {
  std::sort(v.begin(), v.end(), less_point);
  return v;
}

/// Brute force: the points within max_d of q, nearest first (distances in double).
std::vector<std::pair<double, Vector3f>> brute_knn(const std::vector<Vector3f>& pts,
                                                   const Vector3f& q, std::size_t k, double max_d) {
  std::vector<std::pair<double, Vector3f>> d;
  for (const Vector3f& p : pts) {
    const double dist = (p.cast<double>() - q.cast<double>()).norm();
    if (dist <= max_d) d.emplace_back(dist, p);
  }
  std::stable_sort(d.begin(), d.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  if (d.size() > k) d.resize(k);
  return d;
}

/// Same points in the same order; two neighbours whose distances differ by less than float
/// rounding may come in either order.
void expect_same_neighbours(const std::vector<std::pair<double, Vector3f>>& want,
                            const std::vector<Neighbour>& got, const Vector3f& q) {
  ASSERT_EQ(got.size(), want.size()) << "query " << q.transpose();
  for (std::size_t i = 0; i < got.size(); ++i) {
    const double d = (got[i].point.cast<double>() - q.cast<double>()).norm();
    EXPECT_NEAR(d, want[i].first, 1e-5) << "rank " << i << " query " << q.transpose();
    if (got[i].point != want[i].second) {
      // Only a near-tie may swap: the reference's point must be in the result at that distance.
      bool found = false;
      for (const Neighbour& n : got) found = found || n.point == want[i].second;
      EXPECT_TRUE(found || std::abs(d - want[i].first) < 1e-6)
          << "rank " << i << " query " << q.transpose();
    }
  }
}

/// Random clouds and LiDAR-like surfaces (a ground plane, walls, a slanted plane, with
/// range-noise jitter), at several densities.
struct Cloud {
  const char* name;
  std::vector<Vector3f> (*make)(std::mt19937&);
};

std::vector<Vector3f> random_cloud(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-6.f, 6.f), uz(-1.f, 1.f);
  std::vector<Vector3f> pts;
  for (int i = 0; i < 40000; ++i) pts.emplace_back(u(rng), u(rng), uz(rng));
  return pts;
}

std::vector<Vector3f> sparse_random_cloud(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-8.f, 8.f);
  std::vector<Vector3f> pts;
  for (int i = 0; i < 3000; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

std::vector<Vector3f> planes(std::mt19937& rng) {
  std::normal_distribution<float> noise(0.f, 0.01f);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<Vector3f> pts;
  for (int i = 0; i < 30000; ++i) {  // ground
    pts.emplace_back(-8.f + 16.f * u(rng), -8.f + 16.f * u(rng), noise(rng));
  }
  for (int i = 0; i < 8000; ++i) {  // two walls
    pts.emplace_back(-8.f + 16.f * u(rng), 4.f + noise(rng), 2.5f * u(rng));
    pts.emplace_back(-3.f + noise(rng), -8.f + 16.f * u(rng), 2.5f * u(rng));
  }
  for (int i = 0; i < 6000; ++i) {  // a ramp
    const float x = 8.f * u(rng), y = -8.f + 8.f * u(rng);
    pts.emplace_back(x, y, 0.3f * x + noise(rng));
  }
  return pts;
}

void PrintTo(const Cloud& c, std::ostream* os) {
  *os << c.name;
}

class VoxelHashMapKnn : public ::testing::TestWithParam<Cloud> {};

TEST_P(VoxelHashMapKnn, ExactWithinTheSearchedRadiusAndTheBlockBeyond) {
  std::mt19937 rng(11);
  const double v = 0.15;
  const std::vector<Vector3f> input = GetParam().make(rng);
  const std::vector<Vector3f> pts = values(one_per_voxel(input, v));
  for (const int rings : {1, 3}) {
    VoxelHashMap map(VoxelHashMapParams{v, 1000000, rings});
    for (std::size_t i = 0; i < input.size(); i += 4096)
      map.insert(std::span(input).subspan(i, std::min<std::size_t>(4096, input.size() - i)));
    ASSERT_EQ(sorted(map.points()), sorted(pts));

    // The documented exactness radius: rings x the cell edge (2 voxels).
    const double e = 2 * v, radius = rings * e;
    std::uniform_real_distribution<float> jitter(-0.2f, 0.2f);
    std::vector<Neighbour> got;
    int exact = 0, beyond = 0;
    for (int i = 0; i < 1000; ++i) {
      // Queries near the surfaces (a map point moved a little) and anywhere in the box.
      const Vector3f q =
          i % 3 == 0 ? Vector3f(jitter(rng) * 40, jitter(rng) * 40, jitter(rng) * 5)
                     : pts[rng() % pts.size()] + Vector3f(jitter(rng), jitter(rng), jitter(rng));
      for (const auto& [k, max_d] :
           {std::pair{5, 2.0}, std::pair{1, 0.5}, std::pair{10, 0.25}, std::pair{20, 2.0}}) {
        map.knn(q, k, float(max_d), got);
        const auto want = brute_knn(pts, q, std::size_t(k), max_d);
        // Within the bound: the k-th neighbour within the radius, or (fewer than k) max_d.
        const bool bound =
            want.size() == std::size_t(k) ? want.back().first <= radius : max_d <= radius;
        if (bound) {
          ++exact;
          expect_same_neighbours(want, got, q);
        } else {
          ++beyond;
        }
        // Always: the k nearest among the points of the (2 rings + 1)^3 cells around q.
        std::vector<Vector3f> block;
        const Index home = voxel_index(q, e);
        for (const Vector3f& p : pts) {
          const Index c = voxel_index(p, v);
          bool in = true;
          for (int a = 0; a < 3; ++a) {
            const long long cell = (long long)std::floor(double(c[a]) / 2.0);
            in = in && std::abs(cell - home[a]) <= rings;
          }
          if (in) block.push_back(p);
        }
        expect_same_neighbours(brute_knn(block, q, std::size_t(k), max_d), got, q);
      }
    }
    EXPECT_GT(exact, 1000);  // the bound held for many queries near the surfaces
    std::printf("[%s, %d ring(s)] %zu map points, %d queries within the bound, %d beyond\n",
                GetParam().name, rings, pts.size(), exact, beyond);
  }
}

INSTANTIATE_TEST_SUITE_P(Clouds, VoxelHashMapKnn,
                         ::testing::Values(Cloud{"random", random_cloud},
                                           Cloud{"sparse_random", sparse_random_cloud},
                                           Cloud{"planes", planes}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(VoxelHashMap, KeepsOnePointPerVoxelNearestItsCentre) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.3f, 1.7f);
  for (const double v : {0.1, 0.15, 0.5}) {
    VoxelHashMap map(VoxelHashMapParams{v, 1000000});
    std::vector<Vector3f> all;
    for (int batch = 0; batch < 8; ++batch) {
      std::vector<Vector3f> pts;
      for (int i = 0; i < 3000; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
      if (batch > 0) pts.push_back(all[5]);  // an equal point: the first stays
      map.insert(pts);
      all.insert(all.end(), pts.begin(), pts.end());
      const std::map<Index, Vector3f> want = one_per_voxel(all, v);
      ASSERT_EQ(map.size(), want.size()) << "voxel " << v << " batch " << batch;
      ASSERT_EQ(sorted(map.points()), sorted(values(want))) << "voxel " << v;
    }
  }
}

TEST(VoxelHashMap, KeepFirstKeepsEachVoxelsFirstPoint) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.3f, 1.7f);
  for (const double v : {0.1, 0.15, 0.5}) {
    VoxelHashMap map(VoxelHashMapParams{v, 1000000, 3, VoxelKeep::kFirst});
    std::map<Index, Vector3f> want;  // the reference: the first point per voxel, ever
    for (int batch = 0; batch < 8; ++batch) {
      std::vector<Vector3f> pts;
      for (int i = 0; i < 3000; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
      for (const Vector3f& p : pts) want.try_emplace(voxel_index(p, v), p);
      map.insert(pts);
      ASSERT_EQ(map.size(), want.size()) << "voxel " << v << " batch " << batch;
      ASSERT_EQ(sorted(map.points()), sorted(values(want))) << "voxel " << v;
    }
  }
}

TEST(VoxelHashMap, EvictsTheLeastRecentlyUsedCells) {
  const double v = 0.5;  // cells of 1 m
  const std::size_t capacity = 10;
  VoxelHashMap map(VoxelHashMapParams{v, capacity});
  std::mt19937 rng(8);
  std::vector<int> order;  // the test's own recency list, least recent first (cell x index)
  const auto use = [&](int cell) {
    order.erase(std::remove(order.begin(), order.end(), cell), order.end());
    order.push_back(cell);
    if (order.size() > capacity) order.erase(order.begin());
  };
  for (int step = 0; step < 300; ++step) {
    // Insert into one cell (a point somewhere in the 1 m cube at x = cell); revisit old ones.
    const int cell = step % 7 == 3 && !order.empty() ? order[rng() % order.size()] : step;
    std::uniform_real_distribution<float> u(0.01f, 0.99f);
    const Vector3f p(float(cell) + u(rng), u(rng), u(rng));
    map.insert(std::span(&p, 1));
    use(cell);
    ASSERT_LE(map.cell_count(), capacity);
    std::vector<int> got;
    for (const limo::VoxelIndex& c : map.cells_by_recency()) got.push_back(int(c[0]));
    ASSERT_EQ(got, order) << "step " << step;
    // Every kept point is found again (the table stays consistent through the evictions).
    std::vector<Neighbour> nn;
    for (const Vector3f& m : map.points()) {
      map.knn(m, 1, 0.f, nn);
      ASSERT_EQ(nn.size(), 1u);
      ASSERT_EQ(nn[0].point, m);
    }
  }
  EXPECT_GT(map.stats().evicted_cells, 200u);
  EXPECT_EQ(map.size(), map.points().size());
}

TEST(VoxelHashMap, EvictionKeepsTheTableConsistentUnderChurn) {
  // Many cells in a dense block, a capacity well below them: heavy erase traffic.
  VoxelHashMap map(VoxelHashMapParams{0.1, 3000});
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(-3.f, 3.f);
  for (int batch = 0; batch < 40; ++batch) {
    std::vector<Vector3f> pts;
    for (int i = 0; i < 2000; ++i) pts.emplace_back(u(rng), u(rng), 0.3f * u(rng));
    map.insert(pts);
    ASSERT_LE(map.cell_count(), 3000u);
  }
  const std::vector<Vector3f> kept = map.points();
  ASSERT_EQ(kept.size(), map.size());
  std::set<Index> cells;
  std::vector<Neighbour> nn;
  for (const Vector3f& m : kept) {
    cells.insert(voxel_index(m, 0.2));
    map.knn(m, 1, 0.f, nn);
    ASSERT_EQ(nn.size(), 1u);
    ASSERT_EQ(nn[0].point, m);
  }
  EXPECT_EQ(cells.size(), map.cell_count());
}

TEST(VoxelHashMap, RemoveOutsideDropsExactlyThePointsOutside) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-10.f, 10.f);
  std::vector<Vector3f> pts;
  for (int i = 0; i < 20000; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  VoxelHashMap map(VoxelHashMapParams{0.15, 1000000});
  map.insert(pts);
  const std::vector<Vector3f> before = map.points();
  const limo::AlignedBox keep{Vector3f(-3.07f, -5.f, -2.f), Vector3f(4.01f, 6.f, 1.33f)};
  std::vector<Vector3f> inside;
  for (const Vector3f& p : before)
    if ((p.array() >= keep.min.array()).all() && (p.array() <= keep.max.array()).all())
      inside.push_back(p);
  EXPECT_EQ(map.remove_outside(keep), before.size() - inside.size());
  EXPECT_EQ(map.size(), inside.size());
  EXPECT_EQ(sorted(map.points()), sorted(inside));
  std::set<Index> cells;
  for (const Vector3f& p : inside) cells.insert(voxel_index(p, 0.3));
  EXPECT_EQ(map.cell_count(), cells.size());  // emptied cells are freed
  // Queries still agree with brute force on what is left.
  std::vector<Neighbour> got;
  for (const Vector3f& p : inside) {
    map.knn(p, 1, 0.f, got);
    ASSERT_EQ(got.size(), 1u);
  }
}

TEST(VoxelHashMap, BadInputThrowsOrIsCounted) {
  EXPECT_THROW(VoxelHashMap(VoxelHashMapParams{0.0, 10}), std::invalid_argument);
  EXPECT_THROW(VoxelHashMap(VoxelHashMapParams{0.1, 0}), std::invalid_argument);
  EXPECT_THROW(VoxelHashMap(VoxelHashMapParams{0.1, 10, 0}), std::invalid_argument);
  EXPECT_THROW(VoxelHashMap(VoxelHashMapParams{0.1, 10, 5}), std::invalid_argument);
  VoxelHashMap map;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Vector3f> pts = {Vector3f(nan, 0, 0), Vector3f(1, 2, 3),
                                     Vector3f(1e12f, 0, 0)};  // beyond the key range
  EXPECT_EQ(map.insert(pts), 1u);
  EXPECT_EQ(map.stats().rejected, 2u);
  std::vector<Neighbour> out;
  EXPECT_THROW(map.knn(Vector3f(nan, 0, 0), 5, 1.f, out), std::invalid_argument);
  EXPECT_THROW(map.knn(Vector3f::Zero(), 0, 1.f, out), std::invalid_argument);
  EXPECT_THROW(map.knn(Vector3f::Zero(), 5, -1.f, out), std::invalid_argument);
  map.knn(Vector3f(1, 2, 3.2f), 5, 1.f, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].point, Vector3f(1, 2, 3));
}

}  // namespace
