// The map as a product (issue #21), scored and written: the fused map (limo::FusedMap) and the
// cone map extracted from it (limo::extract_cones), both placed in the true world by the run's
// origin alignment, against the world's true surfaces and cones.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include "harness/run_record.hpp"
#include "limo/cone_map.hpp"
#include "limo/fused_map.hpp"
#include "limo/sim/metrics/trajectory.hpp"
#include "limo/sim/world/track.hpp"

namespace limo::sim::harness {

/// The run's fused map in the true world (empty before the core initialised).
std::vector<limo::FusedMap::Point> fused_in_world(const RunRecord& record);

/// The colour a true cone type should be mapped as.
limo::ConeColour colour_of(world::ConeType type);

/// A track's cones as a cone map (their true positions and colours).
std::vector<limo::MappedCone> true_cones(const world::Track& track);

/// One estimated cone's match (index into the true cones, -1: a false cone).
struct ConeMatch {
  std::vector<int> true_of_estimate;  ///< per estimated cone
  std::vector<bool> visible;          ///< per true cone: within `visible_range` of the car
};

/// Matches estimated to true cones one to one, closest pairs first, pairs farther apart
/// than match_radius never; a true cone is visible if the true trajectory passed within
/// visible_range of it.
ConeMatch match_cones(const std::vector<limo::MappedCone>& estimated, const world::Track& track,
                      const metrics::Trajectory& truth, double visible_range,
                      double match_radius = 0.5);

/// metrics.json's "cones": pos_err_p50_m / pos_err_p95_m (x-y, matched cones), recall (matched
/// over visible true cones), false_cones, colour_accuracy (matched cones of the true colour),
/// counts (estimated, visible, matched) and the colours' confusion.
nlohmann::ordered_json cones_block(const std::vector<limo::MappedCone>& estimated,
                                   const world::Track& track, const ConeMatch& match);

/// The cone map in the formats the importers read (world/track_io.hpp): EUFS CSV (tags blue,
/// yellow, orange, big_orange, unknown; car_start) and FSSIM YAML (cones_left = blue,
/// cones_right = yellow, cones_orange, cones_orange_big, cones_unknown,
/// starting_pose_front_wing). Each colour's cones are chained nearest-neighbour from the
/// start pose, as a track file lists them.
void write_cones_eufs_csv(const std::filesystem::path& path,
                          const std::vector<limo::MappedCone>& cones, const world::Pose2d& start);
void write_cones_fssim_yaml(const std::filesystem::path& path,
                            const std::vector<limo::MappedCone>& cones, const world::Pose2d& start);

/// The map as a product in a run folder: map_fused.ply (the fused points), cones.csv and
/// cones.yaml (both formats above), all in the frame the points and cones are given in.
void write_map_product(const std::filesystem::path& dir,
                       const std::vector<limo::FusedMap::Point>& fused,
                       const std::vector<limo::MappedCone>& cones, const world::Pose2d& start);

}  // namespace limo::sim::harness
