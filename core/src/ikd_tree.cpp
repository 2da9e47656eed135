// Incremental kd-tree (ikd-Tree paper, Cai, Xu, Zhang 2021). See ikd_tree.hpp.
//
// Invariants kept by every update:
//  * each node stores size/invalid counts and the bounding box of the *valid* points
//    of its subtree; all queries prune on that box only, so correctness never depends
//    on the split planes (which only matter for balance);
//  * `tree_deleted` is a lazy label (paper §III-C "lazy labels"): when set on a node,
//    the node's own fields are up to date but its descendants may be stale until
//    push_down() hands the label to the children. Queries stop at such nodes; every
//    update calls push_down() before descending and pull_up() on the way back;
//  * after each update the nodes it touched are checked top-down by rebalance(), and
//    the topmost one that breaks the balance or delete criterion is rebuilt (paper
//    §III-D "re-building"), so one update rebuilds every subtree at most once.
#include "limo/ikd_tree.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace limo {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

bool is_finite(const Eigen::Vector3f& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

float squared_distance(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const float dx = a.x() - b.x();
  const float dy = a.y() - b.y();
  const float dz = a.z() - b.z();
  return dx * dx + dy * dy + dz * dz;
}

/// Squared distance from q to the box [lo, hi]; +inf for an empty box (lo > hi).
float box_squared_distance(const Eigen::Vector3f& q, const Eigen::Vector3f& lo,
                           const Eigen::Vector3f& hi) {
  float sum = 0.f;
  for (int i = 0; i < 3; ++i) {
    const float d = std::max({lo[i] - q[i], 0.f, q[i] - hi[i]});
    sum += d * d;
  }
  return sum;
}

bool inside(const Eigen::Vector3f& p, const AlignedBox& b) {
  return (p.array() >= b.min.array()).all() && (p.array() <= b.max.array()).all();
}

bool box_inside(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, const AlignedBox& b) {
  return (lo.array() >= b.min.array()).all() && (hi.array() <= b.max.array()).all();
}

bool box_disjoint(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, const AlignedBox& b) {
  return (lo.array() > b.max.array()).any() || (hi.array() < b.min.array()).any();
}

void check_query_point(const Eigen::Vector3f& q, const char* fn) {
  if (!is_finite(q))
    throw std::invalid_argument(std::string("IkdTree::") + fn + ": non-finite query point");
}

void check_box(const AlignedBox& b, const char* fn) {
  if (!is_finite(b.min) || !is_finite(b.max))
    throw std::invalid_argument(std::string("IkdTree::") + fn + ": non-finite box corner");
  if ((b.min.array() > b.max.array()).any())
    throw std::invalid_argument(std::string("IkdTree::") + fn + ": box min > max");
}

/// Voxel index of p: the grid is aligned at integer multiples of the voxel edge.
using VoxelKey = std::array<std::int64_t, 3>;

VoxelKey voxel_of(const Eigen::Vector3f& p, double voxel) {
  return {static_cast<std::int64_t>(std::floor(double(p.x()) / voxel)),
          static_cast<std::int64_t>(std::floor(double(p.y()) / voxel)),
          static_cast<std::int64_t>(std::floor(double(p.z()) / voxel))};
}

double squared_distance_to_centre(const Eigen::Vector3f& p, const VoxelKey& k, double voxel) {
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double d = double(p[i]) - (double(k[i]) + 0.5) * voxel;
    sum += d * d;
  }
  return sum;
}

struct VoxelHash {
  std::size_t operator()(const VoxelKey& k) const {
    // Large primes (Teschner et al. 2003 spatial hashing).
    return std::size_t(k[0] * 73856093LL) ^ std::size_t(k[1] * 19349663LL) ^
           std::size_t(k[2] * 83492791LL);
  }
};

}  // namespace

IkdTree::IkdTree(IkdTreeParams params) : params_(params) {
  if (!(params_.alpha_balance > 0.5 && params_.alpha_balance < 1.0))
    throw std::invalid_argument("IkdTreeParams::alpha_balance must be in (0.5, 1)");
  if (!(params_.alpha_delete > 0.0 && params_.alpha_delete < 1.0))
    throw std::invalid_argument("IkdTreeParams::alpha_delete must be in (0, 1)");
  if (!std::isfinite(params_.downsample_voxel))
    throw std::invalid_argument("IkdTreeParams::downsample_voxel must be finite");
}

// ---------------------------------------------------------------- public updates

