// The map's two hot paths, IkdTree against a static nanoflann kd-tree rebuilt for
// every insert (what a mapper without an incremental tree has to do):
//  * the Mapper: one LiDAR rotation (10 k points) added to a map of N points;
//  * the Localizer: the 5-NN queries of one update (1500 queries).
// The scene is ground-dominated, as on a cone track: the map holds one point per
// occupied 0.2 m voxel of a flat patch of N voxels; a rotation scatters points over a
// 25 m disc around the car, partly on mapped ground, partly beyond the map.
// BM_Ikd_MovingMap runs the whole Mapper cycle (insert + local-box delete) over many
// rotations to expose the amortised and the worst-case rebuild cost.
#include <benchmark/benchmark.h>
#include <nanoflann.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "limo/ikd_tree.hpp"

namespace {

using Vec = Eigen::Vector3f;
constexpr float kVoxel = 0.2f;
constexpr std::size_t kRotationPoints = 10'000;
constexpr std::size_t kQueries = 1500;
constexpr float kRotationRadius = 25.f;

float map_side(std::size_t n) {
  return std::sqrt(float(n)) * kVoxel;
}

/// n points, one jittered point per voxel of a square ground patch centred at (cx, 0).
std::vector<Vec> make_map(std::size_t n, float cx, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> j(0.f, kVoxel);
  const auto side = std::size_t(std::sqrt(double(n)));
  const float x0 = std::floor((cx - map_side(n) / 2) / kVoxel) * kVoxel;
  const float y0 = std::floor(-map_side(n) / 2 / kVoxel) * kVoxel;
  std::vector<Vec> pts;
  pts.reserve(side * side);
  for (std::size_t i = 0; i < side; ++i)
    for (std::size_t k = 0; k < side; ++k)
      pts.emplace_back(x0 + float(i) * kVoxel + j(rng), y0 + float(k) * kVoxel + j(rng),
                       0.5f * j(rng));
  return pts;
}

/// One rotation: points on the ground within `radius` of the car at (cx, 0).
std::vector<Vec> make_rotation(float cx, unsigned seed, float radius = kRotationRadius) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> r2(0.f, radius * radius);
  std::uniform_real_distribution<float> a(0.f, 6.2831853f);
  std::uniform_real_distribution<float> z(0.f, 0.1f);
  std::vector<Vec> pts(kRotationPoints);
  for (auto& p : pts) {
    const float r = std::sqrt(r2(rng)), t = a(rng);
    p = Vec(cx + r * std::cos(t), r * std::sin(t), z(rng));
  }
  return pts;
}

/// One Localizer update: the points of a rotation that lie over the mapped ground.
std::vector<Vec> localizer_queries(std::size_t n) {
  auto q = make_rotation(0.f, 3, std::min(kRotationRadius, 0.5f * map_side(n)));
  q.resize(kQueries);
  return q;
}

