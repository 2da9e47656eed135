#pragma once
// Live GLFW window showing a MuJoCo scene plus overlays (LiDAR points as they arrive, map
// points, trajectories).
//
// Keys: space pause/resume, right arrow single step (while paused), +/- speed x2 / /2,
// c cycle camera (chase -> top -> free), Esc/q close. Mouse (free camera): left drag orbits,
// right drag pans, wheel zooms.
//
// Run loop (the harness owns the simulation; the viewer only draws and reports input):
//
//   Viewer viewer(model, cfg);
//   while (viewer.frame(data, overlays)) {
//     for (int i = 0; i < viewer.steps_to_take(frame_dt / model->opt.timestep); ++i) step();
//   }

#include <mujoco/mujoco.h>

#include <filesystem>
#include <memory>
#include <string>

#include "limo/sim/render/camera.hpp"
#include "limo/sim/render/image.hpp"
#include "limo/sim/render/overlays.hpp"

namespace limo::sim::render {

enum class CameraMode { kChase, kTop, kFree };

/// Human-readable name ("chase", "top", "free").
const char* to_string(CameraMode mode);

struct ViewerConfig {
  int width = 1280;  ///< window width [px]
  int height = 720;  ///< window height [px]
  std::string title = "limo-velo-sim";
  CameraMode mode = CameraMode::kChase;  ///< initial camera
  int chase_body = -1;                   ///< body id the chase camera follows (-1: world origin)
  TopCamera top;                         ///< top view box; default: the model's extent
  bool top_from_model = true;            ///< true: fit `top` to the model's statistics at start
  FreeCamera free;                       ///< initial free camera
  ChaseCamera chase;                     ///< chase offsets (target/yaw are taken from the body)
  double speed = 1.0;                    ///< initial simulation speed, x real time [-]
  bool start_paused = false;             ///< start with the simulation paused
  bool vsync = true;                     ///< wait for the display refresh in swap
  bool show_group[6] = {true, true, true, true, false, false};  ///< visible geom groups (3: actors)
};

class Viewer {
 public:
  /// Opens the window (needs a display; under CI use xvfb-run). Throws std::runtime_error
  /// when GLFW cannot initialise or open a window. `model` must outlive the viewer.
  Viewer(const mjModel* model, ViewerConfig config = {});
  ~Viewer();
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  /// Draws one frame of `data` with `overlays`, shows it and handles input.
  /// Returns false once the window has been closed (the caller ends its loop).
  bool frame(const mjData* data, const Overlays& overlays = {});

  /// Physics steps the caller should take now for `steps_per_frame` steps of real time:
  /// scaled by the speed while running, the pending single steps while paused.
  int steps_to_take(double steps_per_frame);

  bool paused() const { return paused_; }
  double speed() const { return speed_; }
  CameraMode mode() const { return mode_; }
  void set_mode(CameraMode mode) { mode_ = mode; }
  /// The camera used for the last frame.
  const GlCamera& last_camera() const { return last_camera_; }

  /// The last frame as shown (top-down RGB).
  Image screenshot() const { return last_frame_; }
  /// Keep a copy of every frame for screenshot() (costs a read-back per frame).
  void set_capture(bool capture) { capture_ = capture; }

  void request_close();

  /// Acts as if `glfw_key` (a GLFW_KEY_* code) was pressed: scripted control and tests.
  void press_key(int glfw_key) { on_key(glfw_key, /*GLFW_PRESS*/ 1); }

 private:
  struct Window;  // GLFW window + MuJoCo scene/context
  CameraSpec current_camera(const mjData* data) const;
  void on_key(int key, int action);
  void on_mouse_move(double x, double y);
  void on_scroll(double dy);

  std::unique_ptr<Window> win_;
  const mjModel* model_;
  ViewerConfig config_;
  CameraMode mode_;
  bool paused_;
  double speed_;
  int pending_steps_ = 0;
  double step_credit_ = 0.0;
  bool capture_ = false;
  Image last_frame_;
  GlCamera last_camera_;
  FreeCamera free_;
  double mouse_x_ = 0.0, mouse_y_ = 0.0;
  bool left_down_ = false, right_down_ = false;

  friend struct ViewerCallbacks;
};

}  // namespace limo::sim::render