void IkdTree::build(std::span<const Eigen::Vector3f> points) {
  nodes_.clear();
  free_.clear();
  stats_ = {};
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(points.size());
  for (const auto& p : points) {
    if (is_finite(p)) {
      pts.push_back(p);
    } else {
      ++stats_.rejected_nonfinite;
    }
  }
  nodes_.reserve(pts.size());
  root_ = build_rec(pts, 0, pts.size());
}

std::size_t IkdTree::insert(std::span<const Eigen::Vector3f> points, bool downsample) {
  if (downsample && params_.downsample_voxel > 0.0) return insert_downsampled(points);
  std::size_t added = 0;
  for (const auto& p : points) {
    if (add_point(p)) ++added;
  }
  return added;
}

std::size_t IkdTree::remove_points(std::span<const Eigen::Vector3f> points) {
  std::size_t removed = 0;
  for (const auto& p : points) {
    if (!is_finite(p)) continue;  // cannot be in the tree
    removed += erase(
        [&p](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
          return ((p.array() < lo.array()).any() || (p.array() > hi.array()).any())
                     ? Overlap::kNone
                     : Overlap::kSome;
        },
        [&p](const Eigen::Vector3f& x) { return (x.array() == p.array()).all(); });
  }
  return removed;
}

std::size_t IkdTree::remove_box(const AlignedBox& box) {
  check_box(box, "remove_box");
  return erase(
      [&box](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
        if (box_disjoint(lo, hi, box)) return Overlap::kNone;
        return box_inside(lo, hi, box) ? Overlap::kAll : Overlap::kSome;
      },
      [&box](const Eigen::Vector3f& x) { return inside(x, box); });
}

std::size_t IkdTree::remove_outside(const AlignedBox& keep) {
  check_box(keep, "remove_outside");
  return erase(
      [&keep](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
        if (box_inside(lo, hi, keep)) return Overlap::kNone;
        return box_disjoint(lo, hi, keep) ? Overlap::kAll : Overlap::kSome;
      },
      [&keep](const Eigen::Vector3f& x) { return !inside(x, keep); });
}

// ---------------------------------------------------------------- public queries

void IkdTree::knn(const Eigen::Vector3f& q, int k, float max_distance,
                  std::vector<Neighbor>& out) const {
  check_query_point(q, "knn");
  if (k <= 0)
    throw std::invalid_argument("IkdTree::knn: k must be positive, got " + std::to_string(k));
  if (std::isnan(max_distance) || max_distance < 0.f)
    throw std::invalid_argument("IkdTree::knn: max_distance must be >= 0");
  out.clear();
  out.reserve(std::size_t(k));
  if (root_ == kNone) return;
  float worst = max_distance * max_distance;  // +inf stays +inf
  const Node& r = nodes_[root_];
  if (!r.tree_deleted && box_squared_distance(q, r.box_min, r.box_max) <= worst)
    knn_rec(root_, q, std::size_t(k), worst, out);
}

void IkdTree::radius_search(const Eigen::Vector3f& q, float radius,
                            std::vector<Eigen::Vector3f>& out) const {
  check_query_point(q, "radius_search");
  if (std::isnan(radius) || radius < 0.f)
    throw std::invalid_argument("IkdTree::radius_search: radius must be >= 0");
  out.clear();
  const float r2 = radius * radius;
  // Box visit over the ball's bounding box, then the exact ball test on each point.
  const AlignedBox bb{q.array() - radius, q.array() + radius};
  box_visit(root_, bb, [&](const Eigen::Vector3f& p) {
    if (squared_distance(p, q) <= r2) out.push_back(p);
  });
}

void IkdTree::box_search(const AlignedBox& box, std::vector<Eigen::Vector3f>& out) const {
  check_box(box, "box_search");
  out.clear();
  box_visit(root_, box, [&](const Eigen::Vector3f& p) { out.push_back(p); });
}

std::size_t IkdTree::size() const {
  return root_ == kNone ? 0 : nodes_[root_].size - nodes_[root_].invalid;
}

std::size_t IkdTree::node_count() const {
  return root_ == kNone ? 0 : nodes_[root_].size;
}

int IkdTree::depth() const {
  return depth_rec(root_);
}

std::vector<Eigen::Vector3f> IkdTree::points() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(size());
  collect_valid(root_, out);
  return out;
}

// ---------------------------------------------------------------- construction

std::int32_t IkdTree::new_node(const Eigen::Vector3f& p) {
  std::int32_t idx;
  if (!free_.empty()) {
    idx = free_.back();
    free_.pop_back();
  } else {
    if (nodes_.size() >= std::size_t(std::numeric_limits<std::int32_t>::max()))
      throw std::length_error("IkdTree: too many nodes");
    idx = std::int32_t(nodes_.size());
    nodes_.emplace_back();
  }
  Node& n = nodes_[idx];
  n.left = kNone;
  n.right = kNone;
  n.size = 1;
  n.invalid = 0;
  n.axis = 0;
  n.deleted = false;
  n.tree_deleted = false;
  n.touched = false;
  n.point = p;
  n.box_min = p;
  n.box_max = p;
  return idx;
}

