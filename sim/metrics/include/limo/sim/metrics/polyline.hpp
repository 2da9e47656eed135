// 2-D polylines (track boundaries): signed distance, and detecting and scoring crossings.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace limo::sim::metrics {

/// Closest point of a polyline to a query point.
struct PolylineProjection {
  double distance = 0.0;         ///< m, unsigned
  double signed_distance = 0.0;  ///< m, > 0 left of the direction of travel, < 0 right
  std::size_t segment = 0;       ///< index of the segment (vertices segment, segment + 1)
  double arc_length = 0.0;       ///< m, along the polyline from vertex 0 to the closest point
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  ///< closest point, m
};

/// An ordered chain of points in the ground plane; closed adds the segment back to vertex 0.
class Polyline {
 public:
  /// Throws std::invalid_argument for fewer than 2 vertices, non-finite or repeated vertices.
  explicit Polyline(std::vector<Eigen::Vector2d> vertices, bool closed = false);

  PolylineProjection project(const Eigen::Vector2d& q) const;
  double signed_distance(const Eigen::Vector2d& q) const { return project(q).signed_distance; }

  std::size_t num_segments() const { return closed_ ? vertices_.size() : vertices_.size() - 1; }
  const Eigen::Vector2d& start(std::size_t segment) const { return vertices_[segment]; }
  const Eigen::Vector2d& end(std::size_t segment) const {
    return vertices_[(segment + 1) % vertices_.size()];
  }
  const std::vector<Eigen::Vector2d>& vertices() const { return vertices_; }
  bool closed() const { return closed_; }

 private:
  /// Which side q lies on when its closest point is vertex v (pseudo-normal of the corner).
  double corner_side(std::size_t v, const Eigen::Vector2d& q) const;

  std::vector<Eigen::Vector2d> vertices_;
  bool closed_;
};

/// One pass of a moving point over the boundary.
struct CrossingEvent {
  double t = 0.0;           ///< s, interpolated crossing time
  int direction = 0;        ///< +1 right-to-left (to the positive side), -1 left-to-right
  std::size_t segment = 0;  ///< boundary segment crossed
  Eigen::Vector2d point = Eigen::Vector2d::Zero();  ///< m, where
};

/// Crossings of the path p(t) (straight between samples) over the boundary, in time order.
/// A path touching the boundary without passing to the other side is not a crossing.
/// Throws std::invalid_argument if sizes differ or times do not increase.
std::vector<CrossingEvent> detect_crossings(const Polyline& boundary,
                                            const std::vector<double>& stamps,
                                            const std::vector<Eigen::Vector2d>& points);

/// Crossings of a footprint (e.g. a car's corners or wheel contacts: the same number of points
/// at every sample, footprints[k][c] = point c at stamps[k]). Every point's crossings are
/// detected; crossings of different points in the same direction less than merge_window_s
/// after the first one are one event (the car passing the line), at the first point's time.
std::vector<CrossingEvent> detect_footprint_crossings(
    const Polyline& boundary, const std::vector<double>& stamps,
    const std::vector<std::vector<Eigen::Vector2d>>& footprints, double merge_window_s = 0.5);

struct CrossingMatchConfig {
  double time_tolerance_s = 0.5;  ///< s, largest |t_true - t_detected| of a match
  bool same_direction = true;     ///< a match must cross in the same direction
};

struct CrossingScore {
  std::size_t crossings_gt = 0;        ///< true events
  std::size_t crossings_detected = 0;  ///< detected events matched to a true one
  std::size_t crossings_false = 0;     ///< detected events matched to none
  std::vector<std::pair<std::size_t, std::size_t>> matches;  ///< (true index, detected index)
};

/// One-to-one matching, closest in time first.
CrossingScore match_crossings(const std::vector<CrossingEvent>& truth,
                              const std::vector<CrossingEvent>& detected,
                              const CrossingMatchConfig& config = {});

}  // namespace limo::sim::metrics
