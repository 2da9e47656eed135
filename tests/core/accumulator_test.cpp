// Accumulator: (t1, t2] semantics against a brute-force filter, replacement of a state at
// the same time, and memory release past the horizon.
#include "limo/accumulator.hpp"

#include <gtest/gtest.h>

#include <random>

namespace {

limo::ImuSample sample_at(double t) {
  limo::ImuSample s;
  s.t = t;
  return s;
}

TEST(Accumulator, IntervalsAreOpenLeftClosedRight) {
  limo::Accumulator acc;
  std::vector<double> times;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> step(0.0, 0.01);
  double t = 0.0;
  for (int i = 0; i < 2000; ++i) {
    if (i % 5 != 0) t += step(rng);  // some repeated times
    limo::Point p;
    p.t = t;
    p.x = float(i);
    acc.add(p);
    times.push_back(t);
  }
  std::uniform_int_distribution<std::size_t> pick(0, times.size() - 1);
  for (int q = 0; q < 300; ++q) {
    double t1 = times[pick(rng)], t2 = times[pick(rng)];
    if (q % 3 == 0) t2 = t1 + 0.013;
    const std::vector<limo::Point> got = acc.points(t1, t2);
    std::vector<float> want;
    for (std::size_t i = 0; i < times.size(); ++i)
      if (times[i] > t1 && times[i] <= t2) want.push_back(float(i));
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(got[i].x, want[i]);
    EXPECT_EQ(acc.num_points(t1, t2), want.size());
  }
}

TEST(Accumulator, ImuCoveringIncludesTheSamplesAroundTheInterval) {
  limo::Accumulator acc;
  for (int i = 0; i < 10; ++i) acc.add(sample_at(0.1 * i));
  const auto s = acc.imu_covering(0.25, 0.55);
  ASSERT_EQ(s.size(), 5u);  // 0.2 | 0.3 0.4 0.5 | 0.6
  EXPECT_DOUBLE_EQ(s.front().t, 0.2);
  EXPECT_DOUBLE_EQ(s.back().t, 0.6);
}

TEST(Accumulator, StateAtTheSameTimeReplacesAndEarlierIsIgnored) {
  limo::Accumulator acc;
  limo::State a;
  a.t = 1.0;
  acc.add(a);
  limo::State b = a;
  b.corrected = true;
  acc.add(b);
  limo::State c;
  c.t = 0.5;
  acc.add(c);
  ASSERT_EQ(acc.size_states(), 1u);
  EXPECT_TRUE(acc.state_at_or_before(1.0)->corrected);
  EXPECT_FALSE(acc.state_at_or_before(0.9).has_value());
}

TEST(Accumulator, ReleasesDataPastTheHorizon) {
  limo::AccumulatorParams params;
  params.horizon = 0.5;
  limo::Accumulator acc(params);
  std::size_t max_points = 0;
  for (int i = 0; i < 100000; ++i) {
    const double t = 1e-4 * i;
    limo::Point p;
    p.t = t;
    acc.add(p);
    if (i % 10 == 0) acc.add(sample_at(t));
    acc.release(t);
    max_points = std::max(max_points, acc.size_points());
  }
  // 0.5 s at 10 kHz: 5000 points, never the 100000 fed.
  EXPECT_LE(max_points, 5001u);
  EXPECT_TRUE(acc.points(0.0, 9.0).empty());
  EXPECT_EQ(acc.points(9.6, 9.9999).size(), 3999u);
  // One IMU sample at or before the cutoff is kept for integration.
  EXPECT_LE(acc.imu_covering(9.5, 9.6).front().t, 9.5);
}

}  // namespace
