// The IkdTree tests' independent references and generators (brute-force point list, voxel
// maps), shared by ikd_tree_test.cpp and ikd_tree_downsample_test.cpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "limo/ikd_tree.hpp"

namespace ikd_test {

using limo::AlignedBox;
using limo::IkdTree;
using limo::IkdTreeParams;
using limo::Neighbour;
using Vec = Eigen::Vector3f;

// ------------------------------------------------------------------ references

inline bool less_xyz(const Vec& a, const Vec& b) {
  return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
}

inline std::vector<Vec> sorted(std::vector<Vec> v) {
  std::sort(v.begin(), v.end(), less_xyz);
  return v;
}

inline float dist2(const Vec& a, const Vec& b) {
  const float dx = a.x() - b.x(), dy = a.y() - b.y(), dz = a.z() - b.z();
  return dx * dx + dy * dy + dz * dz;
}

inline bool in_box(const Vec& p, const AlignedBox& b) {
  for (int i = 0; i < 3; ++i)
    if (p[i] < b.min[i] || p[i] > b.max[i]) return false;
  return true;
}

/// The reference map: a plain multiset of points, every query a full scan.
struct BruteForce {
  std::vector<Vec> pts;

  std::size_t remove_if_pred(const auto& pred) {
    const auto end = std::remove_if(pts.begin(), pts.end(), pred);
    const std::size_t n = std::size_t(pts.end() - end);
    pts.erase(end, pts.end());
    return n;
  }
  std::size_t remove_point(const Vec& p) {
    return remove_if_pred([&](const Vec& x) { return x == p; });
  }
  std::size_t remove_box(const AlignedBox& b) {
    return remove_if_pred([&](const Vec& x) { return in_box(x, b); });
  }
  std::size_t remove_outside(const AlignedBox& b) {
    return remove_if_pred([&](const Vec& x) { return !in_box(x, b); });
  }
  std::vector<Neighbour> knn(const Vec& q, int k, float max_d) const {
    std::vector<Neighbour> all;
    for (const Vec& p : pts) {
      const float d = dist2(p, q);
      if (d <= max_d * max_d) all.push_back({p, d});
    }
    std::sort(all.begin(), all.end(), [](const Neighbour& a, const Neighbour& b) {
      if (a.squared_distance != b.squared_distance) return a.squared_distance < b.squared_distance;
      return less_xyz(a.point, b.point);
    });
    if (all.size() > std::size_t(k)) {
      // Keep ties at the boundary visible to the caller via one extra element.
      all.resize(std::size_t(k) + 1);
    }
    return all;
  }
  std::vector<Vec> radius(const Vec& q, float r) const {
    std::vector<Vec> out;
    for (const Vec& p : pts)
      if (dist2(p, q) <= r * r) out.push_back(p);
    return out;
  }
  std::vector<Vec> box(const AlignedBox& b) const {
    std::vector<Vec> out;
    for (const Vec& p : pts)
      if (in_box(p, b)) out.push_back(p);
    return out;
  }
};

/// Compares a tree kNN answer with the reference one (which holds k+1 entries when
/// more exist). Distances must agree exactly; the points too, unless the k-th and
/// (k+1)-th reference distances tie (then any of the tied points is correct).
inline void expect_same_knn(const std::vector<Neighbour>& got, std::vector<Neighbour> ref, int k,
                            const std::vector<Vec>& all_points, const Vec& q) {
  const bool tie_at_boundary =
      ref.size() > std::size_t(k) &&
      ref[std::size_t(k)].squared_distance == ref[std::size_t(k) - 1].squared_distance;
  if (ref.size() > std::size_t(k)) ref.resize(std::size_t(k));
  ASSERT_EQ(got.size(), ref.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].squared_distance, ref[i].squared_distance)
        << "rank " << i << " got " << got[i].point.transpose() << " ref "
        << ref[i].point.transpose() << " got0 " << got[0].point.transpose() << " ref0 "
        << ref[0].point.transpose() << " q " << q.transpose();
    ASSERT_EQ(got[i].squared_distance, dist2(got[i].point, q));
    ASSERT_TRUE(std::find(all_points.begin(), all_points.end(), got[i].point) != all_points.end());
  }
  if (!tie_at_boundary) {
    std::vector<Vec> a, b;
    for (const auto& n : got) a.push_back(n.point);
    for (const auto& n : ref) b.push_back(n.point);
    ASSERT_EQ(sorted(a), sorted(b));
  }
}

// ------------------------------------------------------------------ point sets

enum class Cloud { kUniform, kClustered, kPlanar };

inline std::string cloud_name(Cloud c) {
  switch (c) {
    case Cloud::kUniform:
      return "Uniform";
    case Cloud::kClustered:
      return "Clustered";
    case Cloud::kPlanar:
      return "Planar";
  }
  return "?";
}

