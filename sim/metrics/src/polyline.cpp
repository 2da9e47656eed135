#include "limo/sim/metrics/polyline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>

namespace limo::sim::metrics {
namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

int sign(double v) {
  return (v > 0.0) - (v < 0.0);
}

/// Parameter s in [0, 1] along p0 -> p1 where it meets segment a -> b, or -1 if it does not.
double intersect(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, const Eigen::Vector2d& a,
                 const Eigen::Vector2d& b) {
  const Eigen::Vector2d r = p1 - p0, d = b - a;
  const double denom = cross(r, d);
  if (denom == 0.0) return -1.0;  // parallel: a crossing needs a transversal pass
  const double s = cross(a - p0, d) / denom;
  const double u = cross(a - p0, r) / denom;
  return (s >= 0.0 && s <= 1.0 && u >= 0.0 && u <= 1.0) ? s : -1.0;
}

}  // namespace

Polyline::Polyline(std::vector<Eigen::Vector2d> vertices, bool closed)
    : vertices_(std::move(vertices)), closed_(closed) {
  if (vertices_.size() < 2) throw std::invalid_argument("polyline: needs at least 2 vertices");
  for (std::size_t i = 0; i < vertices_.size(); ++i) {
    if (!vertices_[i].allFinite())
      throw std::invalid_argument("polyline: vertex " + std::to_string(i) + " is not finite");
    if (i > 0 && vertices_[i] == vertices_[i - 1])
      throw std::invalid_argument("polyline: vertex " + std::to_string(i) + " repeats the last");
  }
  if (closed_ && vertices_.size() < 3)
    throw std::invalid_argument("polyline: a closed polyline needs at least 3 vertices");
}

double Polyline::corner_side(std::size_t v, const Eigen::Vector2d& q) const {
  const std::size_t n = vertices_.size();
  const std::size_t prev = (v + n - 1) % n, next = (v + 1) % n;
  const Eigen::Vector2d d_in = (vertices_[v] - vertices_[prev]).normalized();
  const Eigen::Vector2d d_out = (vertices_[next] - vertices_[v]).normalized();
  const Eigen::Vector2d tangent = d_in + d_out;  // the corner's mean direction
  if (tangent.squaredNorm() < 1e-24) return cross(d_in, q - vertices_[v]);  // doubles back
  return cross(tangent, q - vertices_[v]);
}

PolylineProjection Polyline::project(const Eigen::Vector2d& q) const {
  PolylineProjection best;
  best.distance = std::numeric_limits<double>::infinity();
  double best_u = 0.0, arc = 0.0;
  for (std::size_t s = 0; s < num_segments(); ++s) {
    const Eigen::Vector2d a = start(s), d = end(s) - a;
    const double len2 = d.squaredNorm();
    const double u = std::clamp((q - a).dot(d) / len2, 0.0, 1.0);
    const Eigen::Vector2d c = a + u * d;
    const double dist = (q - c).norm();
    if (dist < best.distance) {
      best.distance = dist;
      best.segment = s;
      best.point = c;
      best.arc_length = arc + u * std::sqrt(len2);
      best_u = u;
    }
    arc += std::sqrt(len2);
  }
  // Side: the segment's normal inside it, the corner's pseudo-normal at an inner vertex, the
  // end segment's extension beyond the ends of an open polyline.
  const std::size_t s = best.segment;
  const bool at_start = best_u == 0.0 && (closed_ || s > 0);
  const bool at_end = best_u == 1.0 && (closed_ || s + 1 < num_segments());
  double side = 0.0;
  if (at_start)
    side = corner_side(s, q);
  else if (at_end)
    side = corner_side((s + 1) % vertices_.size(), q);
  else
    side = cross(end(s) - start(s), q - start(s));
  best.signed_distance = sign(side) * best.distance;
  return best;
}

