// Polyline signed distance and crossing detection against analytic shapes.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "limo/sim/metrics/polyline.hpp"

namespace limo::sim::metrics {
namespace {

using V = Eigen::Vector2d;

Polyline square() {
  return Polyline({V(0, 0), V(10, 0), V(10, 10), V(0, 10)}, true);
}

/// Counter-clockwise regular polygon approximating a circle of radius r at the origin.
Polyline circle(double r, int n) {
  std::vector<V> v;
  for (int i = 0; i < n; ++i)
    v.emplace_back(r * std::cos(2 * M_PI * i / n), r * std::sin(2 * M_PI * i / n));
  return Polyline(v, true);
}

TEST(PolylineDistance, SquareExactValues) {
  const Polyline sq = square();  // counter-clockwise: inside is on the left (positive)
  EXPECT_DOUBLE_EQ(sq.signed_distance(V(5, 5)), 5.0);
  EXPECT_DOUBLE_EQ(sq.signed_distance(V(5, -2)), -2.0);
  EXPECT_DOUBLE_EQ(sq.signed_distance(V(9, 5)), 1.0);
  EXPECT_DOUBLE_EQ(sq.signed_distance(V(1, 1)), 1.0);
  EXPECT_DOUBLE_EQ(sq.signed_distance(V(12, -3)), -std::sqrt(13.0));  // beyond a corner
  EXPECT_DOUBLE_EQ(sq.signed_distance(V(-1, 11)), -std::sqrt(2.0));
  const PolylineProjection p = sq.project(V(7, 13));
  EXPECT_EQ(p.segment, 2u);
  EXPECT_DOUBLE_EQ(p.arc_length, 23.0);  // 10 + 10 + 3 from vertex 0
  EXPECT_EQ(p.point, V(7, 10));
}

TEST(PolylineDistance, CircleMatchesRadiusMinusRange) {
  const double r = 10.0;
  const int n = 720;
  const Polyline c = circle(r, n);
  const double sagitta = r * (1 - std::cos(M_PI / n));  // polygon vs circle, at most
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-20, 20);
  for (int i = 0; i < 500; ++i) {
    const V q(u(rng), u(rng));
    if (q.norm() < 1.0) continue;  // the centre is ambiguous for the closest point
    EXPECT_NEAR(c.signed_distance(q), r - q.norm(), sagitta + 1e-12) << q.transpose();
  }
}

TEST(PolylineDistance, OpenPolylineExtendsItsEnds) {
  const Polyline line({V(0, 0), V(10, 0)});
  EXPECT_DOUBLE_EQ(line.signed_distance(V(15, 3)), std::sqrt(34.0));
  EXPECT_DOUBLE_EQ(line.signed_distance(V(-4, -3)), -5.0);
}

TEST(PolylineDistance, RejectsBadVertices) {
  EXPECT_THROW(Polyline({V(0, 0)}), std::invalid_argument);
  EXPECT_THROW(Polyline({V(0, 0), V(0, 0), V(1, 0)}), std::invalid_argument);
  EXPECT_THROW(Polyline({V(0, 0), V(NAN, 0)}), std::invalid_argument);
}

/// A point moving on a straight line at constant speed, sampled at rate_hz.
void straight_path(V from, V to, double speed, double rate_hz, std::vector<double>& t,
                   std::vector<V>& p) {
  const double duration = (to - from).norm() / speed;
  const int n = static_cast<int>(std::floor(duration * rate_hz));
  for (int i = 0; i <= n; ++i) {
    t.push_back(i / rate_hz);
    p.push_back(from + (to - from) * (i / rate_hz / duration));
  }
}

TEST(Crossings, ThroughACircleAtAnalyticTimes) {
  const Polyline c = circle(10.0, 3600);
  std::vector<double> t;
  std::vector<V> p;
  straight_path(V(-15, 2), V(15, 2), 1.0, 10.0, t, p);  // x = -15 + t
  const std::vector<CrossingEvent> e = detect_crossings(c, t, p);
  ASSERT_EQ(e.size(), 2u);
  const double x = std::sqrt(100.0 - 4.0);
  EXPECT_NEAR(e[0].t, 15.0 - x, 1e-3);
  EXPECT_EQ(e[0].direction, +1);  // outside (right of the CCW boundary) to inside
  EXPECT_NEAR(e[1].t, 15.0 + x, 1e-3);
  EXPECT_EQ(e[1].direction, -1);
  EXPECT_NEAR(e[1].point.x(), x, 1e-3);
}

TEST(Crossings, TouchingIsNoCrossing) {
  const Polyline sq = square();
  std::vector<double> t;
  std::vector<V> p;
  // Along the outside, touching the corner (10, 0) exactly at a sample, then back out.
  for (int i = 0; i <= 20; ++i) {
    t.push_back(0.1 * i);
    p.emplace_back(10.0 + 0.1 * std::abs(i - 10), -0.1 * std::abs(i - 10));
  }
  EXPECT_TRUE(detect_crossings(sq, t, p).empty());
}

TEST(Crossings, ThroughACornerCountsOnce) {
  const Polyline sq = square();
  std::vector<double> t;
  std::vector<V> p;
  straight_path(V(-1, -1), V(1, 1), 1.0, 7.0, t, p);
  const std::vector<CrossingEvent> e = detect_crossings(sq, t, p);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0].t, std::sqrt(2.0), 1e-9);
  EXPECT_EQ(e[0].direction, +1);
}

