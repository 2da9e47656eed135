// Cone map (issue #21; thesis §7.2.1, soft requirement B.1: a map in which the cones can be
// identified, "~2 cm error over the known specifications of the cone"). From the fused map
// (fused_map.hpp), in four steps:
//   1. the ground: per ground_cell in x-y, a low percentile of the points' heights, then the
//      median of the ground points right around each candidate cluster;
//   2. cone candidates: the points between min_height and max_height above it, clustered by
//      distance in x-y (single linkage at cluster_radius); a cluster too wide for a cone is
//      split once by its well-measured voxels at half the linkage (mixed pixels, seen rarely,
//      join two cones half a metre apart);
//   3. a cluster is a cone if it is as narrow and as tall as one (max_extent,
//      min_cone_height); it is a big cone if it reaches big_height;
//   4. its centre by a least-squares fit of the cone's known shape (ConeShape): each point's
//      horizontal distance to the axis against the body's radius at its height (Gauss-Newton
//      on the two axis coordinates, the voxels weighed by their counts), so a cone seen from
//      one side is not pulled towards the sensor as its points' centroid is; its colour from
//      its stripe (ConeMapParams).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "limo/fused_map.hpp"
#include "limo/params.hpp"

namespace limo {

enum class ConeColour : std::uint8_t { kBlue, kYellow, kOrange, kBigOrange, kUnknown };

/// "blue", "yellow", "orange", "big_orange", "unknown" (the EUFS CSV tags).
const char* cone_colour_name(ConeColour c);

struct MappedCone {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  ///< m, the fitted axis
  double ground_z = 0.0;                         ///< m, the ground under it
  double height = 0.0;                           ///< m, its highest point above the ground
  ConeColour colour = ConeColour::kUnknown;
  int points = 0;             ///< fused points in the cluster
  double fit_rms = 0.0;       ///< m, rms of the shape fit's radial residuals
  double stripe_ratio = 0.0;  ///< stripe intensity over body intensity (NaN: not measured)
};

/// The cones in `points` (world frame, z up). Deterministic: the same points in any order
/// give the same cones, sorted by x then y.
std::vector<MappedCone> extract_cones(std::span<const FusedMap::Point> points,
                                      const ConeMapParams& params = {});

/// The axis (x, y) of a cone whose surface points `xyz` stand on ground height ground_z,
/// fitted to `shape` from the start `start`: minimises the sum of w (|p_xy - c| - r(h))^2 over
/// the points above the plate, w their `weights` (empty: 1 each). Fused points are weighed by
/// their counts: unweighted, the voxels outside a curved surface outnumber those inside it
/// (a shell's voxels grow with its radius), and the noise's spread of sigma about a radius r
/// puts the voxel set out by ~sigma^2 / r (4-9 mm on a cone under 2 cm range noise), which
/// pulls a cone seen from one side towards the sensor (1.1 cm on trackdrive_eufs, seed 1).
/// Returns the weighted rms residual (m) in *rms; below 3 points, `start`.
Eigen::Vector2d fit_cone_axis(std::span<const Eigen::Vector3d> xyz, double ground_z,
                              const ConeShape& shape, const Eigen::Vector2d& start,
                              double* rms = nullptr, std::span<const double> weights = {});

}  // namespace limo
