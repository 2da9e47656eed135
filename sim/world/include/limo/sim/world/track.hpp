// Cone tracks: cones, start pose, and the geometry derived from them
// (centreline, left/right boundaries, curvature, projections).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace limo::sim::world {

/// Cone colours / sizes of the Formula Student rules (FS Handbook, DV cones).
enum class ConeType {
  kBlue,       ///< small, left boundary (228x228x325 mm)
  kYellow,     ///< small, right boundary
  kOrange,     ///< small orange (start/finish, exit lanes)
  kBigOrange,  ///< big orange (285x285x505 mm), timing gates
};

const char* cone_type_name(ConeType type);  ///< "blue", "yellow", "orange", "big_orange"

struct Cone {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  ///< m, world frame
  ConeType type = ConeType::kBlue;
};

/// A start pose on the ground plane.
struct Pose2d {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  ///< m, world frame
  double yaw = 0.0;                              ///< rad, heading from +x, counter-clockwise
};

/// Result of projecting a point onto a polyline.
struct PolylineProjection {
  double s = 0.0;         ///< m, arc length of the closest point along the polyline
  double lateral = 0.0;   ///< m, signed offset: > 0 left of the travel direction
  double distance = 0.0;  ///< m, |lateral| (Euclidean distance to the closest point)
  Eigen::Vector2d point = Eigen::Vector2d::Zero();     ///< m, closest point
  Eigen::Vector2d tangent = Eigen::Vector2d::UnitX();  ///< unit travel direction there
  std::size_t segment = 0;  ///< index of the segment holding the closest point
};

/// An ordered polyline, optionally closed (last point connects back to the first).
class Polyline {
 public:
  Polyline() = default;
  Polyline(std::vector<Eigen::Vector2d> points, bool closed);

  const std::vector<Eigen::Vector2d>& points() const { return points_; }
  bool closed() const { return closed_; }
  std::size_t num_segments() const;
  double length() const { return cumulative_.empty() ? 0.0 : cumulative_.back(); }

  /// Point at arc length s (wrapped for closed, clamped for open polylines).
  Eigen::Vector2d point_at(double s) const;
  /// Unit tangent at arc length s.
  Eigen::Vector2d tangent_at(double s) const;
  /// Closest point, arc length and signed lateral offset (> 0 = left) of p.
  PolylineProjection project(const Eigen::Vector2d& p) const;
  /// Closest point among the segments within [s_hint - behind, s_hint + ahead] of arc
  /// length (for self-overlapping paths and progress tracking).
  PolylineProjection project_near(const Eigen::Vector2d& p, double s_hint, double behind,
                                  double ahead) const;
  /// Same polyline resampled at (about) uniform spacing, in m.
  Polyline resampled(double spacing) const;

 private:
  std::vector<Eigen::Vector2d> points_;
  std::vector<double> cumulative_;  ///< arc length at each point (+ closing point if closed)
  bool closed_ = false;
};

/// m, the shortest boundary or centreline a track may have (about the car's length): shorter
/// ones, e.g. every cone on one point, are rejected as degenerate.
inline constexpr double kMinTrackLength = 3.0;

/// Track-derived geometry parameters.
struct TrackGeometryParams {
  double centreline_spacing = 0.5;  ///< m, resampling step of the centreline
  int smoothing_passes = 3;         ///< moving-average passes (3 points) over the centreline
};

/// A cone track: the cones plus the geometry derived from them.
/// Derived geometry (built by `Track::build`):
///  - left boundary: blue cones (plus orange cones on the left in files that have them),
///    ordered along the travel direction; right boundary: yellow cones;
///  - centreline: midpoints between the boundaries, resampled and smoothed;
///  - curvature along the centreline (1/m, > 0 turning left).
class Track {
 public:
  std::string name;         ///< e.g. the file stem, "skidpad", "acceleration"
  std::vector<Cone> cones;  ///< every cone, in file order
  /// Cones of undetermined colour (a cone map's: EUFS tag `unknown`, FSSIM `cones_unknown`);
  /// not placed in the world, not part of the boundaries.
  std::vector<Eigen::Vector2d> unknown_cones;
  Pose2d start;        ///< start pose of the car's reference point (front wing in FSSIM)
  bool closed = true;  ///< true: a loop (trackdrive/autocross), false: open (acceleration)

  /// Builds boundaries, centreline and curvature from `left`/`right` ordered cone lists.
  /// Throws std::invalid_argument if fewer than 2 cones per side, NaN, or a boundary or the
  /// centreline shorter than kMinTrackLength.
  void build(std::vector<Eigen::Vector2d> left, std::vector<Eigen::Vector2d> right,
             const TrackGeometryParams& params = {});
  /// Builds from `cones` alone: blue = left, yellow = right, each ordered from the cone nearest
  /// the start pose by chaining to the nearest cone whose edge borders the track (the other
  /// colour's nearest cone beside the edge, on the track's side), so that two parts of one
  /// boundary closer than the cone spacing (a narrow waist) are not joined. For EUFS files
  /// whose cones are unordered.
  void build_from_cones(const TrackGeometryParams& params = {});
  /// Uses a given centreline; the boundaries are its offsets by +-half_width (left = +).
  /// For generated layouts (skidpad, where cones do not form two simple polylines). Throws
  /// std::invalid_argument if the centreline is shorter than kMinTrackLength.
  void build_from_centreline(Polyline centreline, double half_width);

  const Polyline& centreline() const { return centreline_; }
  const Polyline& left_boundary() const { return left_; }
  const Polyline& right_boundary() const { return right_; }
  /// Curvature (1/m) at each centreline point (same indexing as centreline().points()).
  const std::vector<double>& curvature() const { return curvature_; }
  /// Curvature (1/m) at arc length s along the centreline (linear interpolation).
  double curvature_at(double s) const;

  PolylineProjection project_on_centreline(const Eigen::Vector2d& p) const {
    return centreline_.project(p);
  }
  /// Signed distance to the nearest boundary: > 0 inside the track (between the
  /// boundaries), < 0 outside (past a boundary line). Magnitude: distance in m to the
  /// nearer boundary polyline. Needed for track-limit metrics.
  double signed_distance_to_boundary(const Eigen::Vector2d& p) const;

 private:
  void compute_curvature();

  Polyline left_, right_, centreline_;
  std::vector<double> curvature_;
};

}  // namespace limo::sim::world