/// Points in a 40 m cube (uniform), in tight Gaussian blobs, or on the plane z = 0
/// with coordinates on a 1 cm grid (many equal coordinates and exact duplicates).
struct CloudGen {
  Cloud kind;
  std::mt19937 rng;
  std::vector<Vec> centres;

  CloudGen(Cloud k, unsigned seed) : kind(k), rng(seed) {
    std::uniform_real_distribution<float> u(-20.f, 20.f);
    for (int i = 0; i < 8; ++i) centres.emplace_back(u(rng), u(rng), u(rng));
  }
  Vec operator()() {
    std::uniform_real_distribution<float> u(-20.f, 20.f);
    switch (kind) {
      case Cloud::kUniform:
        return {u(rng), u(rng), u(rng)};
      case Cloud::kClustered: {
        std::normal_distribution<float> n(0.f, 0.5f);
        const Vec& c = centres[std::uniform_int_distribution<std::size_t>(0, 7)(rng)];
        return c + Vec(n(rng), n(rng), n(rng));
      }
      case Cloud::kPlanar: {
        std::uniform_int_distribution<int> g(-500, 500);
        return {0.01f * float(g(rng)), 0.01f * float(g(rng)), 0.f};
      }
    }
    return Vec::Zero();
  }
  std::vector<Vec> batch(std::size_t n) {
    std::vector<Vec> v(n);
    for (auto& p : v) p = (*this)();
    return v;
  }
  AlignedBox random_box(float max_edge) {
    const Vec c = (*this)();
    std::uniform_real_distribution<float> e(0.1f, max_edge);
    const Vec half(e(rng), e(rng), e(rng));
    return {c - half, c + half};
  }
};

// ------------------------------------------------------------------ rebuild modes

/// How large rebuilds run: the defaults; all at once; or (tiny thresholds) nearly
/// every rebuild spread over several updates, so most updates and queries meet a
/// pending rebuild (snapshot, build steps, log replay at the swap).
enum class Rebuilds { kDefault, kAtOnce, kIncremental, kIncrementalCrawl, kIncrementalOneStep };

inline std::string rebuilds_name(Rebuilds r) {
  switch (r) {
    case Rebuilds::kDefault:
      return "DefaultRebuilds";
    case Rebuilds::kAtOnce:
      return "AtOnce";
    case Rebuilds::kIncremental:
      return "Incremental";
    case Rebuilds::kIncrementalCrawl:
      return "IncrementalCrawl";
    case Rebuilds::kIncrementalOneStep:
      return "IncrementalOneStep";
  }
  return "?";
}

inline IkdTreeParams with_rebuilds(IkdTreeParams p, Rebuilds r) {
  if (r == Rebuilds::kAtOnce) p.incremental_rebuild_size = 0;
  if (r == Rebuilds::kIncremental || r == Rebuilds::kIncrementalCrawl ||
      r == Rebuilds::kIncrementalOneStep) {
    p.incremental_rebuild_size = 64;
  }
  if (r == Rebuilds::kIncremental) p.rebuild_step_work = 200;
  // One point per step: the replay only keeps pace by the "twice the growth" rule.
  if (r == Rebuilds::kIncrementalCrawl) p.rebuild_step_work = 1;
  if (r == Rebuilds::kIncrementalOneStep) p.rebuild_step_work = 1'000'000;
  return p;
}

/// In the incremental modes the incremental path must have run (else the test
/// would not cover it).
inline void expect_incremental_used(const IkdTree& tree, Rebuilds r) {
  // (A slow one may be superseded or still pending at the end: started is the check.)
  if (r != Rebuilds::kDefault && r != Rebuilds::kAtOnce) {
    EXPECT_GT(tree.stats().started_incremental_rebuilds, 0u);
  }
  if (r == Rebuilds::kIncrementalOneStep) {
    EXPECT_GT(tree.stats().incremental_rebuilds, 0u);
  }
  if (r == Rebuilds::kAtOnce) {
    EXPECT_EQ(tree.stats().incremental_rebuilds, 0u);
  }
}

// ------------------------------------------------------------------ query/delete suite

