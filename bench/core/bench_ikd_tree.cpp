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

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <time.h>

#include "limo/ikd_tree.hpp"
#include "nanoflann_cloud.hpp"

namespace {

using Vec = Eigen::Vector3f;
constexpr float kVoxel = 0.2f;
constexpr std::size_t kRotationPoints = 10'000;
constexpr std::size_t kQueries = 1500;
constexpr float kRotationRadius = 25.f;
/// Map sizes of every comparison (the 10 k .. 1 M).
const std::vector<std::int64_t> kMapSizes = {10'000, 100'000, 1'000'000};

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

/// One rotation: points on the ground within `radius` of the car at (cx, cy).
std::vector<Vec> make_rotation(float cx, unsigned seed, float radius = kRotationRadius,
                               std::size_t count = kRotationPoints, float cy = 0.f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> r2(0.f, radius * radius);
  std::uniform_real_distribution<float> a(0.f, 6.2831853f);
  std::uniform_real_distribution<float> z(0.f, 0.1f);
  std::vector<Vec> pts(count);
  for (auto& p : pts) {
    const float r = std::sqrt(r2(rng)), t = a(rng);
    p = Vec(cx + r * std::cos(t), cy + r * std::sin(t), z(rng));
  }
  return pts;
}

/// A map in the Mapper's steady state: the ground patch of make_map() seen `passes`
/// times and downsampled on the tree, so each voxel keeps the best of several points.
limo::IkdTree make_steady_map(std::size_t n, int passes) {
  limo::IkdTree tree;
  for (int pass = 0; pass < passes; ++pass) tree.insert(make_map(n, 0.f, 1 + unsigned(pass)));
  return tree;
}

/// One Localizer update: the points of a rotation that lie over the mapped ground.
std::vector<Vec> localizer_queries(std::size_t n) {
  auto q = make_rotation(0.f, 3, std::min(kRotationRadius, 0.5f * map_side(n)));
  q.resize(kQueries);
  return q;
}

using limo::bench::Cloud;
using limo::bench::StaticTree;

/// CPU time of this thread (ms): per-update figures free of preemption by other jobs
/// on a shared machine (the wall-clock p99 there measures the load, not the tree).
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

/// The q-quantile of v (q = 1: the maximum).
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size())))];
}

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
    ->ArgsProduct({kMapSizes, {0, 1}})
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
    ->ArgsProduct({kMapSizes})
    ->ArgName("map")
    ->Unit(benchmark::kMillisecond);

