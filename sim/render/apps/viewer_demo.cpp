// The demo scene in the live window: the car drives a circle, its ray-cast scan and
// trajectory are drawn as they arrive.
//   limo_viewer_demo [--frames N] [--screenshot FILE] [--mode chase|top|free] [--width W]
//                    [--height H]
// --frames N closes the window after N frames (headless checks under xvfb-run).

#include <iostream>
#include <string>

#include "demo_scene.hpp"
#include "limo/sim/render/viewer.hpp"

using namespace limo::sim::render;

int main(int argc, char** argv) {
  int frames = -1;
  std::string screenshot;
  int width = 1280;
  int height = 720;
  CameraMode mode = CameraMode::kChase;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--frames" && i + 1 < argc) {
      frames = std::stoi(argv[++i]);
    } else if (arg == "--width" && i + 1 < argc) {
      width = std::stoi(argv[++i]);
    } else if (arg == "--height" && i + 1 < argc) {
      height = std::stoi(argv[++i]);
    } else if (arg == "--screenshot" && i + 1 < argc) {
      screenshot = argv[++i];
    } else if (arg == "--mode" && i + 1 < argc) {
      const std::string m = argv[++i];
      if (m == "chase") {
        mode = CameraMode::kChase;
      } else if (m == "top") {
        mode = CameraMode::kTop;
      } else if (m == "free") {
        mode = CameraMode::kFree;
      } else {
        std::cerr << "limo_viewer_demo: --mode must be chase, top or free (got '" << m << "')\n";
        return 2;
      }
    } else {
      std::cerr << "usage: limo_viewer_demo [--frames N] [--screenshot FILE] "
                   "[--mode chase|top|free] [--width W] [--height H]\n";
      return 2;
    }
  }
  try {
    mjModel* m = demo::load_scene();
    mjData* d = mj_makeData(m);
    ViewerConfig cfg;
    cfg.mode = mode;
    cfg.width = width;
    cfg.height = height;
    cfg.chase_body = mj_name2id(m, mjOBJ_BODY, "car");
    cfg.vsync = frames < 0;
    cfg.free.distance = 25;
    cfg.free.azimuth = -2.2;
    cfg.free.elevation = -0.6;
    cfg.top_from_model = false;
    cfg.top.box_min = {-10, -10, 0};
    cfg.top.box_max = {10, 10, 1.5};
    Viewer viewer(m, cfg);
    viewer.set_capture(!screenshot.empty());

    Overlays overlays;
    overlays.polylines.push_back({{}, {1.0F, 0.0F, 1.0F, 1.0F}, 3.0F, false});
    overlays.clouds.emplace_back();
    // Headless runs advance a fixed 1/30 s per frame so the screenshot shows motion.
    const double steps_per_frame = (1.0 / 30.0) / m->opt.timestep;
    const int car = cfg.chase_body;
    int frame = 0;
    while (viewer.frame(d, overlays)) {
      const int steps = frames >= 0 ? int(steps_per_frame) : viewer.steps_to_take(steps_per_frame);
      for (int i = 0; i < steps; ++i) {
        demo::drive_car(m, d);
        mj_step(m, d);
      }
      if (steps > 0) {
        overlays.polylines[0].points.emplace_back(float(d->xpos[3 * car]),
                                                  float(d->xpos[3 * car + 1]), 0.05F);
        overlays.clouds[0] = demo::scan_from_car(m, d);
      }
      if (frames >= 0 && ++frame >= frames) {
        break;
      }
    }
    if (!screenshot.empty()) {
      save_png(screenshot, viewer.screenshot());
      std::cout << "wrote " << screenshot << " after " << frame << " frames\n";
    }
    mj_deleteData(d);
    mj_deleteModel(m);
  } catch (const std::exception& e) {
    std::cerr << "limo_viewer_demo: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
