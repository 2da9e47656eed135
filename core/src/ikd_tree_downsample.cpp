// IkdTree, the downsampled insert (paper §III-B, one point per voxel: the nearest its
// centre, or with VoxelKeep::kFirst the first it received, both by keep_rank()): with the voxel
// index valid (ikd_tree_voxel_index.cpp) each point is decided by a look-up, the winner replacing
// the kept point in place (replace_point()) or by delete_handle() (ikd_tree_delete.cpp) and a
// queued insert; without it (or for a voxel that may hold several points) by a box search of the
// voxel (settle_voxel()). Either way the additions go to add_batch() (ikd_tree_insert.cpp).
// Invariants: see ikd_tree.cpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "ikd_tree_internal.hpp"

namespace limo {
namespace {

using ikd_detail::box_disjoint;
using ikd_detail::hint_of;
using ikd_detail::is_finite;

/// Z-order (Morton) code of a voxel index (21 bits per axis, wrapping): visiting a
/// batch in this order keeps consecutive tree paths in cache.
std::uint64_t morton(const VoxelIndex& k) {
  std::uint64_t code = 0;
  for (int bit = 0; bit < 21; ++bit)
    for (int a = 0; a < 3; ++a) code |= ((std::uint64_t(k[a]) >> bit) & 1u) << (3 * bit + a);
  return code;
}

struct VoxelHash {
  std::size_t operator()(const VoxelIndex& k) const {
    // Large primes (Teschner et al. 2003 spatial hashing).
    return std::size_t(k[0] * 73856093LL) ^ std::size_t(k[1] * 19349663LL) ^
           std::size_t(k[2] * 83492791LL);
  }
};

}  // namespace

// ---------------------------------------------------------------- downsampled insert

/// On-tree downsampling (paper §III-B): per voxel, the point nearest the centre wins.
std::size_t IkdTree::insert_downsampled(std::span<const Eigen::Vector3f> points) {
  if (root_ == kNone || size() == 0) {
    voxels_.clear();  // nothing valid in the tree: an empty index is exact
    voxels_valid_ = true;
  }
  if (voxels_valid_) return insert_downsampled_indexed(points);
  const double voxel = params_.downsample_voxel;

  // 1. The batch's own winner per voxel (first of equals wins, as if inserted in order).
  struct Candidate {
    VoxelIndex key;
    std::size_t index;
    double d2;
    std::uint64_t code = 0;  // Z-order of the voxel
  };
  std::vector<Candidate> winners;
  std::unordered_map<VoxelIndex, std::size_t, VoxelHash> slot;
  slot.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!is_finite(points[i])) {
      ++stats_.rejected_nonfinite;
      continue;
    }
    const VoxelIndex key = voxel_of(points[i], voxel);
    const double d2 = keep_rank(points[i], key, voxel, params_.downsample_keep);
    const auto [it, fresh] = slot.try_emplace(key, winners.size());
    if (fresh) {
      winners.push_back({key, i, d2, 0});
    } else if (d2 < winners[it->second].d2) {
      winners[it->second].index = i;
      winners[it->second].d2 = d2;
    }
  }

  // Voxels are independent of each other: handle them in Z-order for cache locality.
  for (Candidate& c : winners) c.code = morton(c.key);
  std::sort(winners.begin(), winners.end(), [](const Candidate& a, const Candidate& b) {
    return a.code != b.code ? a.code < b.code : a.key < b.key;
  });

  // 2. Against the tree: the nearest of the voxel's current points and the candidate stays.
  std::size_t added = 0;
  std::size_t erased = 0;
  std::vector<Eigen::Vector3f> in_voxel, adds;
  for (const Candidate& c : winners) {
    if (settle_voxel(c.key, points[c.index], c.d2, adds, in_voxel, erased)) ++added;
  }
  // Voxels are disjoint, so the additions can wait until all voxels are decided.
  if (erased > 0) {
    bool changed = false;
    set_root(rebalance(root_, changed));
  }
  add_batch(adds);
  return added;
}