/// Steady state (the car revisits mapped ground): rotations of `batch` raw points within
/// the map, each voxel already holding the best of 4 points, so most hit occupied
/// voxels and few replace. No copy per iteration: the map stays (nearly) the same.
void BM_Ikd_InsertSteadyState(benchmark::State& state) {
  const std::size_t n = map_size(state);
  const auto batch = std::size_t(state.range(1));
  limo::IkdTree tree = make_steady_map(n, 4);
  // The disc stays inside the map (on the 10 k map it shrinks to the map's half side).
  const float radius = std::min(kRotationRadius, 0.5f * map_side(n));
  const float reach = 0.5f * map_side(n) - radius;
  std::vector<std::vector<Vec>> rotations;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> centre(-reach, reach);
  for (unsigned s = 0; s < 16; ++s) {
    const float cx = centre(rng), cy = centre(rng);
    rotations.push_back(make_rotation(cx, 200 + s, radius, batch, cy));
  }
  std::size_t i = 0, added = 0;
  for (auto _ : state) {
    added += tree.insert(rotations[i++ % rotations.size()]);
    benchmark::DoNotOptimize(added);
  }
  state.counters["map"] = double(tree.size());
  state.counters["added_per_rotation"] = double(added) / double(state.iterations());
}
BENCHMARK(BM_Ikd_InsertSteadyState)
    ->ArgsProduct({kMapSizes, {5'000, 10'000, 20'000}})
    ->ArgNames({"map", "batch"})
    ->Unit(benchmark::kMillisecond);

/// Fresh ground: a rotation entirely beyond the mapped patch (every voxel new).
void BM_Ikd_InsertFreshGround(benchmark::State& state) {
  const std::size_t n = map_size(state);
  limo::IkdTree base = make_steady_map(n, 1);
  const auto rotation = make_rotation(0.5f * map_side(n) + kRotationRadius + 1.f, 2);
  limo::IkdTree tree;
  std::size_t added = 0;
  for (auto _ : state) {
    state.PauseTiming();
    tree = base;
    state.ResumeTiming();
    added = tree.insert(rotation);
    benchmark::DoNotOptimize(added);
  }
  state.counters["map"] = double(base.size());
  state.counters["added"] = double(added);
}
BENCHMARK(BM_Ikd_InsertFreshGround)
    ->ArgsProduct({kMapSizes})
    ->ArgName("map")
    ->Unit(benchmark::kMillisecond);

/// The static alternative for a batch of any size: one nanoflann build over map + batch.
void BM_Static_RebuildForBatch(benchmark::State& state) {
  const auto batch = std::size_t(state.range(1));
  Cloud cloud;
  cloud.pts = make_map(map_size(state), 0.f, 1);
  const auto rotation = make_rotation(0.f, 2, kRotationRadius, batch);
  cloud.pts.insert(cloud.pts.end(), rotation.begin(), rotation.end());
  for (auto _ : state) {
    StaticTree index(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    benchmark::DoNotOptimize(&index);
  }
  state.counters["map"] = double(cloud.pts.size() - batch);
}
BENCHMARK(BM_Static_RebuildForBatch)
    ->ArgsProduct({kMapSizes, {5'000, 10'000, 20'000}})
    ->ArgNames({"map", "batch"})
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------- the Localizer's queries

/// max_m: the kNN distance limit in m (0: none); grown 0: one build() over the map,
/// 1: the steady-state map grown by downsampled inserts (the Mapper's tree).
void BM_Ikd_Knn5(benchmark::State& state) {
  const float max_distance =
      state.range(1) == 0 ? std::numeric_limits<float>::infinity() : float(state.range(1));
  limo::IkdTree tree;
  if (state.range(2) == 0) {
    tree.build(make_map(map_size(state), 0.f, 1));
  } else {
    tree = make_steady_map(map_size(state), 4);
  }
  auto queries = localizer_queries(map_size(state));
  std::vector<limo::Neighbour> nn;
  for (auto _ : state) {
    for (const Vec& q : queries) {
      tree.knn(q, 5, max_distance, nn);
      benchmark::DoNotOptimize(nn.data());
    }
  }
  state.SetItemsProcessed(std::int64_t(state.iterations() * kQueries));
  state.counters["depth"] = double(tree.depth());
}
BENCHMARK(BM_Ikd_Knn5)
    ->ArgsProduct({kMapSizes, {0, 1, 2}, {0, 1}})
    ->ArgNames({"map", "max_m", "grown"})
    ->Unit(benchmark::kMicrosecond);

/// nanoflann's k-NN result set with a distance limit: only points strictly nearer
/// than the limit (or the current k-th) are admitted, as in IkdTree::knn.
class LimitedKnn {
 public:
  using DistanceType = float;
  using IndexType = std::uint32_t;
  LimitedKnn(std::size_t k, float max_d2, IndexType* idx, float* d2)
      : k_(k), idx_(idx), d2_(d2), limit_(max_d2) {}
  std::size_t size() const { return count_; }
  bool full() const { return count_ == k_; }
  bool addPoint(float d, IndexType i) {
    if (!(d <= worstDist())) return true;
    std::size_t j = count_ < k_ ? count_++ : k_ - 1;
    for (; j > 0 && d2_[j - 1] > d; --j) {
      d2_[j] = d2_[j - 1];
      idx_[j] = idx_[j - 1];
    }
    d2_[j] = d;
    idx_[j] = i;
    return true;
  }
  float worstDist() const { return count_ < k_ ? limit_ : d2_[k_ - 1]; }

 private:
  std::size_t k_, count_ = 0;
  IndexType* idx_;
  float* d2_;
  float limit_;
};

/// max_m as for BM_Ikd_Knn5 (0: nanoflann's own knnSearch, no limit).
void BM_Static_Knn5(benchmark::State& state) {
  Cloud cloud;
  cloud.pts = make_map(map_size(state), 0.f, 1);
  StaticTree index(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  auto queries = localizer_queries(map_size(state));
  const float max_m = float(state.range(1));
  std::uint32_t idx[5];
  float d2[5];
  for (auto _ : state) {
    for (const Vec& q : queries) {
      if (max_m == 0.f) {
        index.knnSearch(q.data(), 5, idx, d2);
      } else {
        LimitedKnn result(5, max_m * max_m, idx, d2);
        index.findNeighbors(result, q.data(), nanoflann::SearchParams());
      }
      benchmark::DoNotOptimize(idx);
      benchmark::DoNotOptimize(d2);
    }
  }
  state.SetItemsProcessed(std::int64_t(state.iterations() * kQueries));
}
BENCHMARK(BM_Static_Knn5)
    ->ArgsProduct({kMapSizes, {0, 2}})
    ->ArgNames({"map", "max_m"})
    ->Unit(benchmark::kMicrosecond);

/// The ratio on a shared machine: each iteration runs the 1500 queries on IkdTree and
/// on nanoflann (same map, same limit), alternating, and sums each one's thread CPU
/// time, so a load change hits both alike. ratio = ikd / nanoflann (< 1: ikd faster).
/// grown as for BM_Ikd_Knn5 (nanoflann always gets the built map's points).
void BM_Knn5_IkdOverNanoflann(benchmark::State& state) {
  const std::size_t n = map_size(state);
  const float max_m = float(state.range(1));
  const float max_distance = max_m == 0.f ? std::numeric_limits<float>::infinity() : max_m;
  limo::IkdTree tree;
  Cloud cloud;
  if (state.range(2) == 0) {
    cloud.pts = make_map(n, 0.f, 1);
    tree.build(cloud.pts);
  } else {
    tree = make_steady_map(n, 4);
    cloud.pts = tree.points();
  }
  StaticTree index(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  const auto queries = localizer_queries(n);
  std::vector<limo::Neighbour> nn;
  std::uint32_t idx[5];
  float d2[5];
  double ikd_ms = 0.0, flann_ms = 0.0;
  float checksum = 0.f;
  for (auto _ : state) {
    const double t0 = thread_cpu_ms();
    for (const Vec& q : queries) {
      tree.knn(q, 5, max_distance, nn);
      checksum += nn.empty() ? 0.f : nn.back().squared_distance;
    }
    const double t1 = thread_cpu_ms();
    for (const Vec& q : queries) {
      if (max_m == 0.f) {
        index.knnSearch(q.data(), 5, idx, d2);
        checksum += d2[4];
      } else {
        LimitedKnn result(5, max_m * max_m, idx, d2);
        index.findNeighbors(result, q.data(), nanoflann::SearchParams());
        checksum += result.size() == 0 ? 0.f : d2[result.size() - 1];
      }
    }
    const double t2 = thread_cpu_ms();
    ikd_ms += t1 - t0;
    flann_ms += t2 - t1;
  }
  benchmark::DoNotOptimize(checksum);
  const double iters = double(state.iterations());
  state.counters["ikd_us"] = 1e3 * ikd_ms / iters;
  state.counters["nanoflann_us"] = 1e3 * flann_ms / iters;
  state.counters["ratio"] = ikd_ms / flann_ms;
}
BENCHMARK(BM_Knn5_IkdOverNanoflann)
    ->ArgsProduct({kMapSizes, {0, 2}, {0, 1}})
    ->ArgNames({"map", "max_m", "grown"})
    ->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------- the whole Mapper cycle

/// The car drives 0.25 m per rotation along x (200 rotations: 50 m, so the map stays
/// near its initial size); each update inserts the rotation (downsampled) and deletes
/// outside the local box that follows the car. Reports the per-update and per-insert
/// median / p99 / max (thread CPU time; wall_p99_ms: wall clock, load-dependent) and
/// the time spent in rebuilds. incremental:1 (the default parameters) spreads
/// rebuilds of subtrees >= 8192 points (incremental > 1: that many) over several
/// updates, step_work points of work per update (0: the default 100 k);
/// incremental:0 rebuilds every subtree at once inside the update that needs it.
void BM_Ikd_MovingMap(benchmark::State& state) {
  const std::size_t n = map_size(state);
  const float half = map_side(n) / 2;
  limo::IkdTreeParams params;
  if (state.range(1) == 0) params.incremental_rebuild_size = 0;
  if (state.range(2) > 0) params.rebuild_step_work = std::size_t(state.range(2));
  if (state.range(1) > 1) params.incremental_rebuild_size = std::size_t(state.range(1));
  limo::IkdTree tree(params);
  tree.build(make_map(n, 0.f, 1));
  std::vector<std::vector<Vec>> patterns;
  for (unsigned s = 0; s < 8; ++s) patterns.push_back(make_rotation(0.f, 100 + s));
  std::vector<double> ms, insert_ms, wall_ms;
  std::vector<Vec> rotation(kRotationPoints);
  float car_x = 0.f;
  for (auto _ : state) {
    car_x += 0.25f;
    const auto& pat = patterns[ms.size() % patterns.size()];
    for (std::size_t i = 0; i < pat.size(); ++i) rotation[i] = pat[i] + Vec(car_x, 0.f, 0.f);
    const auto w0 = std::chrono::steady_clock::now();
    const double t0 = thread_cpu_ms();
    tree.insert(rotation);
    const double t1 = thread_cpu_ms();
    tree.remove_outside({Vec(car_x - half, -half, -1.f), Vec(car_x + half, half, 1.f)});
    const double t2 = thread_cpu_ms();
    insert_ms.push_back(t1 - t0);
    ms.push_back(t2 - t0);
    wall_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count());
  }
  const double updates = double(ms.size());
  const auto& st = tree.stats();
  state.counters["p50_ms"] = quantile(ms, 0.5);
  state.counters["p99_ms"] = quantile(ms, 0.99);
  state.counters["max_ms"] = quantile(ms, 1.0);
  state.counters["insert_p50_ms"] = quantile(insert_ms, 0.5);
  state.counters["insert_p99_ms"] = quantile(insert_ms, 0.99);
  state.counters["insert_max_ms"] = quantile(insert_ms, 1.0);
  state.counters["wall_p99_ms"] = quantile(wall_ms, 0.99);
  state.counters["rebuild_ms_per_update"] = 1e3 * st.rebuild_seconds / updates;
  state.counters["largest_sync_rebuild"] = double(st.largest_rebuild);
  state.counters["incremental_rebuilds"] = double(st.incremental_rebuilds);
  state.counters["started_incremental"] = double(st.started_incremental_rebuilds);
  state.counters["superseded_incremental"] = double(st.superseded_incremental_rebuilds);
  state.counters["largest_incremental"] = double(st.largest_incremental_rebuild);
  state.counters["map"] = double(tree.size());
  state.counters["depth"] = double(tree.depth());
}
BENCHMARK(BM_Ikd_MovingMap)
    ->ArgsProduct({kMapSizes, {0, 1}, {0}})
    ->ArgNames({"map", "incremental", "step_work"})
    ->Iterations(200)
    ->Unit(benchmark::kMillisecond);
// The per-update budget of the incremental rebuild and (incremental > 1) the subtree
// size from which rebuilds go the incremental way.
BENCHMARK(BM_Ikd_MovingMap)
    ->ArgsProduct({{100'000, 1'000'000}, {1}, {25'000, 400'000}})
    ->ArgNames({"map", "incremental", "step_work"})
    ->Iterations(200)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Ikd_MovingMap)
    ->ArgsProduct({{100'000, 1'000'000}, {32768}, {0}})
    ->ArgNames({"map", "incremental", "step_work"})
    ->Iterations(200)
    ->Unit(benchmark::kMillisecond);

/// The odometry's use of the map: a LiDAR slice of 1000 points (a 36-degree sector of
/// a 25 m ground disc, the sector turning 36 degrees per slice: a 10 Hz spinning LiDAR
/// cut into 10 ms slices) inserted downsampled every 10 ms while the car drives 0.2 m
/// (20 m/s) along x, with the Mapper's local box (100 m half side, moved when the car
/// is 20 m from a side). About half the points fall in new voxels, so the tree grows
/// at its front and partial rebuilds follow it. After 100 m of warm-up, reports the
/// thread CPU time per update and per added point, and the point slots rebuilt (at
/// once and incrementally) per added point.
void BM_Ikd_OdometrySlices(benchmark::State& state) {
  limo::IkdTree tree;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<Vec> slice(1000);
  Vec box_min = Vec::Zero(), box_max = Vec::Zero();
  bool box_set = false;
  long step = 0;
  std::size_t added = 0;
  std::vector<double> ms;
  const auto update = [&](bool timed) {
    const float car_x = 0.2f * float(step);
    const float a0 = 0.6283185f * float(step % 10);
    for (Vec& p : slice) {
      const float r = kRotationRadius * std::sqrt(u(rng)), t = a0 + 0.6283185f * u(rng);
      p = Vec(car_x + r * std::cos(t), r * std::sin(t), 0.1f * u(rng));
    }
    ++step;
    const double t0 = thread_cpu_ms();
    const Vec car(car_x, 0.f, 0.f);
    if (!box_set || ((car - box_min).array() < 20.f).any() ||
        ((box_max - car).array() < 20.f).any()) {
      box_min = car - Vec::Constant(100.f);
      box_max = car + Vec::Constant(100.f);
      if (box_set) tree.remove_outside({box_min, box_max});
      box_set = true;
    }
    const std::size_t n = tree.insert(slice);
    if (timed) {
      ms.push_back(thread_cpu_ms() - t0);
      added += n;
    }
  };
  for (int i = 0; i < 500; ++i) update(false);
  const limo::IkdTreeStats before = tree.stats();
  for (auto _ : state) update(true);
  const limo::IkdTreeStats& after = tree.stats();
  double total = 0.0;
  for (double m : ms) total += m;
  const double slots = double(after.rebuilt_nodes - before.rebuilt_nodes) +
                       double(after.incremental_rebuilt_nodes - before.incremental_rebuilt_nodes);
  state.counters["mean_ms"] = total / double(ms.size());
  state.counters["p50_ms"] = quantile(ms, 0.5);
  state.counters["p99_ms"] = quantile(ms, 0.99);
  state.counters["us_per_added"] = 1e3 * total / double(added);
  state.counters["added_per_update"] = double(added) / double(ms.size());
  state.counters["rebuilt_slots_per_added"] = slots / double(added);
  state.counters["map"] = double(tree.size());
}
BENCHMARK(BM_Ikd_OdometrySlices)->Iterations(3000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