TEST(Crossings, GoingRoundTheEndOfAnOpenLineIsNoCrossing) {
  const Polyline line({V(0, 0), V(10, 0)});
  std::vector<double> t;
  std::vector<V> p;
  straight_path(V(12, 3), V(12, -3), 1.0, 10.0, t, p);
  EXPECT_TRUE(detect_crossings(line, t, p).empty());
  t.clear();
  p.clear();
  straight_path(V(5, 3), V(5, -3), 1.0, 10.0, t, p);
  const std::vector<CrossingEvent> e = detect_crossings(line, t, p);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0].t, 3.0, 1e-9);
  EXPECT_EQ(e[0].direction, -1);
}

TEST(Crossings, RejectsBadTimes) {
  EXPECT_THROW(detect_crossings(square(), {0.0, 0.0}, {V(1, 1), V(2, 2)}), std::invalid_argument);
  EXPECT_THROW(detect_crossings(square(), {0.0}, {V(1, 1), V(2, 2)}), std::invalid_argument);
}

TEST(Crossings, AFootprintPassingALineIsOneEvent) {
  // A 2 m x 1 m box driving at 4 m/s along +x over the line x = 10 (boundary drawn along +y, so
  // its left side is x < 10), and back 5 s later.
  const Polyline line({V(10, -50), V(10, 50)});
  const std::vector<V> box = {V(1, 0.5), V(1, -0.5), V(-1, 0.5), V(-1, -0.5)};
  std::vector<double> t;
  std::vector<std::vector<V>> footprints;
  for (int k = 0; k <= 1000; ++k) {
    const double time = 0.01 * k;
    const double x = time < 5.0 ? 4.0 * time : 20.0 - 4.0 * (time - 5.0);
    t.push_back(time);
    std::vector<V> f;
    for (const V& c : box) f.push_back(c + V(x, 0));
    footprints.push_back(f);
  }
  const std::vector<CrossingEvent> e = detect_footprint_crossings(line, t, footprints, 1.0);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NEAR(e[0].t, 9.0 / 4.0, 1e-9);        // the front (x + 1) reaches 10 at x = 9
  EXPECT_EQ(e[0].direction, -1);               // from the left (x < 10) to the right
  EXPECT_NEAR(e[1].t, 5.0 + 9.0 / 4.0, 1e-9);  // coming back: x - 1 = 10 at x = 11
  EXPECT_EQ(e[1].direction, +1);
  // A window shorter than the 0.5 s the box needs to pass: front and rear become two events.
  EXPECT_EQ(detect_footprint_crossings(line, t, footprints, 0.2).size(), 4u);
}

CrossingEvent event(double t, int direction) {
  CrossingEvent e;
  e.t = t;
  e.direction = direction;
  return e;
}

TEST(CrossingMatch, CountsTruePositivesAndFalseDetections) {
  const std::vector<CrossingEvent> truth = {event(1, +1), event(5, -1), event(9, +1)};
  const std::vector<CrossingEvent> found = {event(1.2, +1), event(5.1, +1), event(5.3, -1),
                                            event(20, +1)};
  const CrossingScore s = match_crossings(truth, found, {0.5, true});
  EXPECT_EQ(s.crossings_gt, 3u);
  EXPECT_EQ(s.crossings_detected, 2u);
  EXPECT_EQ(s.crossings_false, 2u);
  ASSERT_EQ(s.matches.size(), 2u);
  EXPECT_EQ(s.matches[0], std::make_pair(std::size_t{0}, std::size_t{0}));
  EXPECT_EQ(s.matches[1], std::make_pair(std::size_t{1}, std::size_t{2}));
  // Ignoring direction, 5.1 takes truth 1 (closer than 5.3), and 5.3 becomes false.
  EXPECT_EQ(match_crossings(truth, found, {0.5, false}).matches[1],
            std::make_pair(std::size_t{1}, std::size_t{1}));
}

TEST(CrossingMatch, ClosestInTimeFirstAndOneToOne) {
  const std::vector<CrossingEvent> truth = {event(1.0, +1), event(1.4, +1)};
  const CrossingScore s = match_crossings(truth, {event(1.3, +1)}, {0.5, true});
  ASSERT_EQ(s.matches.size(), 1u);
  EXPECT_EQ(s.matches[0].first, 1u);
  EXPECT_EQ(s.crossings_false, 0u);
}

}  // namespace
}  // namespace limo::sim::metrics
