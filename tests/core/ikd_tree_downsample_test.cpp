// IkdTree's on-tree downsampling against an independent voxel map (ikd_tree_reference.hpp):
// one point per voxel, nearest its centre or the first it received (VoxelKeep); revisited
// maps, forward growth, edge cases.
#include "limo/ikd_tree.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "ikd_tree_reference.hpp"

namespace {

using namespace ikd_test;
using limo::VoxelKeep;

std::string keep_name(VoxelKeep k) {
  return k == VoxelKeep::kFirst ? "KeepFirst" : "KeepNearestCentre";
}

class IkdTreeDownsampling : public ::testing::TestWithParam<std::tuple<Cloud, double, VoxelKeep>> {
};

TEST_P(IkdTreeDownsampling, OnePointPerVoxelByTheRule) {
  const auto [cloud, voxel, keep] = GetParam();
  CloudGen gen(cloud, 11);
  IkdTreeParams params;
  params.downsample_voxel = voxel;
  params.downsample_keep = keep;
  IkdTree tree(params);
  VoxelReference ref{voxel, {}, keep == VoxelKeep::kFirst};
  std::uniform_int_distribution<int> op(0, 9);
  for (int step = 0; step < 120; ++step) {
    const int o = op(gen.rng);
    if (o < 7) {
      const auto b = gen.batch(500);
      ASSERT_EQ(tree.insert(b), ref.insert(b)) << "step " << step;
    } else if (o < 9) {
      const AlignedBox b = gen.random_box(6.f);
      std::size_t expected = 0;
      for (auto it = ref.cells.begin(); it != ref.cells.end();) {
        if (in_box(it->second, b)) {
          it = ref.cells.erase(it);
          ++expected;
        } else {
          ++it;
        }
      }
      ASSERT_EQ(tree.remove_box(b), expected);
    } else {
      std::vector<Vec> del;
      for (const auto& [k, p] : ref.cells)
        if (std::uniform_int_distribution<int>(0, 9)(gen.rng) == 0) del.push_back(p);
      for (const Vec& p : del) ref.cells.erase(ref.key(p));
      ASSERT_EQ(tree.remove_points(del), del.size());
    }
    ASSERT_EQ(tree.check_invariants(), "") << "step " << step;
    ASSERT_EQ(sorted(tree.points()), sorted(ref.points())) << "step " << step;
  }
  // The queries still agree after all of it.
  BruteForce bf{ref.points()};
  check_queries(tree, bf, gen, 50);
}

INSTANTIATE_TEST_SUITE_P(
    CloudsAndVoxels, IkdTreeDownsampling,
    ::testing::Combine(::testing::Values(Cloud::kUniform, Cloud::kClustered, Cloud::kPlanar),
                       ::testing::Values(0.2, 1.0),
                       ::testing::Values(VoxelKeep::kNearestCentre, VoxelKeep::kFirst)),
    [](const auto& info) {
      return cloud_name(std::get<0>(info.param)) +
             (std::get<1>(info.param) < 0.5 ? "Voxel20cm" : "Voxel1m") +
             keep_name(std::get<2>(info.param));
    });

TEST(IkdTreeDownsamplingEdges, NewPointReplacesOnlyIfStrictlyNearer) {
  IkdTreeParams params;
  params.downsample_voxel = 1.0;
  IkdTree tree(params);
  // Voxel [0,1)^3, centre (0.5,0.5,0.5).
  const std::vector<Vec> first{Vec(0.25f, 0.25f, 0.25f)};
  EXPECT_EQ(tree.insert(first), 1u);
  const std::vector<Vec> farther{Vec(0.95f, 0.95f, 0.95f)};
  EXPECT_EQ(tree.insert(farther), 0u);
  const std::vector<Vec> equal{Vec(0.75f, 0.75f, 0.75f)};  // mirror image: same distance
  EXPECT_EQ(tree.insert(equal), 0u);
  const std::vector<Vec> nearer{Vec(0.4f, 0.6f, 0.5f)};
  EXPECT_EQ(tree.insert(nearer), 1u);
  ASSERT_EQ(tree.points().size(), 1u);
  EXPECT_EQ(tree.points()[0], nearer[0]);
  // Negative coordinates: voxel [-1,0) has centre -0.5.
  const std::vector<Vec> neg{Vec(-0.5f, -0.5f, -0.5f), Vec(-0.01f, -0.01f, -0.01f)};
  EXPECT_EQ(tree.insert(neg), 1u);
  EXPECT_EQ(tree.size(), 2u);
  // Insert without downsampling adds everything; a downsampled insert then cleans the voxel.
  const std::vector<Vec> raw{Vec(0.2f, 0.2f, 0.2f), Vec(0.3f, 0.3f, 0.3f)};
  EXPECT_EQ(tree.insert(raw, false), 2u);
  EXPECT_EQ(tree.size(), 4u);
  const std::vector<Vec> again{Vec(0.05f, 0.05f, 0.05f)};
  EXPECT_EQ(tree.insert(again), 0u);
  std::vector<Vec> in_cell;
  tree.box_search({Vec::Zero(), Vec::Constant(0.999f)}, in_cell);
  ASSERT_EQ(in_cell.size(), 1u);
  EXPECT_EQ(in_cell[0], nearer[0]);
}

TEST(IkdTreeDownsamplingEdges, KeepFirstNeverReplacesAndLeavesSeveralPointsAlone) {
  IkdTreeParams params;
  params.downsample_voxel = 1.0;
  params.downsample_keep = VoxelKeep::kFirst;
  IkdTree tree(params);
  // Voxel [0,1)^3: whatever comes later, nearer its centre or not, the first point stays.
  const std::vector<Vec> first{Vec(0.95f, 0.95f, 0.95f)};
  EXPECT_EQ(tree.insert(first), 1u);
  for (const Vec& p : {Vec(0.5f, 0.5f, 0.5f), Vec(0.05f, 0.05f, 0.05f), Vec(0.95f, 0.95f, 0.95f)})
    EXPECT_EQ(tree.insert(std::vector<Vec>{p}), 0u);
  ASSERT_EQ(tree.points().size(), 1u);
  EXPECT_EQ(tree.points()[0], first[0]);
  // In one batch into an empty voxel ([-1,0)^3): the batch's first point.
  const std::vector<Vec> batch{Vec(-0.9f, -0.9f, -0.9f), Vec(-0.5f, -0.5f, -0.5f)};
  EXPECT_EQ(tree.insert(batch), 1u);
  std::vector<Vec> in_cell;
  tree.box_search({Vec::Constant(-0.999f), Vec::Constant(-0.001f)}, in_cell);
  ASSERT_EQ(in_cell.size(), 1u);
  EXPECT_EQ(in_cell[0], batch[0]);
  // A voxel holding several points (an insert without downsampling) keeps all of them.
  const std::vector<Vec> raw{Vec(0.2f, 0.2f, 0.2f), Vec(0.3f, 0.3f, 0.3f)};
  EXPECT_EQ(tree.insert(raw, false), 2u);
  EXPECT_EQ(tree.insert(std::vector<Vec>{Vec(0.5f, 0.5f, 0.5f)}), 0u);
  tree.box_search({Vec::Zero(), Vec::Constant(0.999f)}, in_cell);
  EXPECT_EQ(sorted(in_cell), sorted({first[0], raw[0], raw[1]}));
  EXPECT_EQ(tree.size(), 4u);
}

// ------------------------------------------------------------------ balance

enum class MapStart { kEmpty, kBuiltOnePerVoxel, kBuiltWithDuplicates };

/// The Mapper's use: a car driving loops over a 16 m ground patch, each rotation
/// (downsampled) mostly revisiting occupied voxels, so most points are compared with
/// a kept one and some replace it (in place or by delete + insert); plus the local-map
/// delete, point deletes and occasional inserts without downsampling. Checked against
/// the reference after every step, and all queries against brute force at the end.
class IkdTreeSteadyState
    : public ::testing::TestWithParam<std::tuple<MapStart, Rebuilds, VoxelKeep>> {};

TEST_P(IkdTreeSteadyState, RevisitedVoxelsMatchTheReference) {
  constexpr float kVoxel = 0.2f;
  const auto [start_kind, rebuilds, keep] = GetParam();
  IkdTreeParams params;
  params.downsample_voxel = kVoxel;
  params.downsample_keep = keep;
  IkdTree tree(with_rebuilds(params, rebuilds));
  MultiVoxelReference ref{{kVoxel, {}, keep == VoxelKeep::kFirst}, {}};
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  const auto ground = [&](float cx, float cy, float radius) {
    const float r = radius * std::sqrt(u(rng)), t = 6.2831853f * u(rng);
    return Vec(cx + r * std::cos(t), cy + r * std::sin(t), 0.1f * u(rng));
  };
  if (start_kind != MapStart::kEmpty) {
    std::vector<Vec> start;
    for (int i = 0; i < 80; ++i)
      for (int j = 0; j < 80; ++j) {
        const Vec corner(-8.f + kVoxel * float(i), -8.f + kVoxel * float(j), 0.f);
        // Kept off the voxel faces so float rounding cannot move it to a neighbour.
        start.push_back(corner +
                        Vec(0.02f + 0.16f * u(rng), 0.02f + 0.16f * u(rng), 0.1f * u(rng)));
        if (start_kind == MapStart::kBuiltWithDuplicates && u(rng) < 0.3f)
          start.push_back(corner +
                          Vec(0.02f + 0.16f * u(rng), 0.02f + 0.16f * u(rng), 0.1f * u(rng)));
      }
    tree.build(start);
    ref.add_raw(start);
  }
  for (int step = 0; step < 80; ++step) {
    const float angle = 0.3f * float(step);
    const float cx = 4.f * std::cos(angle), cy = 4.f * std::sin(angle);
    std::vector<Vec> rotation(1500);
    for (Vec& p : rotation) p = ground(cx, cy, 5.f);
    ASSERT_EQ(tree.insert(rotation), ref.insert(rotation)) << "step " << step;
    if (step % 10 == 9) {
      const AlignedBox local{Vec(cx - 6.f, cy - 6.f, -1.f), Vec(cx + 6.f, cy + 6.f, 1.f)};
      ASSERT_EQ(tree.remove_outside(local), ref.remove_outside(local)) << "step " << step;
    }
    if (step % 7 == 3) {
      std::vector<Vec> del;
      for (const Vec& p : ref.points())
        if (u(rng) < 0.05f) del.push_back(p);
      for (const Vec& p : del) {
        auto& v = ref.cells[ref.keys.key(p)];
        v.erase(std::remove(v.begin(), v.end(), p), v.end());
      }
      ASSERT_EQ(tree.remove_points(del), del.size()) << "step " << step;
    }
    if (step % 13 == 5) {
      std::vector<Vec> raw(50);
      for (Vec& p : raw) p = ground(cx, cy, 3.f);
      ASSERT_EQ(tree.insert(raw, false), raw.size());
      ref.add_raw(raw);
    }
    ASSERT_EQ(tree.check_invariants(), "") << "step " << step;
    ASSERT_EQ(sorted(tree.points()), sorted(ref.points())) << "step " << step;
  }
  BruteForce bf{ref.points()};
  ASSERT_EQ(tree.size(), bf.pts.size());
  std::vector<Neighbour> got;
  std::vector<Vec> found;
  for (int i = 0; i < 300; ++i) {
    const Vec q = ground(0.f, 0.f, 9.f) + Vec(0.f, 0.f, 0.3f * u(rng));
    const int k = 1 + i % 8;
    const float max_d = i % 3 == 0 ? std::numeric_limits<float>::infinity() : 0.5f;
    tree.knn(q, k, max_d, got);
    expect_same_knn(got, bf.knn(q, k, max_d), k, bf.pts, q);
    tree.radius_search(q, 0.6f, found);
    ASSERT_EQ(sorted(found), sorted(bf.radius(q, 0.6f)));
    const AlignedBox b{q - Vec(0.7f, 0.4f, 0.2f), q + Vec(0.3f, 0.9f, 0.2f)};
    tree.box_search(b, found);
    ASSERT_EQ(sorted(found), sorted(bf.box(b)));
  }
  expect_incremental_used(tree, rebuilds);
}

std::string start_name(MapStart s) {
  switch (s) {
    case MapStart::kEmpty:
      return "FromEmpty";
    case MapStart::kBuiltOnePerVoxel:
      return "FromBuildOnePerVoxel";
    case MapStart::kBuiltWithDuplicates:
      return "FromBuildWithDuplicates";
  }
  return "?";
}

const auto steady_state_name = [](const auto& info) {
  return start_name(std::get<0>(info.param)) + rebuilds_name(std::get<1>(info.param)) +
         keep_name(std::get<2>(info.param));
};
INSTANTIATE_TEST_SUITE_P(
    Starts, IkdTreeSteadyState,
    ::testing::Combine(::testing::Values(MapStart::kEmpty, MapStart::kBuiltOnePerVoxel,
                                         MapStart::kBuiltWithDuplicates),
                       ::testing::Values(Rebuilds::kDefault, Rebuilds::kAtOnce,
                                         Rebuilds::kIncremental, Rebuilds::kIncrementalCrawl,
                                         Rebuilds::kIncrementalOneStep),
                       ::testing::Values(VoxelKeep::kNearestCentre)),
    steady_state_name);
// The Mapper's default rule: every start, the default and the incremental rebuilds.
INSTANTIATE_TEST_SUITE_P(
    StartsKeepFirst, IkdTreeSteadyState,
    ::testing::Combine(::testing::Values(MapStart::kEmpty, MapStart::kBuiltOnePerVoxel,
                                         MapStart::kBuiltWithDuplicates),
                       ::testing::Values(Rebuilds::kDefault, Rebuilds::kIncremental),
                       ::testing::Values(VoxelKeep::kFirst)),
    steady_state_name);

/// The odometry's use: slices of a 25 m ground disc inserted while the car drives on
/// (the map grows at its front, so the rebuilds after one-sided growth leave the
/// growing side the smaller share) and the local box that follows it. Contents match
/// the voxel reference after every step, the criteria keep the depth near log2 n, and
/// the queries agree with brute force at the end.
class IkdTreeDrivingForward : public ::testing::TestWithParam<Rebuilds> {};

TEST_P(IkdTreeDrivingForward, GrowthAtTheFrontStaysBalancedAndExact) {
  constexpr float kVoxel = 0.2f;
  IkdTreeParams params;
  params.downsample_voxel = kVoxel;
  IkdTree tree(with_rebuilds(params, GetParam()));
  VoxelReference ref{kVoxel, {}};
  std::mt19937 rng(47);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  AlignedBox box{Vec::Zero(), Vec::Zero()};
  for (int step = 0; step < 400; ++step) {
    const float car_x = 0.3f * float(step);
    const float a0 = 0.6283185f * float(step % 10);
    std::vector<Vec> slice(600);
    for (Vec& p : slice) {
      const float r = 15.f * std::sqrt(u(rng)), t = a0 + 0.6283185f * u(rng);
      p = Vec(car_x + r * std::cos(t), r * std::sin(t), 0.1f * u(rng));
    }
    if (step % 50 == 0) {  // the local box moves with the car
      box = {Vec(car_x - 30.f, -30.f, -1.f), Vec(car_x + 30.f, 30.f, 1.f)};
      std::size_t expected = 0;
      for (auto it = ref.cells.begin(); it != ref.cells.end();) {
        if (!in_box(it->second, box)) {
          it = ref.cells.erase(it);
          ++expected;
        } else {
          ++it;
        }
      }
      ASSERT_EQ(tree.remove_outside(box), expected) << "step " << step;
    }
    ASSERT_EQ(tree.insert(slice), ref.insert(slice)) << "step " << step;
    if (step % 20 == 19) {
      ASSERT_EQ(tree.check_invariants(), "") << "step " << step;
      ASSERT_EQ(sorted(tree.points()), sorted(ref.points())) << "step " << step;
      // (Not with kIncremental: its 200 points of rebuild work per update are fewer
      // than the 600 inserted, so its rebuilds cannot keep pace and the waiting
      // violators deepen the tree; only the contents are checked there.)
      if (GetParam() != Rebuilds::kIncremental) {
        EXPECT_LE(tree.depth(), int(1.5 * log2n(tree.node_count())) + 3) << "step " << step;
      }
    }
  }
  BruteForce bf{ref.points()};
  std::vector<Neighbour> got;
  for (int i = 0; i < 200; ++i) {
    const Vec q(100.f + 30.f * u(rng), 30.f * u(rng) - 15.f, 0.3f * u(rng));
    const float max_d = i % 2 == 0 ? 1.f : std::numeric_limits<float>::infinity();
    tree.knn(q, 5, max_d, got);
    expect_same_knn(got, bf.knn(q, 5, max_d), 5, bf.pts, q);
  }
  expect_incremental_used(tree, GetParam());
}

INSTANTIATE_TEST_SUITE_P(Rebuilds, IkdTreeDrivingForward,
                         ::testing::Values(Rebuilds::kDefault, Rebuilds::kAtOnce,
                                           Rebuilds::kIncremental, Rebuilds::kIncrementalOneStep),
                         [](const auto& info) { return rebuilds_name(info.param); });

/// Beyond +-2^20 voxels the packed voxel index cannot hold a point; the tree falls
/// back to the box search and must still downsample exactly.
TEST(IkdTreeDownsamplingEdges, PointsBeyondTheVoxelIndexRangeStillDownsample) {
  IkdTreeParams params;
  params.downsample_voxel = 0.001;  // index range +-1048 m
  IkdTree tree(params);
  VoxelReference ref{0.001, {}};
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.f, 0.05f);
  for (int step = 0; step < 6; ++step) {
    std::vector<Vec> batch;
    const float x0 = step < 3 ? 10.f : 5000.f;  // inside, then beyond the index range
    for (int i = 0; i < 400; ++i) batch.emplace_back(x0 + u(rng), u(rng), u(rng));
    ASSERT_EQ(tree.insert(batch), ref.insert(batch)) << "step " << step;
    ASSERT_EQ(tree.check_invariants(), "") << "step " << step;
    ASSERT_EQ(sorted(tree.points()), sorted(ref.points())) << "step " << step;
  }
}

