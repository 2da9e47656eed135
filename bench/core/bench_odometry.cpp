// Time per update of the whole pipeline at Δt = 10 ms on a synthetic 32-beam, 10 Hz stream
// (the aggressive run of the core tests), and the real-time factor on one core.
// The sensor data are generated before timing; only Odometry::add/step are timed.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <vector>

#include "limo/odometry.hpp"
#include "synthetic.hpp"

namespace {

using namespace limo::synthetic;

struct Stream {
  std::vector<std::vector<limo::ImuSample>> imu;  // per 10 ms chunk
  std::vector<std::vector<limo::Point>> points;   // per 10 ms chunk
  double duration = 0;
};

const Stream& stream() {
  static const Stream s = [] {
    Stream out;
    out.duration = 12.0;
    const Trajectory traj = racing_trajectory();
    const Scene scene = racing_scene();
    const SpinningLidar lidar;
    Eigen::Isometry3d T_il = Eigen::Isometry3d::Identity();
    T_il.translation() = Eigen::Vector3d(0.3, 0.0, 0.5);
    const std::vector<limo::ImuSample> imu =
        imu_stream(traj, 0.0, out.duration, 400.0, 0.02, 0.002);
    std::size_t k = 0;
    for (double t = 0.0; t < out.duration - 1e-9; t += 0.01) {
      std::vector<limo::ImuSample> chunk;
      while (k < imu.size() && imu[k].t <= t + 0.01) chunk.push_back(imu[k++]);
      out.imu.push_back(std::move(chunk));
      out.points.push_back(lidar.scan(scene, traj, T_il, t, t + 0.01));
    }
    return out;
  }();
  return s;
}

void BM_OdometryUpdate(benchmark::State& state) {
  const Stream& s = stream();
  limo::Params params;
  params.odometry.dt_schedule.clear();
  params.odometry.final_dt = 0.01;
  limo::SensorSetup sensors;
  sensors.p_imu_lidar = Eigen::Vector3d(0.3, 0.0, 0.5);
  params.localizer.estimate_extrinsics = state.range(0) != 0;
  params.preprocess.max_points = int(state.range(1));
  params.localizer.rematch_distance = 1e-3 * double(state.range(2));
  params.mapper.voxel = 1e-3 * double(state.range(3));
  params.mapper.backend =
      state.range(4) != 0 ? limo::MapBackend::kVoxelHash : limo::MapBackend::kIkdTree;
  params.mapper.hash_search_rings = std::max(1, int(state.range(4)));
  params.fused_map.enabled = state.range(5) != 0;
  params.dynamic.mode =
      state.range(6) != 0 ? limo::DynamicParams::Mode::kDetect : limo::DynamicParams::Mode::kOff;
  std::vector<double> per_update_ms;
  double total_s = 0, cpu_s = 0;
  limo::StageSeconds stages;
  limo::OdometryDiagnostics diag;
  for (auto _ : state) {
    const std::clock_t c0 = std::clock();
    limo::Odometry odom(params, sensors);
    per_update_ms.clear();
    total_s = 0;
    for (std::size_t i = 0; i < s.imu.size(); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      for (const limo::ImuSample& u : s.imu[i]) odom.add(u);
      odom.add(s.points[i]);
      const std::vector<limo::State> out = odom.step();
      const double dt =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      total_s += dt;
      if (!out.empty()) per_update_ms.push_back(1e3 * dt / double(out.size()));
      benchmark::DoNotOptimize(out.data());
    }
    cpu_s = double(std::clock() - c0) / CLOCKS_PER_SEC;
    diag = odom.diagnostics();
    stages = diag.stage_s;
  }
  std::sort(per_update_ms.begin(), per_update_ms.end());
  const auto pct = [&](double q) {
    return per_update_ms.empty() ? 0.0
                                 : per_update_ms[std::size_t(q * double(per_update_ms.size() - 1))];
  };
  state.counters["update_ms_p50"] = pct(0.5);
  state.counters["update_ms_p99"] = pct(0.99);
  state.counters["realtime_factor_wall"] = s.duration / total_s;
  state.counters["realtime_factor_cpu"] = s.duration / cpu_s;
  state.counters["cpu_ms_per_rotation"] = 1e3 * cpu_s / (s.duration / 0.1);  // 10 Hz stream
  state.counters["updates"] = double(per_update_ms.size());
  // Where the time goes: each stage's share of the per-update time, ms per update.
  const double per = 1e3 / std::max<double>(1.0, double(per_update_ms.size()));
  state.counters["predict_ms"] = per * stages.predict;
  state.counters["compensate_ms"] = per * stages.compensate;
  state.counters["localize_ms"] = per * stages.localize;
  state.counters["map_ms"] = per * stages.map;
  state.counters["other_ms"] = per * stages.other;
  // The Localizer's work: iterations and neighbour searches per update and per point.
  const double updates = std::max<double>(1.0, double(diag.updates));
  state.counters["iterations"] = double(diag.iterations) / updates;
  state.counters["searches_per_point"] =
      double(diag.neighbour_searches) / std::max<double>(1.0, double(diag.points_localized));
}
// Args: estimate extrinsics (0/1), max points per update (0 = all after the 0.5 m voxel filter),
// rematch distance in mm (0 = neighbours searched at every iteration), map voxel in mm, map
// backend (0 = ikd_tree, r >= 1 = voxel_hash searching r shells of cells), the fused map (the
// map as a product, fused_map.hpp: 1 = on, the default; 0 = off), the dynamic-point filter
// (dynamic_filter.hpp: 0 = off, the default; 1 = detect: its cost, on a stream with nothing
// moving). The first four are
// the defaults but one; the rest trade accuracy for speed; the voxel-hash rows repeat a row
// above on the other backend.
BENCHMARK(BM_OdometryUpdate)
    ->Args({1, 0, 20, 150, 0, 1, 0})  // the defaults
    ->Args({1, 0, 20, 150, 0, 0, 0})  // the defaults without the fused map (the product)
    ->Args({1, 0, 20, 150, 0, 1, 1})  // the defaults with the dynamic-point filter
    ->Args({0, 0, 20, 150, 0, 1, 0})
    ->Args({1, 0, 0, 150, 0, 1, 0})
    ->Args({1, 0, 20, 200, 0, 1, 0})  // the original's map voxel
    ->Args({1, 200, 20, 150, 0, 1, 0})
    ->Args({1, 100, 20, 150, 0, 1, 0})
    ->Args({1, 100, 20, 200, 0, 1, 0})
    ->Args({1, 0, 20, 150, 1, 1, 0})  // the defaults on the voxel hash
    ->Args({1, 0, 20, 150, 3, 1, 0})
    ->Args({1, 0, 0, 150, 1, 1, 0})
    ->Args({1, 100, 20, 150, 1, 1, 0})
    ->Args({1, 100, 20, 150, 1, 0, 0})
    ->Args({1, 100, 20, 150, 3, 1, 0})
    ->ArgNames({"extrinsics", "max_points", "rematch_mm", "map_voxel_mm", "backend", "fused",
                "dynamic"})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
