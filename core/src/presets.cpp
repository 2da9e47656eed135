#include "limo/presets.hpp"

#include <cmath>
#include <stdexcept>

namespace limo {

namespace {

/// Fast-LIO2 from LIMO-Velo's parts. Left as in `limo` on purpose (the seed's Note 6.0.1:
/// overlapping parameters equal, to favour neither): the IMU noise densities and ranges (what
/// the user sets from the datasheet), the filter's initial uncertainties, online extrinsic
/// estimation, the LiDAR noise (Fast-LIO2's LASER_POINT_COV 0.001 is LIMO-Velo's too) and the
/// 5 plane neighbours (NUM_MATCH_POINTS).
Params fastlio2() {
  Params p;
  p.preset = "fastlio2";
  // One update per full rotation, at the scan's end; the scan deskewed to its end with the
  // IMU-propagated poses (its "backward propagation"; our Compensator does the same).
  p.odometry.slice_per_rotation = true;
  // Every scan mapped right after its own update (no offline mapping, no quality gate).
  p.mapper.offline = false;
  p.odometry.map_degenerate = true;
  p.odometry.map_unmatched_after = 0.0;
  p.localizer.max_rms_reliable = INFINITY;
  // IKFoM's iterated update: neighbours searched on the first iteration and again only after
  // a converged step; stops after the second one. max_iteration 3 (the launch file) runs the
  // loop i = -1 .. 2: four passes. Convergence 1e-3 (epsi; IKFoM checks each component).
  p.localizer.rematch = Rematch::kAfterConvergence;
  p.localizer.rematch_distance = 0.0;
  p.localizer.max_iterations = 4;
  p.localizer.convergence = 1e-3;
  // No degeneracy handling.
  p.localizer.degeneracy_threshold = 0.0;
  // Its plane fit and gates: the 5th neighbour within sqrt(5) m (squared distance 5), every
  // neighbour within 0.1 m of the plane (esti_plane), no second wider fit, no spread check;
  // the residual gate 1 - 0.9 |r| / sqrt(|p|) > 0.9; plain least squares with one noise for
  // every residual (no robust kernel, no plane or ray variance).
  p.localizer.max_neighbour_distance = std::sqrt(5.0);
  p.localizer.plane_threshold = 0.1;
  p.localizer.wide_neighbours = 0;
  p.localizer.min_plane_spread = 0.0;
  p.localizer.residual_gate = ResidualGate::kRangeScaled;
  p.localizer.robust_scale = 0.0;
  p.localizer.map_noise = 0.0;
  p.localizer.angular_noise = 0.0;
  // Preprocessing (launch file: point_filter_num 4, filter_size_surf 0.5; velodyne.yaml:
  // blind 2 m) and the map (filter_size_map 0.5, cube_side_length 1000, moved when the car is
  // within MOV_THRESHOLD 1.5 x det_range 100 m of its side).
  p.preprocess.keep_every = 4;
  p.preprocess.voxel = 0.5;
  p.preprocess.min_range = 2.0;
  p.mapper.voxel = 0.5;
  // ikd-Tree's downsampled insert keeps the point nearest each voxel's centre (Add_Points).
  p.mapper.voxel_keep = VoxelKeep::kNearestCentre;
  p.mapper.local_map_half_size = 500.0;
  p.mapper.box_move_margin = 150.0;
  return p;
}

}  // namespace

std::vector<std::string> preset_names() {
  return {"limo", "fastlio2"};
}

Params preset_params(std::string_view name) {
  if (name == "limo") return Params{};
  if (name == "fastlio2") return fastlio2();
  std::string known;
  for (const std::string& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown core preset '" + std::string(name) + "'; known: " + known);
}

}  // namespace limo