/// Balanced build of pts[lo, hi): split at the median of the widest axis.
std::int32_t IkdTree::build_rec(std::vector<Eigen::Vector3f>& pts, std::size_t lo, std::size_t hi) {
  if (lo >= hi) return kNone;
  Eigen::Vector3f mn = pts[lo], mx = pts[lo];
  for (std::size_t i = lo + 1; i < hi; ++i) {
    mn = mn.cwiseMin(pts[i]);
    mx = mx.cwiseMax(pts[i]);
  }
  int axis;
  (mx - mn).maxCoeff(&axis);
  const std::size_t mid = lo + (hi - lo) / 2;
  std::nth_element(
      pts.begin() + std::ptrdiff_t(lo), pts.begin() + std::ptrdiff_t(mid),
      pts.begin() + std::ptrdiff_t(hi),
      [axis](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return a[axis] < b[axis]; });
  const std::int32_t idx = new_node(pts[mid]);
  nodes_[idx].axis = std::uint8_t(axis);
  const std::int32_t left = build_rec(pts, lo, mid);
  const std::int32_t right = build_rec(pts, mid + 1, hi);
  nodes_[idx].left = left;
  nodes_[idx].right = right;
  pull_up(idx);
  return idx;
}

void IkdTree::collect_valid(std::int32_t idx, std::vector<Eigen::Vector3f>& out) const {
  if (idx == kNone) return;
  const Node& n = nodes_[idx];
  if (n.tree_deleted) return;
  collect_valid(n.left, out);
  if (!n.deleted) out.push_back(n.point);
  collect_valid(n.right, out);
}

void IkdTree::free_subtree(std::int32_t idx) {
  if (idx == kNone) return;
  free_subtree(nodes_[idx].left);
  free_subtree(nodes_[idx].right);
  free_.push_back(idx);
}

/// Replaces the subtree at idx by a balanced one over its valid points.
std::int32_t IkdTree::rebuild(std::int32_t idx) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t nodes = nodes_[idx].size;
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(nodes_[idx].size - nodes_[idx].invalid);
  collect_valid(idx, pts);
  ++stats_.rebuilds;
  stats_.rebuilt_nodes += nodes_[idx].size;
  stats_.largest_rebuild = std::max<std::size_t>(stats_.largest_rebuild, nodes_[idx].size);
  free_subtree(idx);
  const std::int32_t root = build_rec(pts, 0, pts.size());
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_.rebuild_seconds += dt;
  if (nodes >= params_.background_rebuild_size) stats_.large_rebuild_seconds += dt;
  return root;
}

/// Paper eq. 1 (balance) and eq. 2 (delete): rebuild when either is violated.
bool IkdTree::needs_rebuild(const Node& n) const {
  if (n.size < params_.min_rebuild_size) return false;
  const double left = n.left == kNone ? 0.0 : double(nodes_[n.left].size);
  const double right = n.right == kNone ? 0.0 : double(nodes_[n.right].size);
  const double children = double(n.size) - 1.0;
  const bool unbalanced = std::max(left, right) > params_.alpha_balance * children;
  const bool too_deleted = double(n.invalid) > params_.alpha_delete * double(n.size);
  return unbalanced || too_deleted;
}

/// Top-down over the nodes touched by the last update; rebuilds the topmost violator.
std::int32_t IkdTree::rebalance(std::int32_t idx) {
  if (idx == kNone || !nodes_[idx].touched) return idx;
  nodes_[idx].touched = false;
  if (needs_rebuild(nodes_[idx])) return rebuild(idx);
  if (nodes_[idx].tree_deleted) return idx;  // descendants are stale; nothing to check there
  const std::int32_t left = rebalance(nodes_[idx].left);
  nodes_[idx].left = left;
  const std::int32_t right = rebalance(nodes_[idx].right);
  nodes_[idx].right = right;
  pull_up(idx);
  return idx;
}

/// Hands the lazy `tree_deleted` label to the children (paper: "push down").
void IkdTree::push_down(std::int32_t idx) {
  const Node& n = nodes_[idx];
  if (!n.tree_deleted) return;
  for (const std::int32_t c : {n.left, n.right}) {
    if (c != kNone && !nodes_[c].tree_deleted) mark_subtree_deleted(c);
  }
}

