#include "limo/sim/render/run_renders.hpp"

#include <cstdio>
#include <limits>
#include <stdexcept>

#include "limo/sim/render/colormap.hpp"

namespace limo::sim::render {
namespace {

Polyline path_line(const std::vector<Eigen::Vector3f>& path, Rgba color, double z, float width) {
  Polyline line;
  line.color = color;
  line.width_px = width;
  line.points.reserve(path.size());
  for (const auto& p : path) {
    line.points.emplace_back(p.x(), p.y(), float(z));
  }
  return line;
}

TopCamera fit_top(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b) {
  const auto& pts = a.empty() ? b : a;
  TopCamera top;
  if (pts.empty()) {
    return top;
  }
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const auto& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  top.box_min = lo.cast<double>() - Eigen::Vector3d(3, 3, 0);  // room for cones beside a path
  top.box_max = hi.cast<double>() + Eigen::Vector3d(3, 3, 0);
  top.box_min.z() = std::min(top.box_min.z(), 0.0);
  top.box_max.z() = std::max(top.box_max.z(), 0.5);
  return top;
}

}  // namespace

std::vector<std::string> write_run_renders(OffscreenRenderer& renderer, const mjData* data,
                                           const RunRenderInputs& in,
                                           const std::filesystem::path& dir) {
  if (!in.map_distance.empty() && in.map_distance.size() != in.map_points.size()) {
    throw std::invalid_argument("write_run_renders: map_distance has " +
                                std::to_string(in.map_distance.size()) + " values for " +
                                std::to_string(in.map_points.size()) + " map points");
  }
  std::filesystem::create_directories(dir);
  std::vector<std::string> written;
  auto save = [&](const std::string& name, const Image& image) {
    save_png(dir / name, image);
    written.push_back(name);
  };
  const Polyline gt = path_line(in.gt_path, kGroundTruthColor, in.path_z, 3.0F);
  const Polyline est = path_line(in.est_path, kEstimateColor, in.path_z + 0.01, 2.0F);
  const TopCamera top = fit_top(in.gt_path, in.map_points);

  // Top view: scene and both trajectories (estimate over ground truth).
  Overlays paths;
  paths.polylines = {gt, est};
  save("top.png", renderer.render(data, top, paths));

  // Map coloured by distance to the true surface (uniform white if not scored).
  PointCloud map;
  map.points = in.map_points;
  map.size_px = 2.0F;
  if (!in.map_distance.empty()) {
    map.colors = colorize(in.map_distance, 0.0F, in.map_distance_max, ColorMap::kTurbo);
  }
  Overlays map_view;
  map_view.clouds.push_back(map);
  map_view.clouds.back().depth_test = false;  // top view: show every map point
  map_view.polylines = {est};
  save("map.png", renderer.render(data, top, map_view));

  // Chase frames with the scan of that moment.
  for (std::size_t i = 0; i < in.chase_frames.size(); ++i) {
    const ChaseFrame& f = in.chase_frames[i];
    ChaseCamera chase;
    chase.target = f.position;
    chase.yaw = f.yaw;
    Overlays ov;
    ov.polylines = {gt, est};
    PointCloud scan;
    scan.points = f.scan;
    scan.uniform_color = {255, 200, 0};
    scan.size_px = 2.0F;
    ov.clouds.push_back(std::move(scan));
    if (!f.scan_moving.empty()) {
      PointCloud moving;
      moving.points = f.scan_moving;
      moving.uniform_color = {255, 0, 255};
      moving.size_px = 3.0F;
      ov.clouds.push_back(std::move(moving));
    }
    char name[32];
    std::snprintf(name, sizeof(name), "chase_%03zu.png", i);
    save(name, renderer.render(f.data != nullptr ? f.data : data, chase, ov));
  }

  // Close-up of the cones with the map points lying on them.
  FreeCamera closeup;
  closeup.lookat = in.cones_lookat;
  closeup.distance = in.cones_distance;
  closeup.azimuth = in.cones_azimuth;
  closeup.elevation = -0.45;
  Overlays cones;
  cones.clouds.push_back(map);
  cones.clouds.back().size_px = 3.0F;
  save("cones.png", renderer.render(data, closeup, cones));

  // The same close-up with what the LiDAR returned there: mixed pixels stand out.
  if (!in.cone_scan.empty()) {
    if (in.cone_scan_mixed.size() != in.cone_scan.size()) {
      throw std::invalid_argument("write_run_renders: cone_scan_mixed has " +
                                  std::to_string(in.cone_scan_mixed.size()) + " flags for " +
                                  std::to_string(in.cone_scan.size()) + " points");
    }
    PointCloud scan;
    scan.points = in.cone_scan;
    for (bool mixed : in.cone_scan_mixed) {
      scan.colors.push_back(mixed ? kMixedPixelColor : kCleanPixelColor);
    }
    scan.size_px = 4.0F;
    Overlays ov;
    ov.clouds.push_back(std::move(scan));
    save("cone_scan.png", renderer.render(data, closeup, ov));
  }
  return written;
}

}  // namespace limo::sim::render