/// The general step for one voxel: finds the voxel's points by a box search, deletes
/// them unless a single one stays as it is, and queues the nearest of them and the
/// candidate for insertion. Returns whether the candidate won.
bool IkdTree::settle_voxel(const VoxelIndex& key, const Eigen::Vector3f& candidate,
                           double candidate_d2, std::vector<Eigen::Vector3f>& adds,
                           std::vector<Eigen::Vector3f>& in_voxel, std::size_t& erased) {
  const double voxel = params_.downsample_voxel;
  // The voxel's box, widened a little so rounding in voxel_of() cannot hide a point.
  AlignedBox cell;
  for (int a = 0; a < 3; ++a) {
    const double lo = double(key[a]) * voxel;
    const double margin = 0.01 * voxel + 1e-6 * (std::abs(lo) + voxel);
    cell.min[a] = float(lo - margin);
    cell.max[a] = float(lo + voxel + margin);
  }
  in_voxel.clear();
  box_visit(root_, cell, [&](const Eigen::Vector3f& p) {
    if (voxel_of(p, voxel) == key) in_voxel.push_back(p);
  });
  std::size_t best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < in_voxel.size(); ++j) {
    const double d2 = keep_rank(in_voxel[j], key, voxel, params_.downsample_keep);
    if (d2 < best_d2) {
      best_d2 = d2;
      best = j;
    }
  }
  const bool candidate_wins = candidate_d2 < best_d2;
  if (!candidate_wins && in_voxel.size() <= 1) return false;  // the common case: nothing to do
  // Keep-first: an occupied voxel takes nothing and keeps what it holds, even several points.
  if (!candidate_wins && params_.downsample_keep == VoxelKeep::kFirst) return false;
  if (!in_voxel.empty()) {
    // Deletes only set labels and counts, so the rebuild check can wait for the batch.
    erased += erase_rec(
        root_,
        [&cell](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
          return box_disjoint(lo, hi, cell) ? Overlap::kNone : Overlap::kSome;
        },
        [&](const Eigen::Vector3f& p) { return voxel_of(p, voxel) == key; });
  }
  // Several points shared the voxel: keep only the best.
  adds.push_back(candidate_wins ? candidate : in_voxel[best]);
  return candidate_wins;
}