/// Recomputes a node's counts, valid-point box and label from its children ("pull up").
void IkdTree::pull_up(std::int32_t idx) {
  Node& n = nodes_[idx];
  n.size = 1;
  n.invalid = n.deleted ? 1 : 0;
  if (n.deleted) {
    n.box_min.setConstant(kInf);
    n.box_max.setConstant(-kInf);
  } else {
    n.box_min = n.point;
    n.box_max = n.point;
  }
  for (const std::int32_t c : {n.left, n.right}) {
    if (c == kNone) continue;
    const Node& child = nodes_[c];
    n.size += child.size;
    n.invalid += child.invalid;
    n.box_min = n.box_min.cwiseMin(child.box_min);
    n.box_max = n.box_max.cwiseMax(child.box_max);
  }
  n.tree_deleted = n.invalid == n.size;
}

void IkdTree::mark_subtree_deleted(std::int32_t idx) {
  Node& n = nodes_[idx];
  n.deleted = true;
  n.tree_deleted = true;
  n.invalid = n.size;
  n.box_min.setConstant(kInf);
  n.box_max.setConstant(-kInf);
}

// ---------------------------------------------------------------- updates

bool IkdTree::add_point(const Eigen::Vector3f& p) {
  if (!is_finite(p)) {
    ++stats_.rejected_nonfinite;
    return false;
  }
  root_ = insert_rec(root_, p);
  root_ = rebalance(root_);
  return true;
}

std::int32_t IkdTree::insert_rec(std::int32_t idx, const Eigen::Vector3f& p) {
  if (idx == kNone) return new_node(p);
  push_down(idx);
  nodes_[idx].touched = true;
  const int axis = nodes_[idx].axis;
  const bool go_left = p[axis] < nodes_[idx].point[axis];
  const std::int32_t child = go_left ? nodes_[idx].left : nodes_[idx].right;
  const std::int32_t updated = insert_rec(child, p);
  if (child == kNone) nodes_[updated].axis = std::uint8_t((axis + 1) % 3);
  (go_left ? nodes_[idx].left : nodes_[idx].right) = updated;
  pull_up(idx);
  return idx;
}

template <class Classify, class Match>
std::size_t IkdTree::erase(const Classify& classify, const Match& match) {
  const std::size_t removed = erase_rec(root_, classify, match);
  if (removed > 0) root_ = rebalance(root_);
  return removed;
}

/// Deletes (lazily) the valid points matching `match`; `classify` on the subtree's
/// valid-point box says whether none, all or some of them can match.
template <class Classify, class Match>
std::size_t IkdTree::erase_rec(std::int32_t idx, const Classify& classify, const Match& match) {
  if (idx == kNone || nodes_[idx].tree_deleted) return 0;
  const Overlap overlap = classify(nodes_[idx].box_min, nodes_[idx].box_max);
  if (overlap == Overlap::kNone) return 0;
  if (overlap == Overlap::kAll) {
    const std::size_t removed = nodes_[idx].size - nodes_[idx].invalid;
    mark_subtree_deleted(idx);
    nodes_[idx].touched = true;
    return removed;
  }
  push_down(idx);
  std::size_t removed = 0;
  if (!nodes_[idx].deleted && match(nodes_[idx].point)) {
    nodes_[idx].deleted = true;
    ++removed;
  }
  removed += erase_rec(nodes_[idx].left, classify, match);
  removed += erase_rec(nodes_[idx].right, classify, match);
  if (removed > 0) {
    pull_up(idx);
    nodes_[idx].touched = true;
  }
  return removed;
}

