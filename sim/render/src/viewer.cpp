#include "limo/sim/render/viewer.hpp"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "limo/sim/render/overlay_painter.hpp"
#include "limo/sim/render/scene_camera.hpp"

namespace limo::sim::render {

const char* to_string(CameraMode mode) {
  switch (mode) {
    case CameraMode::kChase:
      return "chase";
    case CameraMode::kTop:
      return "top";
    case CameraMode::kFree:
      return "free";
  }
  return "?";
}

struct Viewer::Window {
  GLFWwindow* window = nullptr;
  mjvScene scene{};
  mjvOption option{};
  mjrContext gpu{};
  std::unique_ptr<OverlayPainter> painter;

  ~Window() {
    if (window != nullptr) {
      glfwMakeContextCurrent(window);
      painter.reset();
      mjr_freeContext(&gpu);
      glfwMakeContextCurrent(nullptr);
      glfwDestroyWindow(window);
    }
    mjv_freeScene(&scene);
    glfwTerminate();
  }
};

// GLFW's C callbacks find the Viewer through the window's user pointer.
struct ViewerCallbacks {
  static Viewer& self(GLFWwindow* w) { return *static_cast<Viewer*>(glfwGetWindowUserPointer(w)); }
  static void key(GLFWwindow* w, int key, int, int action, int) { self(w).on_key(key, action); }
  static void button(GLFWwindow* w, int button, int action, int) {
    Viewer& v = self(w);
    const bool down = action == GLFW_PRESS;
    if (button == GLFW_MOUSE_BUTTON_LEFT) v.left_down_ = down;
    if (button == GLFW_MOUSE_BUTTON_RIGHT) v.right_down_ = down;
    glfwGetCursorPos(w, &v.mouse_x_, &v.mouse_y_);
  }
  static void move(GLFWwindow* w, double x, double y) { self(w).on_mouse_move(x, y); }
  static void scroll(GLFWwindow* w, double, double dy) { self(w).on_scroll(dy); }
};

namespace {
void* glfw_proc(const char* name) {
  return reinterpret_cast<void*>(glfwGetProcAddress(name));
}

std::string glfw_error() {
  const char* description = nullptr;
  glfwGetError(&description);
  return description != nullptr ? description : "unknown error";
}
}  // namespace

Viewer::Viewer(const mjModel* model, ViewerConfig config)
    : win_(nullptr),
      model_(model),
      config_(std::move(config)),
      mode_(config_.mode),
      paused_(config_.start_paused),
      speed_(config_.speed),
      free_(config_.free) {
  if (model_ == nullptr) {
    throw std::invalid_argument("Viewer: model is null");
  }
  if (config_.width <= 0 || config_.height <= 0) {
    throw std::invalid_argument("Viewer: window size must be positive");
  }
  if (!(speed_ > 0.0)) {
    throw std::invalid_argument("Viewer: speed must be > 0");
  }
  if (config_.top_from_model) {
    const double e = model_->stat.extent;
    const Eigen::Vector3d c(model_->stat.center[0], model_->stat.center[1], model_->stat.center[2]);
    config_.top.box_min = c - Eigen::Vector3d(e, e, e) * 0.5;
    config_.top.box_max = c + Eigen::Vector3d(e, e, e) * 0.5;
  }
  if (!glfwInit()) {
    throw std::runtime_error("Viewer: glfwInit failed (no display? try xvfb-run -a): " +
                             glfw_error());
  }
  win_ = std::make_unique<Window>();
  glfwWindowHint(GLFW_SAMPLES, 4);
  win_->window =
      glfwCreateWindow(config_.width, config_.height, config_.title.c_str(), nullptr, nullptr);
  if (win_->window == nullptr) {
    const std::string why = glfw_error();
    win_.reset();
    throw std::runtime_error("Viewer: cannot open a window: " + why);
  }
  glfwMakeContextCurrent(win_->window);
  glfwSwapInterval(config_.vsync ? 1 : 0);
  glfwSetWindowUserPointer(win_->window, this);
  glfwSetKeyCallback(win_->window, ViewerCallbacks::key);
  glfwSetMouseButtonCallback(win_->window, ViewerCallbacks::button);
  glfwSetCursorPosCallback(win_->window, ViewerCallbacks::move);
  glfwSetScrollCallback(win_->window, ViewerCallbacks::scroll);

  mjv_defaultScene(&win_->scene);
  mjv_makeScene(model_, &win_->scene, model_->ngeom + 2000);
  set_visible_groups(win_->option, config_.show_group);
  mjr_defaultContext(&win_->gpu);
  mjr_makeContext(model_, &win_->gpu, mjFONTSCALE_150);
  win_->painter = std::make_unique<OverlayPainter>(glfw_proc);
  glfwMakeContextCurrent(nullptr);
}

Viewer::~Viewer() = default;

void Viewer::request_close() {
  glfwSetWindowShouldClose(win_->window, GLFW_TRUE);
}

CameraSpec Viewer::current_camera(const mjData* data) const {
  switch (mode_) {
    case CameraMode::kTop:
      return config_.top;
    case CameraMode::kFree:
      return free_;
    case CameraMode::kChase:
      break;
  }
  ChaseCamera chase = config_.chase;
  chase.target.setZero();
  chase.yaw = 0.0;
  if (config_.chase_body >= 0 && config_.chase_body < model_->nbody) {
    const mjtNum* p = data->xpos + 3 * config_.chase_body;
    const mjtNum* R = data->xmat + 9 * config_.chase_body;  // row-major body-to-world
    chase.target = Eigen::Vector3d(p[0], p[1], p[2]);
    chase.yaw = std::atan2(R[3], R[0]);  // heading of the body's x axis
  }
  return chase;
}

bool Viewer::frame(const mjData* data, const Overlays& overlays) {
  if (data == nullptr) {
    throw std::invalid_argument("Viewer::frame: data is null");
  }
  GLFWwindow* w = win_->window;
  if (glfwWindowShouldClose(w)) {
    return false;
  }
  glfwMakeContextCurrent(w);
  int width = 0;
  int height = 0;
  glfwGetFramebufferSize(w, &width, &height);
  if (width > 0 && height > 0) {
    last_camera_ = resolve_camera(current_camera(data), double(width) / double(height));
    mjvCamera unused;
    mjv_defaultCamera(&unused);
    // mjv_updateScene only reads data (its signature predates const-correctness).
    mjv_updateScene(model_, const_cast<mjData*>(data), &win_->option, nullptr, &unused, mjCAT_ALL,
                    &win_->scene);
    apply_camera(last_camera_, win_->scene);
    const mjrRect viewport{0, 0, width, height};
    mjr_setBuffer(mjFB_WINDOW, &win_->gpu);
    mjr_render(viewport, &win_->scene, &win_->gpu);
    win_->painter->draw(last_camera_, width, height, overlays);

    const std::string status = std::string(paused_ ? "paused" : "running") + "  x" +
                               std::to_string(speed_).substr(0, 5) + "  camera " +
                               to_string(mode_) + "  t " + std::to_string(data->time);
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, status.c_str(), nullptr, &win_->gpu);

    if (capture_) {
      std::vector<unsigned char> bottom_up(std::size_t(width) * std::size_t(height) * 3);
      mjr_readPixels(bottom_up.data(), nullptr, viewport, &win_->gpu);
      last_frame_ = Image(width, height);
      const std::size_t row = std::size_t(width) * 3;
      for (int y = 0; y < height; ++y) {
        std::copy_n(bottom_up.data() + std::size_t(height - 1 - y) * row, row,
                    last_frame_.rgb.data() + std::size_t(y) * row);
      }
    }
  }
  glfwSwapBuffers(w);
  glfwMakeContextCurrent(nullptr);  // leave no context current (OSMesa may render next)
  glfwPollEvents();
  return !glfwWindowShouldClose(w);
}

