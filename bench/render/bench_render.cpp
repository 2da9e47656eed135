// Off-screen frame time (OSMesa/llvmpipe): the demo scene at several sizes, with a point
// cloud overlay of N points drawn through vertex arrays.
//   bench_render --benchmark_filter=... (args: width, height, points)

#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>

#include "demo_scene.hpp"
#include "limo/sim/render/offscreen_renderer.hpp"

using namespace limo::sim::render;

static void BM_RenderFrame(benchmark::State& state) {
  const int width = int(state.range(0));
  const int height = int(state.range(1));
  const int points = int(state.range(2));
  mjModel* m = demo::load_scene();
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  OffscreenRenderer renderer(m, width, height);
  Overlays ov;
  PointCloud cloud;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-15.0F, 15.0F);
  for (int i = 0; i < points; ++i) {
    cloud.points.emplace_back(u(rng), u(rng), 0.05F);
    cloud.colors.push_back(colormap(ColorMap::kTurbo, double(i) / std::max(points, 1)));
  }
  ov.clouds.push_back(std::move(cloud));
  FreeCamera cam;
  cam.distance = 25;
  cam.elevation = -0.6;
  for (auto _ : state) {
    Image img = renderer.render(d, cam, ov);
    benchmark::DoNotOptimize(img.rgb.data());
  }
  state.counters["points"] = points;
  mj_deleteData(d);
  mj_deleteModel(m);
}
BENCHMARK(BM_RenderFrame)
    ->Args({640, 360, 0})
    ->Args({1280, 720, 0})
    ->Args({1280, 720, 100000})
    ->Args({1280, 720, 300000})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);