std::vector<CrossingEvent> detect_crossings(const Polyline& boundary,
                                            const std::vector<double>& stamps,
                                            const std::vector<Eigen::Vector2d>& points) {
  if (stamps.size() != points.size())
    throw std::invalid_argument("crossings: " + std::to_string(stamps.size()) + " stamps but " +
                                std::to_string(points.size()) + " points");
  for (std::size_t k = 1; k < stamps.size(); ++k)
    if (!(stamps[k] > stamps[k - 1]))
      throw std::invalid_argument("crossings: stamp " + std::to_string(k) + " does not increase");
  // Side of the boundary at each sample; a sample on it keeps the side it came from, so
  // touching the boundary and going back is no crossing.
  std::vector<int> side(points.size(), 0);
  for (std::size_t k = 0; k < points.size(); ++k) {
    side[k] = sign(boundary.signed_distance(points[k]));
    if (side[k] == 0 && k > 0) side[k] = side[k - 1];
  }
  for (std::size_t k = points.size(); k-- > 1;)  // leading on-boundary samples: the next side
    if (side[k - 1] == 0) side[k - 1] = side[k];

  std::vector<CrossingEvent> events;
  for (std::size_t k = 0; k + 1 < points.size(); ++k) {
    if (side[k] == side[k + 1] || side[k] == 0 || side[k + 1] == 0) continue;
    // The side changed: find where the path passes the boundary (none if it went round an end).
    double first_s = 2.0;
    std::size_t first_segment = 0;
    for (std::size_t s = 0; s < boundary.num_segments(); ++s) {
      const double at = intersect(points[k], points[k + 1], boundary.start(s), boundary.end(s));
      if (at >= 0.0 && at < first_s) std::tie(first_s, first_segment) = std::tuple(at, s);
    }
    if (first_s > 1.0) continue;
    CrossingEvent e;
    e.t = stamps[k] + first_s * (stamps[k + 1] - stamps[k]);
    e.direction = side[k + 1];
    e.segment = first_segment;
    e.point = points[k] + first_s * (points[k + 1] - points[k]);
    events.push_back(e);
  }
  return events;
}

std::vector<CrossingEvent> detect_footprint_crossings(
    const Polyline& boundary, const std::vector<double>& stamps,
    const std::vector<std::vector<Eigen::Vector2d>>& footprints, double merge_window_s) {
  if (stamps.size() != footprints.size())
    throw std::invalid_argument("crossings: " + std::to_string(stamps.size()) + " stamps but " +
                                std::to_string(footprints.size()) + " footprints");
  const std::size_t corners = footprints.empty() ? 0 : footprints.front().size();
  std::vector<CrossingEvent> all;
  std::vector<Eigen::Vector2d> track(footprints.size());
  for (std::size_t c = 0; c < corners; ++c) {
    for (std::size_t k = 0; k < footprints.size(); ++k) {
      if (footprints[k].size() != corners)
        throw std::invalid_argument("crossings: footprint " + std::to_string(k) + " has " +
                                    std::to_string(footprints[k].size()) + " points, not " +
                                    std::to_string(corners));
      track[k] = footprints[k][c];
    }
    const std::vector<CrossingEvent> events = detect_crossings(boundary, stamps, track);
    all.insert(all.end(), events.begin(), events.end());
  }
  std::stable_sort(all.begin(), all.end(),
                   [](const CrossingEvent& a, const CrossingEvent& b) { return a.t < b.t; });
  // Merge: an event opens a window; same-direction events inside it belong to it.
  std::vector<CrossingEvent> merged;
  std::vector<double> window_start;  // per merged event
  for (const CrossingEvent& e : all) {
    bool absorbed = false;
    for (std::size_t m = merged.size(); m-- > 0 && e.t - window_start[m] < merge_window_s;)
      if (merged[m].direction == e.direction) absorbed = true;
    if (absorbed) continue;
    merged.push_back(e);
    window_start.push_back(e.t);
  }
  return merged;
}

CrossingScore match_crossings(const std::vector<CrossingEvent>& truth,
                              const std::vector<CrossingEvent>& detected,
                              const CrossingMatchConfig& config) {
  // Candidate pairs within the tolerance, closest in time first (ties by index: deterministic).
  std::vector<std::tuple<double, std::size_t, std::size_t>> candidates;
  for (std::size_t i = 0; i < truth.size(); ++i)
    for (std::size_t j = 0; j < detected.size(); ++j) {
      const double dt = std::abs(truth[i].t - detected[j].t);
      if (dt > config.time_tolerance_s) continue;
      if (config.same_direction && truth[i].direction != detected[j].direction) continue;
      candidates.emplace_back(dt, i, j);
    }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> truth_used(truth.size(), false), detected_used(detected.size(), false);
  CrossingScore score;
  for (const auto& [dt, i, j] : candidates) {
    if (truth_used[i] || detected_used[j]) continue;
    truth_used[i] = detected_used[j] = true;
    score.matches.emplace_back(i, j);
  }
  std::sort(score.matches.begin(), score.matches.end());
  score.crossings_gt = truth.size();
  score.crossings_detected = score.matches.size();
  score.crossings_false = detected.size() - score.matches.size();
  return score;
}

}  // namespace limo::sim::metrics
