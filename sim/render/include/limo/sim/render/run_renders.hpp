#pragma once
// The standard renders of a run folder, read by scripts/report/report.py:
//   top.png        top view of the whole scene with both trajectories
//   chase_NNN.png  chase-camera frames at chosen poses, with the LiDAR scan of that moment
//   map.png        top view of the map points coloured by distance to the true surface
//   cones.png      free-camera close-up of a cone region with the map points on it
//   cone_scan.png  the same close-up with one LiDAR revolution cast near the cone, mixed pixels
//                  (returns merging two surfaces) in kMixedPixelColor, the others kCleanPixelColor
// Colours are fixed so the report checker can look for them (check_report.py --color).

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "limo/sim/render/offscreen_renderer.hpp"

namespace limo::sim::render {

inline constexpr Rgba kGroundTruthColor{0.0F, 0.8F, 0.0F, 1.0F};  ///< #00cc00
inline constexpr Rgba kEstimateColor{1.0F, 0.0F, 1.0F, 1.0F};     ///< #ff00ff
inline constexpr Rgb8 kMixedPixelColor{255, 40, 40};              ///< #ff2828
inline constexpr Rgb8 kCleanPixelColor{40, 200, 255};             ///< #28c8ff

/// One chase frame: the followed pose and what the LiDAR saw then (optional).
struct ChaseFrame {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< followed body, world [m]
  double yaw = 0.0;                                    ///< heading [rad]
  std::vector<Eigen::Vector3f> scan;                   ///< scan points, world [m]
  std::vector<Eigen::Vector3f> scan_moving = {};  ///< those off moving actors, world [m] (magenta)
  /// Scene state of this moment (e.g. the car posed at its ground truth then); nullptr: the
  /// `data` given to write_run_renders. Must outlive the call.
  const mjData* data = nullptr;
};

struct RunRenderInputs {
  std::vector<Eigen::Vector3f> gt_path;         ///< ground-truth positions, world [m]
  std::vector<Eigen::Vector3f> est_path;        ///< estimated positions, world [m]
  std::vector<Eigen::Vector3f> map_points;      ///< final map, world [m]
  std::vector<float> map_distance;              ///< per map point: distance to surface [m]
  float map_distance_max = 0.2F;                ///< colour-scale top (turbo) [m]
  std::vector<ChaseFrame> chase_frames;         ///< written as chase_000.png, ...
  Eigen::Vector3d cones_lookat{0.0, 0.0, 0.2};  ///< close-up centre, world [m]
  double cones_distance = 6.0;                  ///< close-up camera distance [m]
  double cones_azimuth = 0.8;                   ///< close-up azimuth [rad]
  double path_z = 0.05;                         ///< height trajectories are drawn at [m]
  std::vector<Eigen::Vector3f> cone_scan;       ///< LiDAR returns near the close-up cone [m]
  std::vector<bool> cone_scan_mixed;            ///< per cone_scan point: a mixed pixel
};

/// Writes the renders into `dir` (created if needed); returns the file names written.
/// The top view box fits the ground-truth path (or the map when there is no path).
/// Throws std::invalid_argument when map_distance is given with a different size than
/// map_points, std::runtime_error (naming the file) when a PNG cannot be written.
std::vector<std::string> write_run_renders(OffscreenRenderer& renderer, const mjData* data,
                                           const RunRenderInputs& inputs,
                                           const std::filesystem::path& dir);

}  // namespace limo::sim::render