/// The voxel index keeps, per voxel, a float upper bound of its point's squared
/// distance to the centre and drops candidates at least that far without reading the
/// point. Near-ties (distances a float ulp apart or equal in float but not in double)
/// must still be decided exactly: strictly nearer wins, equal or farther loses.
TEST(IkdTreeDownsamplingEdges, NearTiesAreDecidedExactlyNotByTheIndexHint) {
  IkdTreeParams params;
  params.downsample_voxel = 1.0;
  IkdTree tree(params);
  VoxelReference ref{1.0, {}};
  std::mt19937 rng(31);
  std::uniform_real_distribution<float> off(0.05f, 0.45f);
  std::uniform_int_distribution<int> nudge(-2, 2);
  std::vector<Vec> first, later;
  for (int i = 0; i < 3000; ++i) {
    // Voxel (i % 60, i / 60, 0); the kept point at an offset d from the centre.
    const Vec centre(0.5f + float(i % 60), 0.5f + float(i / 60), 0.5f);
    const Vec d(off(rng), off(rng), off(rng));
    first.push_back(centre + d);
    // Candidates: d mirrored and permuted (the same distance, or one rounding apart),
    // then one coordinate moved by a few ulps either way.
    for (int c = 0; c < 3; ++c) {
      Vec e(d[(c + 1) % 3], d[(c + 2) % 3], d[c]);
      e[c] = -e[c];
      float& x = e[(c + i) % 3];
      for (int k = nudge(rng); k != 0; k += k > 0 ? -1 : 1)
        x = std::nextafter(x, k > 0 ? 1.f : -1.f);
      later.push_back(centre + e);
    }
  }
  ASSERT_EQ(tree.insert(first), ref.insert(first));
  std::shuffle(later.begin(), later.end(), rng);
  for (std::size_t b = 0; b < later.size(); b += 1000) {
    const std::vector<Vec> batch(later.begin() + std::ptrdiff_t(b),
                                 later.begin() + std::ptrdiff_t(std::min(b + 1000, later.size())));
    ASSERT_EQ(tree.insert(batch), ref.insert(batch)) << "batch " << b;
    ASSERT_EQ(sorted(tree.points()), sorted(ref.points())) << "batch " << b;
  }
  ASSERT_EQ(tree.check_invariants(), "");
}

