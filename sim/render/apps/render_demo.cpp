// Renders the demo scene off-screen: top view, chase view and a free view, each with the
// car's trajectory, the latest ray-cast scan and markers, written as PNGs to OUT_DIR.
//   limo_render_demo [OUT_DIR] [--width W] [--height H]

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "demo_scene.hpp"
#include "limo/sim/render/offscreen_renderer.hpp"

using namespace limo::sim::render;

int main(int argc, char** argv) {
  std::filesystem::path out = ".";
  int width = 1280;
  int height = 720;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--width" && i + 1 < argc) {
      width = std::stoi(argv[++i]);
    } else if (arg == "--height" && i + 1 < argc) {
      height = std::stoi(argv[++i]);
    } else if (!arg.empty() && arg[0] != '-') {
      out = arg;
    } else {
      std::cerr << "usage: limo_render_demo [OUT_DIR] [--width W] [--height H]\n";
      return 2;
    }
  }
  try {
    std::filesystem::create_directories(out);
    mjModel* m = demo::load_scene();
    mjData* d = mj_makeData(m);
    Polyline trajectory;
    trajectory.color = {1.0F, 0.0F, 1.0F, 1.0F};
    const int car = mj_name2id(m, mjOBJ_BODY, "car");
    while (d->time < 9.0) {
      demo::drive_car(m, d);
      mj_step(m, d);
      if (int(d->time / m->opt.timestep) % 25 == 0) {
        trajectory.points.emplace_back(float(d->xpos[3 * car]), float(d->xpos[3 * car + 1]), 0.05F);
      }
    }
    Overlays overlays;
    overlays.clouds.push_back(demo::scan_from_car(m, d));
    overlays.polylines.push_back(trajectory);
    overlays.markers.push_back({trajectory.points.front(), {0.0F, 1.0F, 1.0F, 1.0F}, 12.0F});

    OffscreenRenderer renderer(m, width, height);
    const mjtNum* p = d->xpos + 3 * car;
    const mjtNum* R = d->xmat + 9 * car;
    ChaseCamera chase;
    chase.target = {p[0], p[1], p[2]};
    chase.yaw = std::atan2(R[3], R[0]);
    TopCamera top;
    top.box_min = {-10, -10, 0};
    top.box_max = {10, 10, 1.5};
    FreeCamera free;
    free.distance = 25;
    free.azimuth = -2.2;
    free.elevation = -0.6;
    const std::pair<const char*, CameraSpec> views[] = {
        {"top.png", top}, {"chase.png", chase}, {"free.png", free}};
    for (const auto& [name, camera] : views) {
      const auto t0 = std::chrono::steady_clock::now();
      const Image image = renderer.render(d, camera, overlays);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      save_png(out / name, image);
      std::printf("%s  %dx%d  %.1f ms\n", (out / name).c_str(), width, height, ms);
    }
    mj_deleteData(d);
    mj_deleteModel(m);
  } catch (const std::exception& e) {
    std::cerr << "limo_render_demo: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