/// On-tree downsampling (paper §III-B): per voxel, the point nearest the centre wins.
std::size_t IkdTree::insert_downsampled(std::span<const Eigen::Vector3f> points) {
  const double voxel = params_.downsample_voxel;

  // 1. The batch's own winner per voxel (first of equals wins, as if inserted in order).
  struct Candidate {
    VoxelKey key;
    std::size_t index;
    double d2;
  };
  std::vector<Candidate> winners;
  std::unordered_map<VoxelKey, std::size_t, VoxelHash> slot;
  slot.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!is_finite(points[i])) {
      ++stats_.rejected_nonfinite;
      continue;
    }
    const VoxelKey key = voxel_of(points[i], voxel);
    const double d2 = squared_distance_to_centre(points[i], key, voxel);
    const auto [it, fresh] = slot.try_emplace(key, winners.size());
    if (fresh) {
      winners.push_back({key, i, d2});
    } else if (d2 < winners[it->second].d2) {
      winners[it->second].index = i;
      winners[it->second].d2 = d2;
    }
  }

  // 2. Against the tree: the nearest of the voxel's current points and the candidate stays.
  std::size_t added = 0;
  std::vector<Eigen::Vector3f> in_voxel;
  for (const Candidate& c : winners) {
    // The voxel's box, widened a little so rounding in voxel_of() cannot hide a point.
    AlignedBox cell;
    for (int a = 0; a < 3; ++a) {
      const double lo = double(c.key[a]) * voxel;
      const double margin = 0.01 * voxel + 1e-6 * (std::abs(lo) + voxel);
      cell.min[a] = float(lo - margin);
      cell.max[a] = float(lo + voxel + margin);
    }
    in_voxel.clear();
    box_visit(root_, cell, [&](const Eigen::Vector3f& p) {
      if (voxel_of(p, voxel) == c.key) in_voxel.push_back(p);
    });
    std::size_t best = 0;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < in_voxel.size(); ++j) {
      const double d2 = squared_distance_to_centre(in_voxel[j], c.key, voxel);
      if (d2 < best_d2) {
        best_d2 = d2;
        best = j;
      }
    }
    const bool candidate_wins = c.d2 < best_d2;
    if (!candidate_wins && in_voxel.size() <= 1) continue;  // the common case: nothing to do
    if (!in_voxel.empty()) {
      erase(
          [&cell](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
            return box_disjoint(lo, hi, cell) ? Overlap::kNone : Overlap::kSome;
          },
          [&](const Eigen::Vector3f& p) { return voxel_of(p, voxel) == c.key; });
    }
    if (candidate_wins) {
      add_point(points[c.index]);
      ++added;
    } else {
      add_point(in_voxel[best]);  // several points shared the voxel: keep only the best
    }
  }
  return added;
}

// ---------------------------------------------------------------- queries

/// kNN descent; `out` is kept sorted, `worst` is the current admission distance^2.
void IkdTree::knn_rec(std::int32_t idx, const Eigen::Vector3f& q, std::size_t k, float& worst,
                      std::vector<Neighbor>& out) const {
  const Node& n = nodes_[idx];
  if (!n.deleted) {
    const float d2 = squared_distance(n.point, q);
    const bool admit = out.size() < k ? d2 <= worst : d2 < worst;
    if (admit) {
      if (out.size() == k) out.pop_back();
      auto pos = std::upper_bound(out.begin(), out.end(), d2, [](float d, const Neighbor& nb) {
        return d < nb.squared_distance;
      });
      out.insert(pos, Neighbor{n.point, d2});
      if (out.size() == k) worst = out.back().squared_distance;
    }
  }
  // Children: nearer box first; each child box is tested against the updated bound.
  float dl = kInf, dr = kInf;
  if (n.left != kNone && !nodes_[n.left].tree_deleted)
    dl = box_squared_distance(q, nodes_[n.left].box_min, nodes_[n.left].box_max);
  if (n.right != kNone && !nodes_[n.right].tree_deleted)
    dr = box_squared_distance(q, nodes_[n.right].box_min, nodes_[n.right].box_max);
  const bool left_first = dl <= dr;
  const std::int32_t first = left_first ? n.left : n.right;
  const std::int32_t second = left_first ? n.right : n.left;
  const float d_first = left_first ? dl : dr;
  const float d_second = left_first ? dr : dl;
  if (first != kNone && d_first <= worst) knn_rec(first, q, k, worst, out);
  if (second != kNone && d_second <= worst) knn_rec(second, q, k, worst, out);
}

template <class Fn>
void IkdTree::box_visit(std::int32_t idx, const AlignedBox& box, const Fn& fn) const {
  if (idx == kNone) return;
  const Node& n = nodes_[idx];
  if (n.tree_deleted || box_disjoint(n.box_min, n.box_max, box)) return;
  if (box_inside(n.box_min, n.box_max, box)) {
    // Whole subtree inside: no further tests.
    std::vector<std::int32_t> stack{idx};
    while (!stack.empty()) {
      const Node& m = nodes_[stack.back()];
      stack.pop_back();
      if (m.tree_deleted) continue;
      if (!m.deleted) fn(m.point);
      if (m.left != kNone) stack.push_back(m.left);
      if (m.right != kNone) stack.push_back(m.right);
    }
    return;
  }
  if (!n.deleted && inside(n.point, box)) fn(n.point);
  box_visit(n.left, box, fn);
  box_visit(n.right, box, fn);
}

int IkdTree::depth_rec(std::int32_t idx) const {
  if (idx == kNone) return 0;
  return 1 + std::max(depth_rec(nodes_[idx].left), depth_rec(nodes_[idx].right));
}

}  // namespace limo