/// build() puts its split planes on voxel faces where the balance allows it, so every
/// voxel of a map with one point per voxel lies in one leaf's cell: revisiting the map
/// with a nearer point in each voxel replaces every point in place (no slot is added,
/// none deleted), and the result is exactly the reference's.
TEST(IkdTreeSteadyStateBuilt, RevisitingABuiltMapReplacesPointsInPlace) {
  constexpr float kVoxel = 0.2f;
  IkdTreeParams params;
  params.downsample_voxel = kVoxel;
  IkdTree tree(params);
  VoxelReference ref{kVoxel, {}};
  std::mt19937 rng(41);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<Vec> map, nearer;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j) {
      const Vec centre(kVoxel * (float(i) - 100.f + 0.5f), kVoxel * (float(j) - 100.f + 0.5f),
                       0.5f * kVoxel);
      // Kept off the voxel faces so float rounding cannot move it to a neighbour.
      const Vec d = kVoxel * Vec(0.4f * u(rng) - 0.2f, 0.4f * u(rng) - 0.2f, 0.4f * u(rng) - 0.2f);
      map.push_back(centre + d);
      nearer.push_back(centre + 0.5f * d);
    }
  tree.build(map);
  ref.insert(map);
  const std::size_t slots = tree.node_count();
  std::shuffle(nearer.begin(), nearer.end(), rng);
  ASSERT_EQ(tree.insert(nearer), ref.insert(nearer));
  EXPECT_EQ(tree.insert(nearer), 0u);  // the same points again: none is strictly nearer
  EXPECT_EQ(tree.node_count(), slots);
  EXPECT_EQ(tree.size(), map.size());
  ASSERT_EQ(tree.check_invariants(), "");
  ASSERT_EQ(sorted(tree.points()), sorted(ref.points()));
  BruteForce bf{ref.points()};
  std::vector<Neighbour> got;
  for (int i = 0; i < 200; ++i) {
    const Vec q(40.f * u(rng) - 20.f, 40.f * u(rng) - 20.f, 0.3f * u(rng));
    tree.knn(q, 5, i % 2 == 0 ? 0.5f : std::numeric_limits<float>::infinity(), got);
    expect_same_knn(got, bf.knn(q, 5, i % 2 == 0 ? 0.5f : std::numeric_limits<float>::infinity()),
                    5, bf.pts, q);
  }
}

/// Split planes of a build come from a histogram of voxel slabs: a cloud spread over
/// many orders of magnitude (most slabs empty, one holding most points) or piled in
/// one voxel must still build a balanced, exact tree.
}  // namespace
