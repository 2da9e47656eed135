#include "limo/sim/render/camera.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace limo::sim::render {
namespace {

// Near/far planes that keep everything within `radius` of the look-at point, with good
// depth precision (near plane as far out as possible).
void set_clip(GlCamera& cam, double distance, double radius) {
  cam.near = std::max(0.01, std::min(0.5 * distance, distance - 2.0 * radius));
  cam.far = distance + 4.0 * radius + 100.0;
}

GlCamera look_at(const Eigen::Vector3d& position, const Eigen::Vector3d& target,
                 const Eigen::Vector3d& up_hint, double fovy) {
  GlCamera cam;
  cam.position = position;
  cam.forward = (target - position).normalized();
  Eigen::Vector3d up = up_hint - up_hint.dot(cam.forward) * cam.forward;
  if (up.norm() < 1e-9) {  // looking along the hint: any perpendicular will do
    up = cam.forward.unitOrthogonal();
  }
  cam.up = up.normalized();
  cam.fovy = fovy;
  return cam;
}

GlCamera resolve(const TopCamera& s, double aspect) {
  if (!(s.box_max.array() >= s.box_min.array()).all()) {
    throw std::invalid_argument("TopCamera: box_max must be >= box_min on every axis");
  }
  const Eigen::Vector3d centre = 0.5 * (s.box_min + s.box_max);
  const double half_x = 0.5 * (s.box_max.x() - s.box_min.x()) * (1.0 + 2.0 * s.margin);
  const double half_y = 0.5 * (s.box_max.y() - s.box_min.y()) * (1.0 + 2.0 * s.margin);
  // Fit the larger of the two half extents (in vertical image units) at the box top.
  const double half_view = std::max({half_y, half_x / aspect, 0.1});
  const double height_above_top = half_view / std::tan(0.5 * s.fovy);
  const Eigen::Vector3d eye(centre.x(), centre.y(), s.box_max.z() + height_above_top);
  GlCamera cam = look_at(eye, Eigen::Vector3d(centre.x(), centre.y(), s.box_min.z()),
                         Eigen::Vector3d::UnitY(), s.fovy);
  const double radius = 0.5 * (s.box_max - s.box_min).norm();
  set_clip(cam, height_above_top + 0.5 * (s.box_max.z() - s.box_min.z()), radius);
  return cam;
}

GlCamera resolve(const ChaseCamera& s) {
  const Eigen::Vector3d heading(std::cos(s.yaw), std::sin(s.yaw), 0.0);
  const Eigen::Vector3d eye = s.target - s.back * heading + s.height * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d ahead = s.target + s.look_ahead * heading;
  GlCamera cam = look_at(eye, ahead, Eigen::Vector3d::UnitZ(), s.fovy);
  cam.near = 0.05;
  cam.far = 400.0;
  return cam;
}

GlCamera resolve(const FreeCamera& s) {
  if (!(s.distance > 0.0)) {
    throw std::invalid_argument("FreeCamera: distance must be > 0");
  }
  const Eigen::Vector3d forward(std::cos(s.elevation) * std::cos(s.azimuth),
                                std::cos(s.elevation) * std::sin(s.azimuth), std::sin(s.elevation));
  GlCamera cam =
      look_at(s.lookat - s.distance * forward, s.lookat, Eigen::Vector3d::UnitZ(), s.fovy);
  cam.near = std::max(0.01, 0.01 * s.distance);
  cam.far = 50.0 * s.distance + 200.0;
  return cam;
}

}  // namespace

Eigen::Matrix4d GlCamera::view_matrix() const {
  const Eigen::Vector3d f = forward.normalized();
  const Eigen::Vector3d s = f.cross(up).normalized();  // camera right
  const Eigen::Vector3d u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(position);
  m(1, 3) = -u.dot(position);
  m(2, 3) = f.dot(position);
  return m;
}

// glFrustum with symmetric bounds: top = near tan(fovy / 2), right = aspect * top.
Eigen::Matrix4d GlCamera::projection_matrix(double aspect) const {
  const double top = near * std::tan(0.5 * fovy);
  const double right = aspect * top;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = near / right;
  p(1, 1) = near / top;
  p(2, 2) = -(far + near) / (far - near);
  p(2, 3) = -2.0 * far * near / (far - near);
  p(3, 2) = -1.0;
  return p;
}

GlCamera resolve_camera(const CameraSpec& spec, double aspect) {
  if (!(aspect > 0.0) || !std::isfinite(aspect)) {
    throw std::invalid_argument("resolve_camera: aspect must be a positive number");
  }
  return std::visit(
      [aspect](const auto& s) -> GlCamera {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, TopCamera>) {
          return resolve(s, aspect);
        } else {
          return resolve(s);
        }
      },
      spec);
}

Projection project(const GlCamera& camera, int width, int height, const Eigen::Vector3d& p_world) {
  const Eigen::Vector4d clip = camera.projection_matrix(double(width) / double(height)) *
                               camera.view_matrix() * p_world.homogeneous();
  Projection out;
  if (clip.w() <= 0.0) {
    return out;
  }
  const double ndc_x = clip.x() / clip.w();
  const double ndc_y = clip.y() / clip.w();
  out.x = 0.5 * (ndc_x + 1.0) * width;
  out.y = 0.5 * (1.0 - ndc_y) * height;
  out.visible = out.x >= 0.0 && out.y >= 0.0 && out.x < width && out.y < height;
  return out;
}

}  // namespace limo::sim::render