int Viewer::steps_to_take(double steps_per_frame) {
  if (paused_) {
    const int n = pending_steps_;
    pending_steps_ = 0;
    return n;
  }
  step_credit_ += std::max(0.0, steps_per_frame) * speed_;
  const int n = int(std::floor(step_credit_));
  step_credit_ -= n;
  return n;
}

void Viewer::on_key(int key, int action) {
  if (action != GLFW_PRESS && action != GLFW_REPEAT) {
    return;
  }
  switch (key) {
    case GLFW_KEY_SPACE:
      paused_ = !paused_;
      break;
    case GLFW_KEY_RIGHT:
      if (paused_) ++pending_steps_;
      break;
    case GLFW_KEY_EQUAL:  // '+' shares the key with '=' on most layouts
    case GLFW_KEY_KP_ADD:
      speed_ = std::min(speed_ * 2.0, 64.0);
      break;
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT:
      speed_ = std::max(speed_ / 2.0, 1.0 / 64.0);
      break;
    case GLFW_KEY_C:
      mode_ = mode_ == CameraMode::kChase ? CameraMode::kTop
              : mode_ == CameraMode::kTop ? CameraMode::kFree
                                          : CameraMode::kChase;
      break;
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q:
      request_close();
      break;
    default:
      break;
  }
}

void Viewer::on_mouse_move(double x, double y) {
  const double dx = x - mouse_x_;
  const double dy = y - mouse_y_;
  mouse_x_ = x;
  mouse_y_ = y;
  if (mode_ != CameraMode::kFree) {
    return;
  }
  if (left_down_) {  // orbit
    free_.azimuth -= 0.005 * dx;
    free_.elevation = std::clamp(free_.elevation - 0.005 * dy, -1.55, 1.55);
  } else if (right_down_) {  // pan in the ground plane
    const double k = 0.002 * free_.distance;
    const Eigen::Vector3d right(std::sin(free_.azimuth), -std::cos(free_.azimuth), 0.0);
    const Eigen::Vector3d ahead(std::cos(free_.azimuth), std::sin(free_.azimuth), 0.0);
    free_.lookat += k * (-dx * right + dy * ahead);
  }
}

void Viewer::on_scroll(double dy) {
  if (mode_ == CameraMode::kFree) {
    free_.distance = std::clamp(free_.distance * std::pow(0.9, dy), 0.5, 5000.0);
  }
}

}  // namespace limo::sim::render