struct Cloud {
  std::vector<Vec> pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][int(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using StaticTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>,
                                                       Cloud, 3, std::uint32_t>;

std::size_t map_size(const benchmark::State& s) {
  return std::size_t(s.range(0));
}

// ---------------------------------------------------------------- the Mapper's insert

void BM_Ikd_InsertRotation(benchmark::State& state) {
  const bool downsample = state.range(1) != 0;
  limo::IkdTree base;
  base.build(make_map(map_size(state), 0.f, 1));
  const auto rotation = make_rotation(0.f, 2);
  limo::IkdTree tree;
  std::size_t added = 0;
  for (auto _ : state) {
    state.PauseTiming();
    tree = base;  // every insert starts from the same map
    state.ResumeTiming();
    added = tree.insert(rotation, downsample);
    benchmark::DoNotOptimize(added);
  }
  state.counters["map"] = double(base.size());
  state.counters["added"] = double(added);
}
BENCHMARK(BM_Ikd_InsertRotation)
    ->ArgsProduct({{10'000, 100'000, 1'000'000}, {0, 1}})
    ->ArgNames({"map", "downsample"})
    ->Unit(benchmark::kMillisecond);

void BM_Static_RebuildForInsert(benchmark::State& state) {
  const auto map = make_map(map_size(state), 0.f, 1);
  const auto rotation = make_rotation(0.f, 2);
  Cloud cloud;
  for (auto _ : state) {
    state.PauseTiming();
    cloud.pts = map;
    state.ResumeTiming();
    cloud.pts.insert(cloud.pts.end(), rotation.begin(), rotation.end());
    StaticTree index(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    benchmark::DoNotOptimize(&index);
  }
  state.counters["map"] = double(map.size());
}
BENCHMARK(BM_Static_RebuildForInsert)
    ->Arg(10'000)
    ->Arg(100'000)
    ->Arg(1'000'000)
    ->ArgName("map")
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------- the Localizer's queries

void BM_Ikd_Knn5(benchmark::State& state) {
  const float max_distance =
      state.range(1) == 0 ? std::numeric_limits<float>::infinity() : float(state.range(1));
  limo::IkdTree tree;
  tree.build(make_map(map_size(state), 0.f, 1));
  auto queries = localizer_queries(map_size(state));
  std::vector<limo::Neighbor> nn;
  for (auto _ : state) {
    for (const Vec& q : queries) {
      tree.knn(q, 5, max_distance, nn);
      benchmark::DoNotOptimize(nn.data());
    }
  }
  state.SetItemsProcessed(std::int64_t(state.iterations() * kQueries));
}
BENCHMARK(BM_Ikd_Knn5)
    ->ArgsProduct({{10'000, 100'000, 1'000'000}, {0, 1}})
    ->ArgNames({"map", "max_m"})
    ->Unit(benchmark::kMicrosecond);

void BM_Static_Knn5(benchmark::State& state) {
  Cloud cloud;
  cloud.pts = make_map(map_size(state), 0.f, 1);
  StaticTree index(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  auto queries = localizer_queries(map_size(state));
  std::uint32_t idx[5];
  float d2[5];
  for (auto _ : state) {
    for (const Vec& q : queries) {
      index.knnSearch(q.data(), 5, idx, d2);
      benchmark::DoNotOptimize(idx);
      benchmark::DoNotOptimize(d2);
    }
  }
  state.SetItemsProcessed(std::int64_t(state.iterations() * kQueries));
}
BENCHMARK(BM_Static_Knn5)
    ->Arg(10'000)
    ->Arg(100'000)
    ->Arg(1'000'000)
    ->ArgName("map")
    ->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------- the whole Mapper cycle

/// The car drives 0.25 m per rotation along x (200 rotations: 50 m, so the map stays
/// near its initial size); each update inserts the rotation
/// (downsampled) and deletes outside the local box that follows the car. Reports the
/// per-update median / p99 / max and the time spent in rebuilds, in particular in
/// subtrees >= 1500 nodes (the part the paper moves to a second thread).
void BM_Ikd_MovingMap(benchmark::State& state) {
  const std::size_t n = map_size(state);
  const float half = map_side(n) / 2;
  limo::IkdTree tree;
  tree.build(make_map(n, 0.f, 1));
  std::vector<std::vector<Vec>> patterns;
  for (unsigned s = 0; s < 8; ++s) patterns.push_back(make_rotation(0.f, 100 + s));
  std::vector<double> ms;
  std::vector<Vec> rotation(kRotationPoints);
  float car_x = 0.f;
  for (auto _ : state) {
    car_x += 0.25f;
    const auto& pat = patterns[ms.size() % patterns.size()];
    for (std::size_t i = 0; i < pat.size(); ++i) rotation[i] = pat[i] + Vec(car_x, 0.f, 0.f);
    const auto t0 = std::chrono::steady_clock::now();
    tree.insert(rotation);
    tree.remove_outside({Vec(car_x - half, -half, -1.f), Vec(car_x + half, half, 1.f)});
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::vector<double> s = ms;
  std::sort(s.begin(), s.end());
  const auto at = [&](double q) {
    return s[std::min(s.size() - 1, std::size_t(q * double(s.size())))];
  };
  const double updates = double(ms.size());
  state.counters["p50_ms"] = at(0.5);
  state.counters["p99_ms"] = at(0.99);
  state.counters["max_ms"] = s.back();
  state.counters["rebuild_ms_per_update"] = 1e3 * tree.stats().rebuild_seconds / updates;
  state.counters["large_rebuild_ms_per_update"] =
      1e3 * tree.stats().large_rebuild_seconds / updates;
  state.counters["largest_rebuild_nodes"] = double(tree.stats().largest_rebuild);
  state.counters["map"] = double(tree.size());
  state.counters["depth"] = double(tree.depth());
}
BENCHMARK(BM_Ikd_MovingMap)
    ->Arg(10'000)
    ->Arg(100'000)
    ->Arg(1'000'000)
    ->ArgName("map")
    ->Iterations(200)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
