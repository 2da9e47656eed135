// The map backends side by side (the Mapper's two hot paths), at 10 k / 100 k / 1 M map points:
//  * insert: one LiDAR rotation (10 k points, downsampled) added to a map of N points: the
//    ikd-tree, the voxel hash, and a static nanoflann kd-tree rebuilt over N + 10 k points
//    (what a mapper without an incremental structure has to do);
//  * 5-NN: the queries of one Localizer update (1500 points over the mapped ground, within
//    2 m), per query.
// The scene is ground-dominated, as on a cone track: one jittered point per occupied voxel
// of the map's default 0.15 m grid on a flat patch (a ground layer up to half a voxel
// thick); a rotation scatters points over a 25 m disc around the car, partly on mapped
// ground, partly beyond it. BM_Knn5 also counts the share of queries whose 5 neighbours
// match the exact (ikd-tree) ones, outside the timing.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "limo/ikd_tree.hpp"
#include "limo/voxel_hash_map.hpp"
#include "nanoflann_cloud.hpp"

namespace {

using Vec = Eigen::Vector3f;
constexpr float kVoxel = 0.15f;  // MapperParams::voxel
constexpr std::size_t kRotationPoints = 10'000;
constexpr std::size_t kQueries = 1500;
constexpr float kRotationRadius = 25.f;
constexpr float kMaxDistance = 2.f;  // LocalizerParams::max_neighbour_distance
const std::vector<std::int64_t> kMapSizes = {10'000, 100'000, 1'000'000};

enum Backend : std::int64_t { kIkd = 0, kVoxelHash = 1, kNanoflann = 2 };

float map_side(std::size_t n) {
  return std::sqrt(float(n)) * kVoxel;
}

/// n points, one jittered point per voxel of a square ground patch around the origin.
std::vector<Vec> make_map(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> j(0.f, kVoxel);
  const auto side = std::size_t(std::sqrt(double(n)));
  const float x0 = std::floor(-map_side(n) / 2 / kVoxel) * kVoxel;
  std::vector<Vec> pts;
  pts.reserve(side * side);
  for (std::size_t i = 0; i < side; ++i)
    for (std::size_t k = 0; k < side; ++k)
      pts.emplace_back(x0 + (float(i) + 0.001f) * kVoxel + 0.998f * j(rng),
                       x0 + (float(k) + 0.001f) * kVoxel + 0.998f * j(rng), 0.5f * j(rng));
  return pts;
}

/// Points on the ground within `radius` of the origin.
std::vector<Vec> make_rotation(unsigned seed, float radius, std::size_t count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> r2(0.f, radius * radius), a(0.f, 6.2831853f), z(0.f, 0.1f);
  std::vector<Vec> pts(count);
  for (Vec& p : pts) {
    const float r = std::sqrt(r2(rng)), t = a(rng);
    p = Vec(r * std::cos(t), r * std::sin(t), z(rng));
  }
  return pts;
}

std::vector<Vec> localizer_queries(std::size_t n) {
  return make_rotation(3, std::min(kRotationRadius, 0.45f * map_side(n)), kQueries);
}

using limo::bench::Cloud;
using limo::bench::StaticTree;

limo::IkdTree make_ikd(const std::vector<Vec>& pts,
                       limo::VoxelKeep keep = limo::VoxelKeep::kNearestCentre) {
  limo::IkdTree tree(limo::IkdTreeParams{.downsample_voxel = kVoxel, .downsample_keep = keep});
  tree.insert(pts);
  return tree;
}

limo::VoxelHashMap make_hash(const std::vector<Vec>& pts,
                             limo::VoxelKeep keep = limo::VoxelKeep::kNearestCentre) {
  limo::VoxelHashMap map(limo::VoxelHashMapParams{kVoxel, 10'000'000, 1, keep});  // 1 shell
  map.insert(pts);
  return map;
}

const char* name(std::int64_t b) {
  return b == kIkd ? "ikd_tree" : b == kVoxelHash ? "voxel_hash" : "nanoflann";
}

// ---------------------------------------------------------------- insert

void BM_InsertRotation(benchmark::State& state) {
  const auto backend = state.range(0);
  const std::vector<Vec> base_pts = make_map(std::size_t(state.range(1)), 1);
  const std::vector<Vec> rotation = make_rotation(2, kRotationRadius, kRotationPoints);
  // The map voxel's rule (the Mapper's mapper.voxel_keep): 0 nearest the centre, 1 first.
  const limo::VoxelKeep keep =
      state.range(2) == 1 ? limo::VoxelKeep::kFirst : limo::VoxelKeep::kNearestCentre;
  std::size_t size = 0;
  if (backend == kIkd) {
    const limo::IkdTree base = make_ikd(base_pts, keep);
    limo::IkdTree tree;
    for (auto _ : state) {
      state.PauseTiming();
      tree = base;  // every insert starts from the same map
      state.ResumeTiming();
      benchmark::DoNotOptimize(tree.insert(rotation));
    }
    size = base.size();
  } else if (backend == kVoxelHash) {
    const limo::VoxelHashMap base = make_hash(base_pts, keep);
    limo::VoxelHashMap map;
    for (auto _ : state) {
      state.PauseTiming();
      map = base;
      state.ResumeTiming();
      benchmark::DoNotOptimize(map.insert(rotation));
    }
    size = base.size();
  } else {  // a static tree has to be rebuilt over the map and the rotation
    Cloud cloud{base_pts};
    cloud.pts.insert(cloud.pts.end(), rotation.begin(), rotation.end());
    for (auto _ : state) {
      StaticTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
      tree.buildIndex();
      benchmark::DoNotOptimize(&tree);
    }
    size = base_pts.size();
  }
  const char* rule = keep == limo::VoxelKeep::kFirst ? " keep first" : " keep nearest centre";
  state.SetLabel(std::string(name(backend)) + (backend == kNanoflann ? "" : rule));
  state.counters["map"] = double(size);
  state.counters["us_per_point"] = benchmark::Counter(
      double(kRotationPoints) * 1e-6,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_InsertRotation)
    ->ArgsProduct({{kIkd, kVoxelHash}, kMapSizes, {0, 1}})
    ->ArgsProduct({{kNanoflann}, kMapSizes, {0}})
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------- 5-NN

/// The 5 neighbours' distances of every query, from the ikd-tree (exact).
std::vector<std::vector<float>> exact_knn(const limo::IkdTree& tree,
                                          const std::vector<Vec>& queries) {
  std::vector<std::vector<float>> out;
  std::vector<limo::Neighbour> nn;
  for (const Vec& q : queries) {
    tree.knn(q, 5, kMaxDistance, nn);
    std::vector<float> d;
    for (const limo::Neighbour& n : nn) d.push_back(n.squared_distance);
    out.push_back(d);
  }
  return out;
}

void BM_Knn5(benchmark::State& state) {
  const auto backend = state.range(0);
  const std::size_t n = std::size_t(state.range(1));
  const std::vector<Vec> pts = make_map(n, 1);
  const std::vector<Vec> queries = localizer_queries(n);
  const limo::IkdTree tree = make_ikd(pts);
  std::vector<limo::Neighbour> nn;
  if (backend == kIkd) {
    for (auto _ : state)
      for (const Vec& q : queries) {
        tree.knn(q, 5, kMaxDistance, nn);
        benchmark::DoNotOptimize(nn.data());
      }
  } else if (backend == kVoxelHash) {
    const limo::VoxelHashMap map = make_hash(pts);
    for (auto _ : state)
      for (const Vec& q : queries) {
        map.knn(q, 5, kMaxDistance, nn);
        benchmark::DoNotOptimize(nn.data());
      }
    // Outside the timing: how often the 5 neighbours are the exact ones.
    const auto exact = exact_knn(tree, queries);
    std::size_t same = 0;
    for (std::size_t i = 0; i < queries.size(); ++i) {
      map.knn(queries[i], 5, kMaxDistance, nn);
      bool equal = nn.size() == exact[i].size();
      for (std::size_t j = 0; equal && j < nn.size(); ++j)
        equal = std::abs(nn[j].squared_distance - exact[i][j]) <= 1e-6f * exact[i][j] + 1e-9f;
      same += equal;
    }
    state.counters["exact_share"] = double(same) / double(queries.size());
  } else {
    const Cloud cloud{pts};
    StaticTree index(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    index.buildIndex();
    std::uint32_t idx[5];
    float d2[5];
    for (auto _ : state)
      for (const Vec& q : queries) {
        benchmark::DoNotOptimize(index.knnSearch(q.data(), 5, idx, d2));
        benchmark::DoNotOptimize(d2);
      }
  }
  state.SetLabel(name(backend));
  state.counters["map"] = double(tree.size());
  state.counters["ns_per_query"] = benchmark::Counter(
      double(queries.size()) * 1e-9,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Knn5)->ArgsProduct({{kIkd, kVoxelHash, kNanoflann}, kMapSizes});

}  // namespace

BENCHMARK_MAIN();