inline void check_queries(const IkdTree& tree, const BruteForce& ref, CloudGen& gen,
                          int n_queries) {
  ASSERT_EQ(tree.check_invariants(), "");
  ASSERT_EQ(tree.size(), ref.pts.size());
  ASSERT_EQ(sorted(tree.points()), sorted(ref.pts));
  std::vector<Neighbour> got;
  std::vector<Vec> found;
  std::uniform_int_distribution<int> kd(1, 12);
  std::uniform_real_distribution<float> md(0.2f, 6.f);
  for (int i = 0; i < n_queries; ++i) {
    const Vec q = gen() + Vec(0.05f, -0.03f, 0.02f) * float(i % 3);
    const int k = kd(gen.rng);
    const float max_d = (i % 4 == 0) ? std::numeric_limits<float>::infinity() : md(gen.rng);
    tree.knn(q, k, max_d, got);
    expect_same_knn(got, ref.knn(q, k, max_d), k, ref.pts, q);

    const float r = md(gen.rng);
    tree.radius_search(q, r, found);
    ASSERT_EQ(sorted(found), sorted(ref.radius(q, r)));

    const AlignedBox b = gen.random_box(5.f);
    tree.box_search(b, found);
    ASSERT_EQ(sorted(found), sorted(ref.box(b)));
  }
}

using VoxelKey = std::array<long long, 3>;

/// Reference voxel map: one point per voxel; a new point replaces the kept one only
/// if strictly nearer the voxel centre, or with keep_first never (the first stays).
struct VoxelReference {
  double voxel;
  std::map<VoxelKey, Vec> cells;
  bool keep_first = false;

  VoxelKey key(const Vec& p) const {
    return {(long long)std::floor(double(p.x()) / voxel),
            (long long)std::floor(double(p.y()) / voxel),
            (long long)std::floor(double(p.z()) / voxel)};
  }
  double d2(const Vec& p, const VoxelKey& k) const {
    double s = 0;
    for (int i = 0; i < 3; ++i) {
      const double c = (double(k[i]) + 0.5) * voxel;
      s += (double(p[i]) - c) * (double(p[i]) - c);
    }
    return s;
  }
  std::size_t insert(const std::vector<Vec>& pts) {
    std::size_t added_or_replaced = 0;
    std::map<VoxelKey, bool> changed;
    for (const Vec& p : pts) {
      const VoxelKey k = key(p);
      auto it = cells.find(k);
      if (it == cells.end() || (!keep_first && d2(p, k) < d2(it->second, k))) {
        cells[k] = p;
        changed[k] = true;
      }
    }
    added_or_replaced = changed.size();
    return added_or_replaced;
  }
  std::vector<Vec> points() const {
    std::vector<Vec> v;
    for (const auto& [k, p] : cells) v.push_back(p);
    return v;
  }
};

inline double log2n(std::size_t n) {
  return std::log2(double(std::max<std::size_t>(n, 2)));
}

// ------------------------------------------------------------------ the Mapper's steady state

/// Reference for downsampling on a map that may hold several points per voxel (after
/// build() or an insert without downsampling): a touched voxel ends with the nearest
/// of its points and the batch's, the batch's point only if strictly nearer; with
/// keys.keep_first an empty voxel takes the batch's first point and an occupied one
/// keeps all it holds.
struct MultiVoxelReference {
  VoxelReference keys;
  std::map<VoxelKey, std::vector<Vec>> cells;

  void add_raw(const std::vector<Vec>& pts) {
    for (const Vec& p : pts) cells[keys.key(p)].push_back(p);
  }
  std::size_t insert(const std::vector<Vec>& pts) {
    std::map<VoxelKey, Vec> winner;  // the batch's first nearest point per voxel
    for (const Vec& p : pts) {
      const VoxelKey k = keys.key(p);
      auto it = winner.find(k);
      if (it == winner.end()) {
        winner.emplace(k, p);
      } else if (!keys.keep_first && keys.d2(p, k) < keys.d2(it->second, k)) {
        it->second = p;
      }
    }
    std::size_t won = 0;
    for (const auto& [k, p] : winner) {
      std::vector<Vec>& kept = cells[k];
      if (keys.keep_first) {  // only an empty voxel takes the batch's first point
        if (kept.empty()) {
          kept = {p};
          ++won;
        }
        continue;
      }
      const Vec* best = nullptr;
      for (const Vec& q : kept)
        if (best == nullptr || keys.d2(q, k) < keys.d2(*best, k)) best = &q;
      if (best == nullptr || keys.d2(p, k) < keys.d2(*best, k)) {
        kept = {p};
        ++won;
      } else {
        kept = {*best};
      }
    }
    return won;
  }
  std::size_t remove_outside(const AlignedBox& b) {
    std::size_t n = 0;
    for (auto& [k, v] : cells) {
      const auto end =
          std::remove_if(v.begin(), v.end(), [&](const Vec& p) { return !in_box(p, b); });
      n += std::size_t(v.end() - end);
      v.erase(end, v.end());
    }
    return n;
  }
  std::vector<Vec> points() const {
    std::vector<Vec> out;
    for (const auto& [k, v] : cells) out.insert(out.end(), v.begin(), v.end());
    return out;
  }
};

}  // namespace ikd_test
