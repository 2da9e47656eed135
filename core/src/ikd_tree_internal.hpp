// IkdTree's private implementation header, included by every ikd_tree*.cpp (and by
// nothing else): the small helpers several of those files share, and the member
// templates they instantiate with their own predicates (the lazy-delete traversal
// erase()/erase_rec(), used by the deletes and the downsampled insert; box_visit(),
// used by the queries and the downsampled insert). The class itself, with all of its
// private declarations, is in limo/ikd_tree.hpp; the invariants every part keeps are
// listed at the top of ikd_tree.cpp, with the map of which file holds what.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "limo/ikd_tree.hpp"
#include "limo/voxel_key.hpp"

namespace limo {
namespace ikd_detail {

inline constexpr float kInf = std::numeric_limits<float>::infinity();

inline bool is_finite(const Eigen::Vector3f& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

inline bool inside(const Eigen::Vector3f& p, const AlignedBox& b) {
  return (p.array() >= b.min.array()).all() && (p.array() <= b.max.array()).all();
}

inline bool box_inside(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, const AlignedBox& b) {
  return (lo.array() >= b.min.array()).all() && (hi.array() <= b.max.array()).all();
}

inline bool box_disjoint(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                         const AlignedBox& b) {
  return (lo.array() > b.max.array()).any() || (hi.array() < b.min.array()).any();
}

inline void check_box(const AlignedBox& b, const char* fn) {
  if (!is_finite(b.min) || !is_finite(b.max))
    throw std::invalid_argument(std::string("IkdTree::") + fn + ": non-finite box corner");
  if ((b.min.array() > b.max.array()).any())
    throw std::invalid_argument(std::string("IkdTree::") + fn + ": box min > max");
}

/// The voxel index's hint for a point at squared distance d2 from its voxel centre:
/// the least float >= d2, so `candidate >= hint` proves the candidate is not nearer.
inline float hint_of(double d2) {
  float f = float(d2);
  if (double(f) < d2) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace ikd_detail

// ---------------------------------------------------------------- lazy deletes

template <class Classify, class Match>
std::size_t IkdTree::erase(const Classify& classify, const Match& match) {
  const std::size_t removed = erase_rec(root_, classify, match);
  if (removed > 0) {
    bool changed = false;
    set_root(rebalance(root_, changed));
  }
  return removed;
}

/// Deletes (lazily) the valid points matching `match`; `classify` on the subtree's
/// valid-point box says whether none, all or some of them can match.
template <class Classify, class Match>
std::size_t IkdTree::erase_rec(std::int32_t idx, const Classify& classify, const Match& match,
                               bool in_pending) {
  if (idx == kNone || nodes_[idx].tree_deleted) return 0;
  const Overlap overlap = classify(meta_[idx].box_min, meta_[idx].box_max);
  if (overlap == Overlap::kNone) return 0;
  in_pending = in_pending || idx == pending_.old_root;
  if (overlap == Overlap::kAll) {
    const std::size_t removed = meta_[idx].size - meta_[idx].invalid;
    retire_subtree(idx, in_pending);
    mark_subtree_deleted(idx);
    nodes_[idx].touched = true;
    return removed;
  }
  std::size_t removed = 0;
  if (nodes_[idx].leaf) {
    const std::int32_t b = nodes_[idx].left;
    Bucket& bucket = buckets_[std::size_t(b)];
    for (std::uint32_t live = bucket.live_mask(); live != 0; live &= live - 1) {
      const auto slot = std::uint32_t(std::countr_zero(live));
      if (!match(bucket.point(slot))) continue;
      retire_point(b * Handle(kBucket) + Handle(slot), in_pending);
      bucket.deleted |= std::uint32_t(1) << slot;
      ++removed;
    }
  } else {
    push_down(idx);
    removed += erase_rec(nodes_[idx].left, classify, match, in_pending);
    removed += erase_rec(nodes_[idx].right, classify, match, in_pending);
  }
  if (removed > 0) {
    pull_up(idx);
    nodes_[idx].touched = true;
  }
  return removed;
}

// ---------------------------------------------------------------- box queries

/// Calls fn on every valid point inside `box`. Descends by the split planes only
/// (left subtree <= split <= right subtree), so it reads just the compact hot nodes
/// and the buckets of the leaves it reaches.
template <class Fn>
void IkdTree::box_visit(std::int32_t idx, const AlignedBox& box, const Fn& fn) const {
  while (idx != kNone) {
    const Node& n = nodes_[idx];
    if (n.tree_deleted) return;
    if (n.leaf) {
      const Bucket& b = buckets_[std::size_t(n.left)];
      for (std::uint32_t live = b.live_mask(); live != 0; live &= live - 1) {
        const Eigen::Vector3f p = b.point(std::uint32_t(std::countr_zero(live)));
        if (ikd_detail::inside(p, box)) fn(p);
      }
      return;
    }
    const float split = n.split;
    const bool go_left = n.left != kNone && box.min[n.axis] <= split;
    const bool go_right = n.right != kNone && box.max[n.axis] >= split;
    if (go_left && go_right) box_visit(n.left, box, fn);  // recurse on one, loop on the other
    idx = go_right ? n.right : (go_left ? n.left : kNone);
  }
}

}  // namespace limo
