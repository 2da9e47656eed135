// Track file importers: FSSIM YAML and EUFS CSV.
// Bad files (missing keys/columns, unknown tags, too few cones, NaN, a degenerate track
// shorter than the car) throw TrackFileError naming the file and line.
#pragma once

#include <stdexcept>
#include <string>

#include "limo/sim/world/track.hpp"

namespace limo::sim::world {

class TrackFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// AMZ FSSIM format: `cones_left` (blue), `cones_right` (yellow), `cones_orange`,
/// `cones_orange_big`, `starting_pose_front_wing` [x, y, yaw]; `tk_device` is ignored;
/// `cones_unknown` (a cone map's cones of undetermined colour) go to Track::unknown_cones.
/// Cone lists are taken as ordered. Closed unless the first and last left cones are
/// further apart than `open_gap` (e.g. an acceleration straight).
Track load_fssim_yaml(const std::string& path, const TrackGeometryParams& params = {},
                      double open_gap = 15.0);

/// EUFS format: header `tag,x,y,direction[,...]`; tags blue, yellow, orange,
/// big_orange, car_start (x, y, direction = yaw), midpoint (ignored), unknown (a cone map's
/// cone of undetermined colour: Track::unknown_cones). Cones are
/// ordered from the car start by Track::build_from_cones (nearest-neighbour chaining that does
/// not join two parts of a boundary across the infield).
Track load_eufs_csv(const std::string& path, const TrackGeometryParams& params = {},
                    double open_gap = 15.0);

/// Dispatch by extension: .yaml/.yml → FSSIM, .csv → EUFS.
Track load_track(const std::string& path, const TrackGeometryParams& params = {});

}  // namespace limo::sim::world