/// The downsampled insert while the voxel index is valid. Each point is compared
/// with its voxel's current point, found by one hash look-up instead of a box search
/// (strictly nearer wins, so the first of equals stays, as in the reference semantics).
/// A voxel's point only gets nearer during a batch, so a point no nearer than the
/// voxel's point before the batch (the index entry's hint says so without reading the
/// point) can never win: a first pass drops those, and the contenders are then taken
/// in input order. A winner replaces the kept point in its leaf when it lies in that
/// leaf's cell (the split planes above stay valid), else the old point is deleted and
/// the new one queued; a queued point is itself the voxel's current point for the rest
/// of the batch (index entry <= kQueued).
std::size_t IkdTree::insert_downsampled_indexed(std::span<const Eigen::Vector3f> points) {
  const double voxel = params_.downsample_voxel;
  constexpr std::int32_t kQueued = kMulti - 1;         // entry kQueued - j: queued point j
  constexpr std::uint64_t kSkip = VoxelTable::kEmpty;  // a non-finite point's key
  std::vector<std::uint64_t>& keys = scratch_.keys;
  std::vector<double>& dist2 = scratch_.dist2;  // to the voxel centre
  keys.assign(points.size(), kSkip);
  dist2.assign(points.size(), 0.0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!is_finite(points[i])) continue;
    const VoxelIndex cell = voxel_of(points[i], voxel);
    if (!pack_voxel(cell, keys[i])) {  // beyond the packed key range: the general path
      invalidate_voxels();
      scratch_.clear();
      return insert_downsampled(points);
    }
    dist2[i] = keep_rank(points[i], cell, voxel, params_.downsample_keep);
  }

  // The filter against the state before the batch: one table line per point, loaded
  // kSlotAhead points ahead.
  constexpr std::size_t kSlotAhead = 32;
  std::vector<Contender>& contenders = scratch_.contenders;
  contenders.clear();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (i + kSlotAhead < points.size() && keys[i + kSlotAhead] != kSkip)
      voxels_.prefetch(keys[i + kSlotAhead]);
    if (keys[i] == kSkip) {
      ++stats_.rejected_nonfinite;
      continue;
    }
    VoxelTable::Entry* e = voxels_.find(keys[i]);
    if (e == nullptr) {
      contenders.push_back({std::uint32_t(i), kNone, nullptr});
    } else if (e->value < 0 || dist2[i] < double(e->hint)) {
      contenders.push_back({std::uint32_t(i), e->value, e});
    }
  }
  // The filter's entry pointers stay valid until the table moves an entry.
  const std::uint64_t table_moves = voxels_.moves();

  std::size_t added = 0;
  std::size_t erased = 0;
  std::vector<Eigen::Vector3f>& adds = scratch_.adds;
  std::vector<Eigen::Vector3f>& in_voxel = scratch_.in_voxel;
  std::vector<double>& add_d2 = scratch_.add_d2;
  std::vector<bool>& add_from_batch = scratch_.add_from_batch;
  std::vector<Handle>& replaced = scratch_.replaced;  // slots whose point came from this batch
  adds.clear();
  add_d2.clear();
  add_from_batch.clear();
  replaced.clear();
  const auto queue = [&](const Eigen::Vector3f& p, double d2, bool from_batch) {
    adds.push_back(p);
    add_d2.push_back(d2);
    add_from_batch.push_back(from_batch);
    return kQueued - std::int32_t(adds.size() - 1);
  };
  // A contender's look-up is a chain of random accesses (the id's location -> the
  // slot's coordinates and its bucket's counts and cell -> the leaf's Meta): with the
  // id the filter saw, the location is loaded kLocAhead contenders ahead, the bucket's
  // lines kPointAhead ahead, the Meta kLeafAhead ahead (hints only, never a result).
  constexpr std::size_t kLocAhead = 8, kPointAhead = 4, kLeafAhead = 2;
  const auto ahead_id = [&](std::size_t c) { return std::max(contenders[c].id, kNone); };
  for (std::size_t c = 0; c < contenders.size(); ++c) {
    if (c + kLocAhead < contenders.size()) {
      const std::int32_t id = ahead_id(c + kLocAhead);
      if (id != kNone) __builtin_prefetch(&loc_[std::size_t(id)]);
    }
    if (c + kPointAhead < contenders.size()) {
      const std::int32_t id = ahead_id(c + kPointAhead);
      if (id != kNone) {
        const Handle h = loc_[std::size_t(id)];
        const Bucket& b = buckets_[std::size_t(h) / kBucket];
        const std::size_t s = std::size_t(h) % kBucket;
        __builtin_prefetch(&b.x[s]);
        __builtin_prefetch(&b.y[s]);
        __builtin_prefetch(&b.z[s]);
        __builtin_prefetch(&b.count);
      }
    }
    if (c + kLeafAhead < contenders.size()) {  // the leaf's box, widened by a replacement
      const std::int32_t id = ahead_id(c + kLeafAhead);
      if (id != kNone)
        __builtin_prefetch(
            &meta_[std::size_t(buckets_[std::size_t(loc_[std::size_t(id)]) / kBucket].owner)]);
    }
    const std::size_t i = contenders[c].index;
    const Eigen::Vector3f& p = points[i];
    const double d2 = dist2[i];
    VoxelTable::Entry* entry = contenders[c].entry != nullptr && voxels_.moves() == table_moves
                                   ? contenders[c].entry
                                   : voxels_.find(keys[i]);
    if (entry == nullptr) {  // a new voxel
      voxels_.assign(keys[i], queue(p, d2, true));
      ++added;
      continue;
    }
    if (entry->value <= kQueued) {
      const std::size_t j = std::size_t(kQueued - entry->value);
      if (d2 < add_d2[j]) {
        if (!add_from_batch[j]) ++added;
        adds[j] = p;
        add_d2[j] = d2;
        add_from_batch[j] = true;
      }
      continue;
    }
    const VoxelIndex cell = unpack_voxel(keys[i]);
    if (entry->value == kMulti) {  // maybe several points (from build() or a raw insert): search
      const std::size_t before = adds.size();
      const bool won = settle_voxel(cell, p, d2, adds, in_voxel, erased);
      if (won) ++added;
      if (adds.size() > before) {  // the voxel's points are gone; one is queued
        const Eigen::Vector3f q = adds.back();
        adds.pop_back();
        voxels_.assign(keys[i], queue(q, keep_rank(q, cell, voxel, params_.downsample_keep), won));
      }
      continue;
    }
    const Handle h = loc_[std::size_t(entry->value)];
    if (!(d2 < keep_rank(point_at(h), cell, voxel, params_.downsample_keep))) continue;
    Bucket& bucket = buckets_[std::size_t(h) / kBucket];
    const std::uint32_t bit = std::uint32_t(1) << (std::uint32_t(h) % kBucket);
    if ((bucket.replaced & bit) == 0) {
      ++added;
      bucket.replaced |= bit;
      replaced.push_back(h);
    }
    if (bucket.in_cell(p)) {
      replace_point(h, p);
      entry->hint = hint_of(d2);
    } else {
      delete_handle(h);
      entry->value = queue(p, d2, true);
      ++erased;
    }
  }
  for (const Handle h : replaced) buckets_[std::size_t(h) / kBucket].replaced = 0;
  if (erased > 0) {
    bool changed = false;
    set_root(rebalance(root_, changed));
  }
  add_batch(adds);  // index_point() replaces the kQueued entries by the new ids
  scratch_.clear();
  return added;
}

// ---------------------------------------------------------------- in-place replacement

/// Moves a valid point to p (inside its leaf's cell) and widens the boxes above it.
void IkdTree::replace_point(Handle h, const Eigen::Vector3f& p) {
  Bucket& b = buckets_[std::size_t(h) / kBucket];
  if (pending_.active() && below(b.owner, pending_.old_root))
    pending_.log.push_back({LogKind::kReplace, p, id_at(h)});
  b.set(std::uint32_t(h) % kBucket, p);
  for (std::int32_t i = b.owner; i != kNone; i = meta_[i].parent) {
    Meta& m = meta_[i];
    if ((p.array() >= m.box_min.array()).all() && (p.array() <= m.box_max.array()).all())
      break;  // every box above contains this one
    m.box_min = m.box_min.cwiseMin(p);
    m.box_max = m.box_max.cwiseMax(p);
  }
}

}  // namespace limo
