// Incremental kd-tree (ikd-Tree paper, Cai, Xu, Zhang 2021). See ikd_tree.hpp.
//
// Invariants kept by every update (check_invariants() verifies most of them):
//  * split planes: on an interior node's axis, its left subtree holds coordinates
//    <= the node's `split` and its right subtree >= it (build splits near the median,
//    on a voxel face where it can, see split_items(); insert sends equal values
//    right). Points live in leaf buckets; a leaf's points lie anywhere in its cell
//    (`Meta::cell_*`, the region the ancestors' planes leave it), which lets a
//    downsampled insert replace a point in place. kNN and box queries prune on these
//    planes and read only `Node` and the buckets;
//  * `Meta` holds each subtree's size (point slots), deleted count, parent and a
//    bounding box of its valid points (tight after pull_up(), a superset after an
//    in-place replacement or delete_handle(), meaningless while the subtree has no
//    valid point: inserts then grow it from empty, see Meta::live_box()); the deletes
//    classify subtrees with that box (whole subtree inside a deleted region: one lazy
//    label instead of a walk);
//  * ids: every valid point has an id, loc_[id] its slot (bucket * kBucket + slot);
//    ids are given by add_batch()/build(), freed when the point is deleted (held back
//    while a rebuild is pending), and kept while rebuilds move the point;
//  * the voxel index (`VoxelTable`, while `voxels_valid_`): every valid point's voxel
//    has an entry, its id (with a hint >= the point's squared distance to the voxel
//    centre) or kMulti; deletes drop entries, add_batch() sets them, an in-place
//    replacement lowers the hint;
//  * `tree_deleted` is a lazy label (paper §III-C "lazy labels"): when set on a node,
//    the node's own fields are up to date but its descendants may be stale until
//    push_down() hands the label to the children. Queries stop at such nodes; every
//    update calls push_down() before descending and pull_up() (or, for an insert, the
//    incremental equivalent) on the way back;
//  * re-building (paper §III-D): an insert (a whole batch, partitioned by each plane)
//    checks the balance (eq. 1) and delete (eq. 2) criteria on the way down for the
//    sizes after the insertion and rebuilds the topmost violating subtree together
//    with its share of the batch; a delete marks the nodes it touched and
//    rebalance() checks them top-down afterwards, rebuilding the topmost violator.
//    Either way one update rebuilds each subtree at most once. A large violator goes
//    to the incremental rebuild instead (defer_rebuild(), at most one pending): while
//    it is pending, every update of its subtree is logged (log_insert(), retire_point(),
//    delete_handle(), replace_point()) for the replay on the replacement.
#include "limo/ikd_tree.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>

namespace limo {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
/// The incremental cell distance is a float sum with rounding: a cell is pruned only
/// when its bound exceeds the admission distance by this factor, never on a tie.
constexpr float kBoundSlack = 1.f + 1e-5f;
/// A build moves a split from the median to a voxel face only if the larger half
/// stays within this fraction of the way from an even split to the balance criterion.
constexpr double kFaceSplitSlack = 1.0;
/// Builds place a split by a histogram of voxel slabs from this many points up, in at
/// most kSlabs slabs.
constexpr std::size_t kHistogramSplitMin = 16;
constexpr std::size_t kSlabs = 256;
/// A rebuild after one-sided growth splits across the growth direction this fraction
/// of the way from even to the balance criterion (see IkdTree::left_share).
constexpr double kGrowthBias = 0.5;

bool is_finite(const Eigen::Vector3f& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

float squared_distance(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const float dx = a.x() - b.x();
  const float dy = a.y() - b.y();
  const float dz = a.z() - b.z();
  return dx * dx + dy * dy + dz * dz;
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
/// A packed voxel key (VoxelTable): kKeyBits per axis, each offset by kKeyHalf.
constexpr int kKeyBits = 21;
constexpr std::int64_t kKeyHalf = std::int64_t(1) << (kKeyBits - 1);

/// floor(t) as an integer; the same as std::floor, without its library call (the
/// build targets baseline x86-64, which has no rounding instruction for it).
std::int64_t floor_index(double t) {
  if (!(std::abs(t) < 0x1p62)) return static_cast<std::int64_t>(std::floor(t));
  const auto i = static_cast<std::int64_t>(t);  // truncated towards zero, exact here
  return i - std::int64_t(double(i) > t);
}

VoxelKey voxel_of(const Eigen::Vector3f& p, double voxel) {
  return {floor_index(double(p.x()) / voxel), floor_index(double(p.y()) / voxel),
          floor_index(double(p.z()) / voxel)};
}

double squared_distance_to_centre(const Eigen::Vector3f& p, const VoxelKey& k, double voxel) {
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double d = double(p[i]) - (double(k[i]) + 0.5) * voxel;
    sum += d * d;
  }
  return sum;
}

/// The voxel index's hint for a point at squared distance d2 from its voxel centre:
/// the least float >= d2, so `candidate >= hint` proves the candidate is not nearer.
float hint_of(double d2) {
  float f = float(d2);
  if (double(f) < d2) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

/// Z-order (Morton) code of a voxel index (21 bits per axis, wrapping): visiting a
/// batch in this order keeps consecutive tree paths in cache.
std::uint64_t morton(const VoxelKey& k) {
  std::uint64_t code = 0;
  for (int bit = 0; bit < 21; ++bit)
    for (int a = 0; a < 3; ++a) code |= ((std::uint64_t(k[a]) >> bit) & 1u) << (3 * bit + a);
  return code;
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
  voxels_valid_ = params_.downsample_voxel > 0.0;
}

// ---------------------------------------------------------------- public updates

void IkdTree::build(std::span<const Eigen::Vector3f> points) {
  nodes_.clear();
  meta_.clear();
  free_.clear();
  buckets_.clear();
  slot_id_.clear();
  free_buckets_.clear();
  stats_ = {};
  loc_.clear();
  free_ids_.clear();
  pending_ = {};
  std::vector<Item> pts;
  pts.reserve(points.size());
  for (const auto& p : points) {
    if (is_finite(p)) {
      pts.push_back({p, std::int32_t(pts.size())});
    } else {
      ++stats_.rejected_nonfinite;
    }
  }
  loc_.assign(pts.size(), kNone);  // set as the points are placed
  nodes_.reserve(2 * pts.size() / (kBucket / 2) + 1);
  meta_.reserve(2 * pts.size() / (kBucket / 2) + 1);
  buckets_.reserve(pts.size() / (kBucket / 2) + 1);
  voxels_.clear();
  voxels_valid_ = false;  // indexed below in one pass, if the points allow it
  root_ = kNone;
  set_root(build_rec(pts, 0, pts.size(), Eigen::Vector3f::Constant(-kInf),
                     Eigen::Vector3f::Constant(kInf), Growth{}));
  voxels_valid_ = reindex_all();
}

std::size_t IkdTree::insert(std::span<const Eigen::Vector3f> points, bool downsample) {
  const std::size_t added = downsample && params_.downsample_voxel > 0.0
                                ? insert_downsampled(points)
                                : insert_raw(points);
  advance_rebuild();
  return added;
}

/// Adds every finite point (no downsampling); the voxel index notes voxels that get
/// a second point (kMulti).
std::size_t IkdTree::insert_raw(std::span<const Eigen::Vector3f> points) {
  std::vector<Eigen::Vector3f> batch;
  batch.reserve(points.size());
  for (const auto& p : points) {
    if (is_finite(p)) {
      batch.push_back(p);
    } else {
      ++stats_.rejected_nonfinite;
    }
  }
  const std::size_t added = batch.size();
  if (root_ == kNone || size() == 0) {
    voxels_.clear();  // nothing valid in the tree: an empty index is exact
    voxels_valid_ = params_.downsample_voxel > 0.0;
  }
  if (voxels_valid_) {
    // The voxel index stays valid only while no voxel gets a second point.
    for (const auto& p : batch) {
      std::uint64_t key;
      if (!voxel_key(p, key)) {
        invalidate_voxels();
        break;
      }
      if (VoxelTable::Entry* entry = voxels_.find(key)) {
        entry->value = kMulti;  // a second point in this voxel
      } else {
        voxels_.assign(key, kNone);  // placeholder until add_batch() gives the id
      }
    }
  }
  add_batch(batch);
  return added;
}

/// Adds finite points. A batch at least as large as half the tree's valid points is
/// merged by one rebuild of the whole tree; otherwise the batch descends the tree as
/// a whole (insert_batch_rec), split by each plane on the way.
void IkdTree::add_batch(std::span<const Eigen::Vector3f> points) {
  if (points.empty()) return;
  std::vector<Item>& batch = scratch_.batch;
  batch.clear();
  for (const auto& p : points) {
    batch.push_back({p, new_id(kNone)});
    index_point(p, batch.back().id);
  }
  if (2 * batch.size() >= size()) {
    cancel_rebuild();  // the whole tree is rebuilt now, the pending subtree with it
    const auto t0 = std::chrono::steady_clock::now();
    const std::size_t nodes = node_count();
    collect_items(root_, batch);
    free_subtree(root_);
    set_root(build_rec(batch, 0, batch.size(), Eigen::Vector3f::Constant(-kInf),
                       Eigen::Vector3f::Constant(kInf), Growth{}));
    ++stats_.rebuilds;
    stats_.rebuilt_nodes += nodes;
    stats_.largest_rebuild = std::max(stats_.largest_rebuild, nodes);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats_.rebuild_seconds += dt;
    if (nodes >= params_.background_rebuild_size) stats_.large_rebuild_seconds += dt;
  } else {
    set_root(insert_batch_rec(root_, batch, 0, batch.size(), Eigen::Vector3f::Constant(-kInf),
                              Eigen::Vector3f::Constant(kInf)));
  }
  batch.clear();
}

/// Inserts pts[lo, hi) below idx (whose cell is [cell_min, cell_max]) in one descent:
/// the batch is partitioned by each split plane on the way down, and the criteria
/// (paper eqs. 1, 2) are evaluated for the sizes after the whole sub-batch, so the
/// topmost violating subtree is rebuilt once, together with its share of the batch,
/// instead of once per point that tips it over.
std::int32_t IkdTree::insert_batch_rec(std::int32_t idx, std::vector<Item>& pts, std::size_t lo,
                                       std::size_t hi, const Eigen::Vector3f& cell_min,
                                       const Eigen::Vector3f& cell_max) {
  if (lo >= hi) return idx;
  if (idx == kNone) return build_rec(pts, lo, hi, cell_min, cell_max, Growth{});
  const auto share = std::span<const Item>(pts).subspan(lo, hi - lo);
  if (nodes_[idx].leaf) {
    // A bucket with room takes the points; a full one is split (rebuilt with them,
    // which also drops its deleted slots).
    if (buckets_[std::size_t(nodes_[idx].left)].count + share.size() <= kBucket) {
      append_to_leaf(idx, share);
      return idx;
    }
    return rebuild(idx, share, Growth{});
  }
  push_down(idx);
  const int axis = nodes_[idx].axis;
  const float split = nodes_[idx].split;
  const auto first = pts.begin();
  const std::size_t mid =
      std::size_t(std::partition(first + std::ptrdiff_t(lo), first + std::ptrdiff_t(hi),
                                 [axis, split](const Item& it) { return it.p[axis] < split; }) -
                  first);
  const std::int32_t left = nodes_[idx].left, right = nodes_[idx].right;
  const double size_after = double(meta_[idx].size) + double(hi - lo);
  if (size_after >= double(params_.min_rebuild_size)) {
    const double left_after = (left == kNone ? 0.0 : double(meta_[left].size)) + double(mid - lo);
    const double right_after =
        (right == kNone ? 0.0 : double(meta_[right].size)) + double(hi - mid);
    const bool unbalanced = std::max(left_after, right_after) > params_.alpha_balance * size_after;
    const bool too_deleted = double(meta_[idx].invalid) > params_.alpha_delete * size_after;
    // A side that outgrew the other will likely go on growing (the car drives on):
    // the rebuild leaves it the smaller share (see Growth).
    const Growth growth =
        unbalanced ? Growth{std::int8_t(axis), right_after > left_after} : Growth{};
    if ((unbalanced || too_deleted) && !defer_rebuild(idx, growth))
      return rebuild(idx, share, growth);
  }
  if (idx == pending_.old_root) log_insert(share);
  Eigen::Vector3f bmin, bmax;
  meta_[idx].live_box(bmin, bmax);
  for (const Item& it : share) {
    bmin = bmin.cwiseMin(it.p);
    bmax = bmax.cwiseMax(it.p);
  }
  Eigen::Vector3f left_max = cell_max, right_min = cell_min;
  left_max[axis] = split;
  right_min[axis] = split;
  set_child(idx, true, insert_batch_rec(left, pts, lo, mid, cell_min, left_max));
  set_child(idx, false, insert_batch_rec(right, pts, mid, hi, right_min, cell_max));
  // The counts from the children: a child rebuilt with its share dropped its deleted
  // slots. The box grows by the share only (the children's boxes may be tighter).
  Meta& m = meta_[idx];
  m.size = 0;
  m.invalid = 0;
  for (const std::int32_t c : {nodes_[idx].left, nodes_[idx].right}) {
    if (c == kNone) continue;
    m.size += meta_[c].size;
    m.invalid += meta_[c].invalid;
  }
  m.box_min = bmin;
  m.box_max = bmax;
  nodes_[idx].tree_deleted = m.invalid == m.size;
  return idx;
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
  advance_rebuild();
  return removed;
}

std::size_t IkdTree::remove_box(const AlignedBox& box) {
  check_box(box, "remove_box");
  const std::size_t removed = erase(
      [&box](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
        if (box_disjoint(lo, hi, box)) return Overlap::kNone;
        return box_inside(lo, hi, box) ? Overlap::kAll : Overlap::kSome;
      },
      [&box](const Eigen::Vector3f& x) { return inside(x, box); });
  advance_rebuild();
  return removed;
}

std::size_t IkdTree::remove_outside(const AlignedBox& keep) {
  check_box(keep, "remove_outside");
  const std::size_t removed = erase(
      [&keep](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
        if (box_inside(lo, hi, keep)) return Overlap::kNone;
        return box_disjoint(lo, hi, keep) ? Overlap::kAll : Overlap::kSome;
      },
      [&keep](const Eigen::Vector3f& x) { return !inside(x, keep); });
  advance_rebuild();
  return removed;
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
  if (root_ == kNone) return;
  out.resize(std::size_t(k));
  KnnState st{q, out.data(), std::size_t(k), 0, max_distance * max_distance};  // inf stays inf
  // Start from the distance to the valid-point box of the whole tree.
  Eigen::Vector3f offset;
  for (int a = 0; a < 3; ++a)
    offset[a] = std::max(meta_[root_].box_min[a] - q[a], 0.f) +
                std::max(q[a] - meta_[root_].box_max[a], 0.f);
  knn_search(root_, offset.squaredNorm(), offset, st);
  out.resize(st.count);
}

void IkdTree::radius_search(const Eigen::Vector3f& q, float radius,
                            std::vector<Eigen::Vector3f>& out) const {
  check_query_point(q, "radius_search");
  if (std::isnan(radius) || radius < 0.f)
    throw std::invalid_argument("IkdTree::radius_search: radius must be >= 0");
  out.clear();
  const float r2 = radius * radius;
  // Box visit over the ball's bounding box, then the exact ball test on each point.
  // Widened by a relative epsilon so rounding of q +- radius cannot drop a point.
  const float pad = radius * (1.f + 1e-5f) + 1e-6f * q.cwiseAbs().maxCoeff();
  const AlignedBox bb{q.array() - pad, q.array() + pad};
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
  return root_ == kNone ? 0 : meta_[root_].size - meta_[root_].invalid;
}

std::size_t IkdTree::node_count() const {
  return root_ == kNone ? 0 : meta_[root_].size;
}

int IkdTree::depth() const {
  return depth_rec(root_);
}

std::vector<Eigen::Vector3f> IkdTree::points() const {
  std::vector<Item> items;
  items.reserve(size());
  collect_items(root_, items);
  std::vector<Eigen::Vector3f> out;
  out.reserve(items.size());
  for (const Item& it : items) out.push_back(it.p);
  return out;
}

// ---------------------------------------------------------------- construction

std::int32_t IkdTree::new_node() {
  std::int32_t idx;
  if (!free_.empty()) {
    idx = free_.back();
    free_.pop_back();
  } else {
    if (nodes_.size() >= std::size_t(std::numeric_limits<std::int32_t>::max()))
      throw std::length_error("IkdTree: too many nodes");
    idx = std::int32_t(nodes_.size());
    nodes_.emplace_back();
    meta_.emplace_back();
  }
  nodes_[idx] = Node{};
  Meta& m = meta_[idx];
  m.box_min.setConstant(kInf);
  m.box_max.setConstant(-kInf);
  m.cell_min.setConstant(-kInf);
  m.cell_max.setConstant(kInf);
  m.parent = kNone;
  m.size = 0;
  m.invalid = 0;
  return idx;
}

/// A leaf over pts (at most kBucket of them) with the cell [cell_min, cell_max].
std::int32_t IkdTree::new_leaf(std::span<const Item> pts, const Eigen::Vector3f& cell_min,
                               const Eigen::Vector3f& cell_max) {
  const std::int32_t idx = new_node();
  std::int32_t b;
  if (!free_buckets_.empty()) {
    b = free_buckets_.back();
    free_buckets_.pop_back();
  } else {
    if (buckets_.size() >= std::size_t(std::numeric_limits<Handle>::max() / kBucket))
      throw std::length_error("IkdTree: too many buckets");
    b = std::int32_t(buckets_.size());
    buckets_.emplace_back();
    slot_id_.resize(buckets_.size() * kBucket, kNone);
  }
  Bucket& bucket = buckets_[std::size_t(b)];
  bucket = Bucket{};
  bucket.owner = idx;
  bucket.cell_min = cell_min;
  bucket.cell_max = cell_max;
  // Unused slots hold +inf: the kNN scan may compute their (infinite) distance.
  bucket.x.fill(kInf);
  bucket.y.fill(kInf);
  bucket.z.fill(kInf);
  Node& n = nodes_[idx];
  n.leaf = true;
  n.left = b;
  Meta& m = meta_[idx];
  m.cell_min = cell_min;
  m.cell_max = cell_max;
  m.box_min.setConstant(kInf);
  m.box_max.setConstant(-kInf);
  append_to_leaf(idx, pts);
  return idx;
}

/// Appends pts to a leaf with room for them; updates its counts and box, and the
/// points' locations (not while staging a pending rebuild: the old subtree serves).
void IkdTree::append_to_leaf(std::int32_t leaf, std::span<const Item> pts) {
  const std::int32_t b = nodes_[leaf].left;
  Bucket& bucket = buckets_[std::size_t(b)];
  Meta& m = meta_[leaf];
  m.live_box(m.box_min, m.box_max);
  for (const Item& it : pts) {
    const std::uint32_t s = bucket.count++;
    bucket.set(s, it.p);
    slot_id_[std::size_t(b) * kBucket + s] = it.id;
    m.box_min = m.box_min.cwiseMin(it.p);
    m.box_max = m.box_max.cwiseMax(it.p);
    (staging_ ? pending_.loc : loc_)[std::size_t(it.id)] = b * Handle(kBucket) + Handle(s);
  }
  m.size = bucket.count;
  nodes_[leaf].tree_deleted = m.invalid == m.size;
  sync_live(bucket);
}

std::int32_t IkdTree::new_id(Handle h) {
  if (!free_ids_.empty()) {
    const std::int32_t id = free_ids_.back();
    free_ids_.pop_back();
    loc_[std::size_t(id)] = h;
    return id;
  }
  if (loc_.size() >= std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw std::length_error("IkdTree: too many points");
  loc_.push_back(h);
  if (pending_.active()) pending_.loc.push_back(kNone);
  return std::int32_t(loc_.size() - 1);
}

/// Balanced build of pts[lo, hi): split at the median of the widest axis until at
/// most kBucket points are left for a leaf.
std::int32_t IkdTree::build_rec(std::vector<Item>& pts, std::size_t lo, std::size_t hi,
                                const Eigen::Vector3f& cell_min, const Eigen::Vector3f& cell_max,
                                Growth growth) {
  if (lo >= hi) return kNone;
  if (hi - lo <= kBucket) {
    return new_leaf(std::span<const Item>(pts).subspan(lo, hi - lo), cell_min, cell_max);
  }
  Eigen::Vector3f mn = pts[lo].p, mx = pts[lo].p;
  for (std::size_t i = lo + 1; i < hi; ++i) {
    mn = mn.cwiseMin(pts[i].p);
    mx = mx.cwiseMax(pts[i].p);
  }
  int axis;
  (mx - mn).maxCoeff(&axis);
  float split;
  const std::size_t mid =
      split_items(pts, lo, hi, axis, mn[axis], mx[axis], left_share(growth, axis), split);
  const std::int32_t idx = new_node();
  nodes_[idx].axis = std::uint8_t(axis);
  nodes_[idx].split = split;
  meta_[idx].cell_min = cell_min;
  meta_[idx].cell_max = cell_max;
  Eigen::Vector3f left_max = cell_max, right_min = cell_min;
  left_max[axis] = split;
  right_min[axis] = split;
  const std::int32_t left = build_rec(pts, lo, mid, cell_min, left_max, growth.below(axis, true));
  const std::int32_t right =
      build_rec(pts, mid, hi, right_min, cell_max, growth.below(axis, false));
  set_child(idx, true, left);
  set_child(idx, false, right);
  pull_up(idx);
  return idx;
}

/// Splits pts[lo, hi) on `axis` (their extent there: [axis_min, axis_max]) for a
/// build, `share` of them to the left (near that): returns mid with [lo, mid) <=
/// split <= [mid, hi). With downsampling the
/// plane goes on a voxel face near the median: with every plane on a voxel face, a
/// voxel lies in one leaf's cell, so a downsampled insert replaces its point in place
/// instead of deleting it and inserting the new one. Larger sets take the face from a
/// histogram of slabs (voxel faces apart, or a power of two of them, kSlabs at most)
/// and one branch-free partition; smaller ones (or a histogram face that leaves the
/// halves too uneven) the nearer face of the median's voxel. A split stays at the
/// median itself unless the larger half keeps within kFaceSplitSlack of the way from
/// an even split to the balance criterion. (A face is rounded to float; a point within
/// rounding of it may fall on the other side, which costs only that speed-up.)
std::size_t IkdTree::split_items(std::vector<Item>& pts, std::size_t lo, std::size_t hi, int axis,
                                 float axis_min, float axis_max, double share, float& split) const {
  const auto at = [&](std::size_t i) { return pts.begin() + std::ptrdiff_t(i); };
  const std::size_t n = hi - lo;
  const double voxel = params_.downsample_voxel;
  const double limit = double(n) * (0.5 + kFaceSplitSlack * (params_.alpha_balance - 0.5));
  const auto balanced = [&](std::size_t mid) {
    const std::size_t left = mid - lo;
    return left > 0 && left < n && double(std::max(left, n - left)) <= limit;
  };
  if (voxel > 0.0 && n >= kHistogramSplitMin) {
    double width = voxel;
    const double extent = double(axis_max) - double(axis_min);
    while (extent >= width * double(kSlabs - 1)) width *= 2.0;
    const double base = std::floor(double(axis_min) / width) * width;  // a voxel face
    const std::size_t slabs = std::min(kSlabs, std::size_t((double(axis_max) - base) / width) + 2);
    // Four interleaved histograms: neighbouring points often share a slab, and one
    // counter would make each increment wait for the previous one.
    std::array<std::array<std::uint32_t, kSlabs>, 4> counts;
    for (auto& c : counts) std::fill_n(c.begin(), slabs, 0u);
    const float origin = float(base), inv = float(1.0 / width);
    for (std::size_t i = lo; i < hi; ++i) {
      const float t = (pts[i].p[axis] - origin) * inv;
      ++counts[i & 3][std::size_t(std::clamp(t, 0.f, float(slabs - 1)))];
    }
    std::array<std::uint32_t, kSlabs> count;
    for (std::size_t j = 0; j < slabs; ++j)
      count[j] = counts[0][j] + counts[1][j] + counts[2][j] + counts[3][j];
    // The face f (between slabs f - 1 and f) with the count below it nearest the
    // target.
    const double target = share * double(n);
    std::size_t below = 0, face = 0, best_below = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t f = 1; f < slabs; ++f) {
      below += count[f - 1];
      const double off = std::abs(double(below) - target);
      if (off < best) {
        best = off;
        face = f;
        best_below = below;
      }
      if (double(below) >= target) break;  // later faces are only farther
    }
    const float plane = float(base + double(face) * width);
    if (balanced(lo + best_below)) {
      // Branch-free partition in place: [lo, l) below the plane, [l, i) not.
      std::size_t l = lo;
      for (std::size_t i = lo; i < hi; ++i) {
        const Item it = pts[i];
        pts[i] = pts[l];
        pts[l] = it;
        l += std::size_t(it.p[axis] < plane);
      }
      if (balanced(l)) {  // (float rounding may move a point across the face)
        split = plane;
        return l;
      }
    }
  }
  const std::size_t median =
      lo + std::clamp(std::size_t(share * double(n) + 0.5), std::size_t(1), n - 1);
  std::nth_element(at(lo), at(median), at(hi),
                   [axis](const Item& a, const Item& b) { return a.p[axis] < b.p[axis]; });
  const float m = pts[median].p[axis];  // [lo, median) <= m <= [median, hi)
  split = m;
  if (!(voxel > 0.0)) return median;
  const std::int64_t k = floor_index(double(m) / voxel);
  const float lower = float(double(k) * voxel), upper = float(double(k + 1) * voxel);
  const bool lower_first = m - lower <= upper - m;
  for (const bool try_lower : {lower_first, !lower_first}) {
    std::size_t mid;
    if (try_lower) {  // [lo, median)'s points at or above the face go right
      if (!(lower <= m)) continue;
      mid = std::size_t(
          std::partition(at(lo), at(median), [&](const Item& it) { return it.p[axis] < lower; }) -
          pts.begin());
    } else {  // [median, hi)'s points below the face go left
      if (!(upper > m)) continue;
      mid = std::size_t(
          std::partition(at(median), at(hi), [&](const Item& it) { return it.p[axis] < upper; }) -
          pts.begin());
    }
    if (!balanced(mid)) continue;  // the partition stayed within its half: still valid
    split = try_lower ? lower : upper;
    return mid;
  }
  return median;
}

/// The left share of a split on `axis` under the growth hint `g`: a split across the
/// direction of growth leaves the growing side kGrowthBias of the way to the balance
/// criterion less than half, so it takes more growth before the criterion rebuilds it
/// again (paper eq. 1 holds either way).
double IkdTree::left_share(Growth g, int axis) const {
  if (g.axis != axis) return 0.5;
  const double bias = kGrowthBias * (params_.alpha_balance - 0.5);
  return g.high ? 0.5 + bias : 0.5 - bias;
}

void IkdTree::set_root(std::int32_t idx) {
  root_ = idx;
  if (idx != kNone) meta_[idx].parent = kNone;
}

void IkdTree::set_child(std::int32_t parent, bool left, std::int32_t child) {
  (left ? nodes_[parent].left : nodes_[parent].right) = child;
  if (child != kNone) meta_[child].parent = parent;
}

void IkdTree::collect_items(std::int32_t idx, std::vector<Item>& out) const {
  if (idx == kNone) return;
  const Node& n = nodes_[idx];
  if (n.tree_deleted) return;
  if (n.leaf) {
    const Bucket& b = buckets_[std::size_t(n.left)];
    for (std::uint32_t live = b.live_mask(); live != 0; live &= live - 1) {
      const auto s = std::uint32_t(std::countr_zero(live));
      out.push_back({b.point(s), slot_id_[std::size_t(n.left) * kBucket + s]});
    }
    return;
  }
  collect_items(n.left, out);
  collect_items(n.right, out);
}

/// Returns the subtree's nodes and buckets to the free lists (the points' ids stay:
/// valid points are placed again by the caller, deleted ones freed theirs already).
void IkdTree::free_subtree(std::int32_t idx) {
  if (idx == kNone) return;
  const Node& n = nodes_[idx];
  if (n.leaf) {
    buckets_[std::size_t(n.left)].owner = kNone;
    free_buckets_.push_back(n.left);
  } else {
    free_subtree(n.left);
    free_subtree(n.right);
  }
  free_.push_back(idx);
}

/// Replaces the subtree at idx by a balanced one over its valid points (and `extra`).
std::int32_t IkdTree::rebuild(std::int32_t idx, std::span<const Item> extra, Growth growth) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t slots = meta_[idx].size;
  std::vector<Item>& pts = scratch_.rebuild;
  pts.clear();
  collect_items(idx, pts);
  pts.insert(pts.end(), extra.begin(), extra.end());
  const Eigen::Vector3f cell_min = meta_[idx].cell_min, cell_max = meta_[idx].cell_max;
  free_subtree(idx);
  const std::int32_t root = build_rec(pts, 0, pts.size(), cell_min, cell_max, growth);
  pts.clear();
  if (slots <= kBucket) return root;  // a leaf split: not counted as a rebuild
  ++stats_.rebuilds;
  stats_.rebuilt_nodes += slots;
  stats_.largest_rebuild = std::max(stats_.largest_rebuild, slots);
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_.rebuild_seconds += dt;
  if (slots >= params_.background_rebuild_size) stats_.large_rebuild_seconds += dt;
  return root;
}

/// Paper eq. 1 (balance) and eq. 2 (delete): rebuild when either is violated. A leaf
/// is rebuilt (compacted) when its deleted slots pass the delete criterion.
bool IkdTree::needs_rebuild(std::int32_t idx) const {
  const Node& n = nodes_[idx];
  const Meta& m = meta_[idx];
  const bool too_deleted = double(m.invalid) > params_.alpha_delete * double(m.size);
  if (n.leaf) return too_deleted;
  if (m.size < params_.min_rebuild_size) return false;
  const double left = n.left == kNone ? 0.0 : double(meta_[n.left].size);
  const double right = n.right == kNone ? 0.0 : double(meta_[n.right].size);
  const bool unbalanced = std::max(left, right) > params_.alpha_balance * double(m.size);
  return unbalanced || too_deleted;
}

/// Top-down over the nodes touched by the last update; rebuilds the topmost violator.
/// `changed` is set when a subtree below was rebuilt (its counts changed).
std::int32_t IkdTree::rebalance(std::int32_t idx, bool& changed) {
  if (idx == kNone || !nodes_[idx].touched) return idx;
  nodes_[idx].touched = false;
  if (needs_rebuild(idx) && !defer_rebuild(idx, Growth{})) {
    changed = true;
    return rebuild(idx, {}, Growth{});
  }
  if (nodes_[idx].tree_deleted || nodes_[idx].leaf) return idx;  // nothing to check below
  bool below = false;
  const std::int32_t left = rebalance(nodes_[idx].left, below);
  set_child(idx, true, left);
  const std::int32_t right = rebalance(nodes_[idx].right, below);
  set_child(idx, false, right);
  if (below) {
    pull_up(idx);
    changed = true;
  }
  return idx;
}

/// Hands the lazy `tree_deleted` label to the children (paper: "push down").
void IkdTree::push_down(std::int32_t idx) {
  const Node& n = nodes_[idx];
  if (!n.tree_deleted || n.leaf) return;
  for (const std::int32_t c : {n.left, n.right}) {
    if (c != kNone && !nodes_[c].tree_deleted) mark_subtree_deleted(c);
  }
}

/// Recomputes a node's counts, valid-point box and label from its children or its
/// bucket ("pull up").
void IkdTree::pull_up(std::int32_t idx) {
  Node& n = nodes_[idx];
  Meta& m = meta_[idx];
  m.box_min.setConstant(kInf);
  m.box_max.setConstant(-kInf);
  if (n.leaf) {
    const Bucket& b = buckets_[std::size_t(n.left)];
    m.size = b.count;
    m.invalid = std::uint32_t(std::popcount(b.deleted & b.used_mask()));
    sync_live(b);
    for (std::uint32_t live = b.live_mask(); live != 0; live &= live - 1) {
      const Eigen::Vector3f p = b.point(std::uint32_t(std::countr_zero(live)));
      m.box_min = m.box_min.cwiseMin(p);
      m.box_max = m.box_max.cwiseMax(p);
    }
  } else {
    m.size = 0;
    m.invalid = 0;
    for (const std::int32_t c : {n.left, n.right}) {
      if (c == kNone) continue;
      const Meta& child = meta_[c];
      m.size += child.size;
      m.invalid += child.invalid;
      m.box_min = m.box_min.cwiseMin(child.box_min);
      m.box_max = m.box_max.cwiseMax(child.box_max);
    }
  }
  n.tree_deleted = m.invalid == m.size;
}

void IkdTree::mark_subtree_deleted(std::int32_t idx) {
  Node& n = nodes_[idx];
  n.tree_deleted = true;
  if (n.leaf) {
    Bucket& b = buckets_[std::size_t(n.left)];
    b.deleted = b.used_mask();
    sync_live(b);
  }
  Meta& m = meta_[idx];
  m.invalid = m.size;
  m.box_min.setConstant(kInf);
  m.box_max.setConstant(-kInf);
}

// ---------------------------------------------------------------- updates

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
    VoxelKey key;
    std::size_t index;
    double d2;
    std::uint64_t code = 0;  // Z-order of the voxel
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
bool IkdTree::settle_voxel(const VoxelCoords& key, const Eigen::Vector3f& candidate,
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
    const double d2 = squared_distance_to_centre(in_voxel[j], key, voxel);
    if (d2 < best_d2) {
      best_d2 = d2;
      best = j;
    }
  }
  const bool candidate_wins = candidate_d2 < best_d2;
  if (!candidate_wins && in_voxel.size() <= 1) return false;  // the common case: nothing to do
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
    const VoxelKey cell = voxel_of(points[i], voxel);
    if (!pack_voxel(cell, keys[i])) {  // beyond the packed key range: the general path
      invalidate_voxels();
      scratch_.clear();
      return insert_downsampled(points);
    }
    dist2[i] = squared_distance_to_centre(points[i], cell, voxel);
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
    const VoxelKey cell = unpack_voxel(keys[i]);
    if (entry->value == kMulti) {  // maybe several points (from build() or a raw insert): search
      const std::size_t before = adds.size();
      const bool won = settle_voxel(cell, p, d2, adds, in_voxel, erased);
      if (won) ++added;
      if (adds.size() > before) {  // the voxel's points are gone; one is queued
        const Eigen::Vector3f q = adds.back();
        adds.pop_back();
        voxels_.assign(keys[i], queue(q, squared_distance_to_centre(q, cell, voxel), won));
      }
      continue;
    }
    const Handle h = loc_[std::size_t(entry->value)];
    if (!(d2 < squared_distance_to_centre(point_at(h), cell, voxel))) continue;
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

Eigen::Vector3f IkdTree::point_at(Handle h) const {
  return buckets_[std::size_t(h) / kBucket].point(std::uint32_t(h) % kBucket);
}

std::int32_t IkdTree::id_at(Handle h) const {
  return slot_id_[std::size_t(h)];
}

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

/// Lazily deletes one valid point: counts and labels up to the root, whose path is
/// marked for the rebalance() check (the boxes stay supersets until the next pull_up).
/// The caller updates the voxel index.
void IkdTree::delete_handle(Handle h) {
  Bucket& b = buckets_[std::size_t(h) / kBucket];
  const std::int32_t id = id_at(h);
  free_id(id);
  b.deleted |= std::uint32_t(1) << (std::uint32_t(h) % kBucket);
  sync_live(b);
  for (std::int32_t i = b.owner; i != kNone; i = meta_[i].parent) {
    if (i == pending_.old_root)
      pending_.log.push_back({LogKind::kDelete, Eigen::Vector3f::Zero(), id});
    Meta& m = meta_[i];
    m.invalid += 1;
    nodes_[i].touched = true;
    nodes_[i].tree_deleted = m.invalid == m.size;
  }
}

// ---------------------------------------------------------------- incremental rebuild

/// Whether the rebuild of idx (which breaks a criterion) is left to the incremental
/// path: a subtree of at least incremental_rebuild_size points starts a pending
/// rebuild if none is under way; otherwise it waits (the subtree stays as it is,
/// valid but less balanced, and is checked again by the next update passing it).
/// The pending subtree itself is never rebuilt at once (it may have shrunk below the
/// size meanwhile); an ancestor of it drops the pending rebuild and goes its own way.
bool IkdTree::defer_rebuild(std::int32_t idx, Growth growth) {
  if (pending_.active()) {
    if (idx == pending_.old_root) return true;  // under way
    // An ancestor of the pending subtree: its rebuild (at once or pending) covers it.
    if (below(pending_.old_root, idx)) {
      cancel_rebuild();
      ++stats_.superseded_incremental_rebuilds;
    }
  }
  if (params_.incremental_rebuild_size == 0 || meta_[idx].size < params_.incremental_rebuild_size)
    return false;
  if (!pending_.active() && !replaying_) start_rebuild(idx, growth);
  return true;
}

/// Takes the snapshot of idx's valid points and plans the build of its replacement.
void IkdTree::start_rebuild(std::int32_t idx, Growth growth) {
  ++stats_.started_incremental_rebuilds;
  stats_.incremental_rebuilt_nodes += meta_[idx].size;
  pending_ = {};
  pending_.old_root = idx;
  pending_.slots = meta_[idx].size;
  pending_.cell_min = meta_[idx].cell_min;
  pending_.cell_max = meta_[idx].cell_max;
  pending_.items.reserve(meta_[idx].size - meta_[idx].invalid);
  collect_items(idx, pending_.items);
  pending_.loc.assign(loc_.size(), kNone);
  if (!pending_.items.empty()) {
    pending_.tasks.push_back(
        {0, pending_.items.size(), pending_.cell_min, pending_.cell_max, kNone, false, growth});
  }
}

/// Drops a pending rebuild (its subtree is going away as a whole).
void IkdTree::cancel_rebuild() {
  if (!pending_.active()) return;
  if (pending_.new_root != kNone) free_subtree(pending_.new_root);
  free_ids_.insert(free_ids_.end(), pending_.freed_ids.begin(), pending_.freed_ids.end());
  pending_ = {};
}

/// Ids freed while a rebuild is pending are held back until it ends: the snapshot
/// may still hold them, so they must not name another point meanwhile.
void IkdTree::free_id(std::int32_t id) {
  (pending_.active() ? pending_.freed_ids : free_ids_).push_back(id);
}

/// Whether idx lies in the subtree of `top` (idx itself included).
bool IkdTree::below(std::int32_t idx, std::int32_t top) const {
  for (std::int32_t i = idx; i != kNone; i = meta_[i].parent)
    if (i == top) return true;
  return false;
}

void IkdTree::log_insert(std::span<const Item> items) {
  for (const Item& it : items) pending_.log.push_back({LogKind::kInsert, it.p, it.id});
}

/// One update's share of a pending rebuild, rebuild_step_work points of work: first
/// the build tasks (each costs its point count: a median split or a leaf), then the
/// replay of the logged updates on the new subtree (kReplayCost each; the log grows
/// meanwhile, the replay catches up); once it has, the new subtree replaces the old.
void IkdTree::advance_rebuild() {
  if (!pending_.active()) return;
  constexpr std::size_t kReplayCost = 16;  // ~ an insert's cost in build work units
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t work = 0;
  staging_ = true;
  while (!pending_.tasks.empty() && work < params_.rebuild_step_work) {
    const BuildTask task = pending_.tasks.back();
    pending_.tasks.pop_back();
    work += task.hi - task.lo;
    run_task(task);
  }
  if (pending_.tasks.empty()) {
    if (!pending_.items.empty()) std::vector<Item>().swap(pending_.items);
    // At least twice what was logged since the last step, so the replay catches up.
    const std::size_t grown = pending_.log.size() - pending_.logged_at_step;
    const std::size_t left = pending_.log.size() - pending_.replayed;
    const std::size_t budget =
        work < params_.rebuild_step_work ? (params_.rebuild_step_work - work) / kReplayCost : 0;
    const std::size_t count = std::min(left, std::max({budget, 2 * grown, std::size_t(1)}));
    replaying_ = true;
    replay(pending_.replayed, pending_.replayed + count);
    replaying_ = false;
    pending_.replayed += count;
  }
  pending_.logged_at_step = pending_.log.size();
  staging_ = false;
  if (pending_.tasks.empty() && pending_.replayed == pending_.log.size()) finish_rebuild();
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_.rebuild_seconds += dt;
  stats_.incremental_rebuild_seconds += dt;
}

/// A leaf over items[lo, hi), or one median split whose halves become new tasks.
void IkdTree::run_task(const BuildTask& t) {
  std::vector<Item>& items = pending_.items;
  std::int32_t idx;
  if (t.hi - t.lo <= kBucket) {
    idx = new_leaf(std::span<const Item>(items).subspan(t.lo, t.hi - t.lo), t.cell_min, t.cell_max);
  } else {
    Eigen::Vector3f mn = items[t.lo].p, mx = items[t.lo].p;
    for (std::size_t i = t.lo + 1; i < t.hi; ++i) {
      mn = mn.cwiseMin(items[i].p);
      mx = mx.cwiseMax(items[i].p);
    }
    int axis;
    (mx - mn).maxCoeff(&axis);
    float split;
    const std::size_t mid =
        split_items(items, t.lo, t.hi, axis, mn[axis], mx[axis], left_share(t.growth, axis), split);
    idx = new_node();
    nodes_[idx].axis = std::uint8_t(axis);
    nodes_[idx].split = split;
    Meta& m = meta_[idx];
    m.cell_min = t.cell_min;
    m.cell_max = t.cell_max;
    m.box_min = mn;  // all valid: the counts and box are final now
    m.box_max = mx;
    m.size = std::uint32_t(t.hi - t.lo);
    m.invalid = 0;
    Eigen::Vector3f left_max = t.cell_max, right_min = t.cell_min;
    left_max[axis] = split;
    right_min[axis] = split;
    pending_.tasks.push_back(
        {mid, t.hi, right_min, t.cell_max, idx, false, t.growth.below(axis, false)});
    pending_.tasks.push_back(
        {t.lo, mid, t.cell_min, left_max, idx, true, t.growth.below(axis, true)});
  }
  if (t.parent == kNone) {
    pending_.new_root = idx;
  } else {
    set_child(t.parent, t.left, idx);
  }
}

/// Replays log[begin, end) on the (detached) new subtree. The voxel index and the ids
/// already reflect these updates; only the new subtree's slots and counts change.
void IkdTree::replay(std::size_t begin, std::size_t end) {
  std::vector<Item> batch;
  const auto flush = [&] {
    if (batch.empty()) return;
    pending_.new_root = insert_batch_rec(pending_.new_root, batch, 0, batch.size(),
                                         pending_.cell_min, pending_.cell_max);
    if (pending_.new_root != kNone) meta_[pending_.new_root].parent = kNone;
    batch.clear();
  };
  for (std::size_t i = begin; i < end; ++i) {
    const LogEntry& e = pending_.log[i];
    if (e.kind == LogKind::kInsert) {  // consecutive inserts go down as one batch
      batch.push_back({e.p, e.id});
      continue;
    }
    flush();
    const Handle h = pending_.loc[std::size_t(e.id)];
    Bucket& b = buckets_[std::size_t(h) / kBucket];
    if (e.kind == LogKind::kReplace && b.in_cell(e.p)) {
      b.set(std::uint32_t(h) % kBucket, e.p);
      for (std::int32_t n = b.owner; n != kNone; n = meta_[n].parent) {
        meta_[n].box_min = meta_[n].box_min.cwiseMin(e.p);
        meta_[n].box_max = meta_[n].box_max.cwiseMax(e.p);
      }
      continue;
    }
    // A delete, or a replacement that leaves its leaf's cell: delete the slot (and
    // insert the point again under the same id).
    b.deleted |= std::uint32_t(1) << (std::uint32_t(h) % kBucket);
    sync_live(b);
    for (std::int32_t n = b.owner; n != kNone; n = meta_[n].parent) {
      meta_[n].invalid += 1;
      nodes_[n].touched = true;
      nodes_[n].tree_deleted = meta_[n].invalid == meta_[n].size;
    }
    if (e.kind == LogKind::kReplace) batch.push_back({e.p, e.id});
  }
  flush();
}

/// Swaps the (fully replayed) new subtree in for the old one: the points' locations
/// move to it, the old subtree is freed, the held-back ids are released, and the
/// ancestors' labels are pushed down and their counts and boxes recomputed.
void IkdTree::finish_rebuild() {
  const std::int32_t old_root = pending_.old_root;
  const std::int32_t parent = meta_[old_root].parent;
  const bool is_left = parent != kNone && nodes_[parent].left == old_root;
  const std::int32_t fresh = pending_.new_root;
  const auto attach = [&](std::int32_t sub) {
    if (parent == kNone) {
      set_root(sub);
    } else {
      set_child(parent, is_left, sub);
    }
  };
  // Lazy delete labels above must reach the path first, or the pull_up below would
  // count the stale subtrees beside it as valid again.
  std::vector<std::int32_t> path;
  for (std::int32_t i = parent; i != kNone; i = meta_[i].parent) path.push_back(i);
  for (auto it = path.rbegin(); it != path.rend(); ++it) push_down(*it);
  attach(fresh);
  relocate_subtree(fresh);
  free_subtree(old_root);
  free_ids_.insert(free_ids_.end(), pending_.freed_ids.begin(), pending_.freed_ids.end());
  ++stats_.incremental_rebuilds;
  stats_.largest_incremental_rebuild = std::max(stats_.largest_incremental_rebuild, pending_.slots);
  pending_ = {};
  for (std::int32_t i = parent; i != kNone; i = meta_[i].parent) pull_up(i);
  if (fresh != kNone && nodes_[fresh].touched) {
    bool changed = false;
    attach(rebalance(fresh, changed));
    for (std::int32_t i = parent; i != kNone; i = meta_[i].parent) pull_up(i);
  }
}

/// Points loc_ at the valid points below idx.
void IkdTree::relocate_subtree(std::int32_t idx) {
  if (idx == kNone || nodes_[idx].tree_deleted) return;
  const Node& n = nodes_[idx];
  if (n.leaf) {
    const Bucket& b = buckets_[std::size_t(n.left)];
    for (std::uint32_t live = b.live_mask(); live != 0; live &= live - 1) {
      const auto s = std::uint32_t(std::countr_zero(live));
      const Handle h = n.left * Handle(kBucket) + Handle(s);
      loc_[std::size_t(slot_id_[std::size_t(h)])] = h;
    }
    return;
  }
  relocate_subtree(n.left);
  relocate_subtree(n.right);
}

// ---------------------------------------------------------------- self-check

std::string IkdTree::check_invariants() const {
  std::string err;
  if (root_ != kNone && meta_[root_].parent != kNone) return "root has a parent";
  check_rec(root_, err);
  return err;
}

/// Counts, boxes, split planes, parents and point locations below idx (a subtree
/// under a lazy delete label is skipped: its fields may be stale by design).
void IkdTree::check_rec(std::int32_t idx, std::string& err) const {
  if (idx == kNone || !err.empty()) return;
  const Node& n = nodes_[idx];
  const Meta& m = meta_[idx];
  const auto fail = [&](const std::string& what) {
    if (err.empty()) err = "node " + std::to_string(idx) + ": " + what;
  };
  if (n.tree_deleted) {
    if (m.invalid != m.size) fail("deleted label but invalid != size");
    return;
  }
  const auto contains = [](const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                           const Eigen::Vector3f& p) {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  };
  if (n.leaf) {
    const Bucket& b = buckets_[std::size_t(n.left)];
    if (b.owner != idx) fail("bucket owner");
    if (std::uint32_t(n.right) != b.live_mask()) fail("leaf's live mask");
    if (m.size != b.count) fail("leaf size");
    if (m.invalid != std::uint32_t(std::popcount(b.deleted & b.used_mask()))) fail("leaf invalid");
    for (std::uint32_t live = b.live_mask(); live != 0; live &= live - 1) {
      const auto s = std::uint32_t(std::countr_zero(live));
      const Eigen::Vector3f p = b.point(s);
      if (!contains(m.box_min, m.box_max, p)) fail("point outside its leaf box");
      if (!contains(m.cell_min, m.cell_max, p)) fail("point outside its leaf cell");
      const Handle h = n.left * Handle(kBucket) + Handle(s);
      if (loc_[std::size_t(slot_id_[std::size_t(h)])] != h)
        fail("loc_ of id " + std::to_string(slot_id_[std::size_t(h)]));
    }
    return;
  }
  std::uint32_t size = 0, invalid = 0;
  for (const std::int32_t c : {n.left, n.right}) {
    if (c == kNone) continue;
    if (meta_[c].parent != idx) fail("child's parent");
    size += meta_[c].size;
    invalid += meta_[c].invalid;
    if (meta_[c].size > meta_[c].invalid && (!contains(m.box_min, m.box_max, meta_[c].box_min) ||
                                             !contains(m.box_min, m.box_max, meta_[c].box_max)))
      fail("child box outside the box");
  }
  if (size != m.size) fail("size " + std::to_string(m.size) + " != " + std::to_string(size));
  if (invalid != m.invalid) fail("invalid");
  if (n.left != kNone && meta_[n.left].size > meta_[n.left].invalid &&
      meta_[n.left].box_max[n.axis] > n.split)
    fail("left side beyond the split");
  if (n.right != kNone && meta_[n.right].size > meta_[n.right].invalid &&
      meta_[n.right].box_min[n.axis] < n.split)
    fail("right side before the split");
  check_rec(n.left, err);
  check_rec(n.right, err);
}

// ---------------------------------------------------------------- the voxel index

/// Packs p's voxel index into 63 bits (21 per axis); false if it does not fit.
bool IkdTree::voxel_key(const Eigen::Vector3f& p, std::uint64_t& key) const {
  return pack_voxel(voxel_of(p, params_.downsample_voxel), key);
}

IkdTree::VoxelCoords IkdTree::unpack_voxel(std::uint64_t key) {
  constexpr std::uint64_t kMask = (std::uint64_t(1) << kKeyBits) - 1;
  VoxelCoords k;
  for (int a = 0; a < 3; ++a) k[a] = std::int64_t((key >> (kKeyBits * a)) & kMask) - kKeyHalf;
  return k;
}

bool IkdTree::pack_voxel(const VoxelCoords& k, std::uint64_t& key) {
  key = 0;
  for (int a = 0; a < 3; ++a) {
    if (k[a] < -kKeyHalf || k[a] >= kKeyHalf) return false;
    key |= std::uint64_t(k[a] + kKeyHalf) << (kKeyBits * a);
  }
  return true;
}

/// Enters a new point in the voxel index.
void IkdTree::index_point(const Eigen::Vector3f& p, std::int32_t id) {
  if (!voxels_valid_) return;
  std::uint64_t key;
  if (!voxel_key(p, key)) {
    invalidate_voxels();
    return;
  }
  bool fresh;
  VoxelTable::Entry& entry = voxels_.insert(key, fresh);
  if (entry.value == kMulti) return;
  // New, or a placeholder of a raw insert, or a queued point of a downsampled one.
  entry.value = id;
  entry.hint = hint_of(squared_distance_to_centre(p, voxel_of(p, params_.downsample_voxel),
                                                  params_.downsample_voxel));
}

/// Drops the entry of a valid point that is being deleted (a kMulti entry stays).
void IkdTree::unindex_point(Handle h) {
  if (!voxels_valid_) return;
  std::uint64_t key;
  if (!voxel_key(point_at(h), key)) return;
  const VoxelTable::Entry* entry = voxels_.find(key);
  if (entry != nullptr && entry->value == id_at(h)) voxels_.erase(key);
}

/// A valid point is being deleted: its index entry and id go (the slot keeps a stale
/// id, never read again); a point of the pending subtree is logged for the replay.
void IkdTree::retire_point(Handle h, bool in_pending) {
  unindex_point(h);
  const std::int32_t id = id_at(h);
  free_id(id);
  if (in_pending) pending_.log.push_back({LogKind::kDelete, Eigen::Vector3f::Zero(), id});
}

/// retire_point() for every valid point below idx (before a lazy delete label).
void IkdTree::retire_subtree(std::int32_t idx, bool in_pending) {
  if (idx == kNone || nodes_[idx].tree_deleted) return;
  in_pending = in_pending || idx == pending_.old_root;
  const Node& n = nodes_[idx];
  if (n.leaf) {
    const Bucket& b = buckets_[std::size_t(n.left)];
    for (std::uint32_t live = b.live_mask(); live != 0; live &= live - 1)
      retire_point(n.left * Handle(kBucket) + std::countr_zero(live), in_pending);
    return;
  }
  retire_subtree(n.left, in_pending);
  retire_subtree(n.right, in_pending);
}

void IkdTree::invalidate_voxels() {
  voxels_valid_ = false;
  voxels_.clear();
}

/// Indexes every valid point (after build()); false (index cleared) if a point lies
/// beyond the packed key range.
bool IkdTree::reindex_all() {
  voxels_.clear();
  const double voxel = params_.downsample_voxel;
  if (voxel <= 0.0) return false;
  voxels_.reserve(size());
  // Keys first, then the table entries, each loaded kAhead points ahead.
  std::vector<std::uint64_t>& keys = scratch_.keys;
  std::vector<double>& dist2 = scratch_.dist2;
  std::vector<Item>& items = scratch_.rebuild;
  keys.clear();
  dist2.clear();
  items.clear();
  collect_items(root_, items);
  for (const Item& it : items) {
    const VoxelKey cell = voxel_of(it.p, voxel);
    std::uint64_t key;
    if (!pack_voxel(cell, key)) {
      voxels_.clear();
      scratch_.clear();
      return false;
    }
    keys.push_back(key);
    dist2.push_back(squared_distance_to_centre(it.p, cell, voxel));
  }
  constexpr std::size_t kAhead = 16;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i + kAhead < items.size()) voxels_.prefetch(keys[i + kAhead]);
    bool fresh;
    VoxelTable::Entry& entry = voxels_.insert(keys[i], fresh);
    if (fresh) {
      entry.value = items[i].id;
      entry.hint = hint_of(dist2[i]);
    } else {
      entry.value = kMulti;
    }
  }
  scratch_.clear();
  return true;
}

namespace {
std::size_t mix(std::uint64_t x) {
  // splitmix64 finaliser: spreads the packed voxel coordinates over all bits.
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return std::size_t(x);
}
}  // namespace

std::size_t IkdTree::VoxelTable::slot_of(std::uint64_t key) const {
  return mix(key) & (slots_.size() - 1);
}

void IkdTree::VoxelTable::prefetch(std::uint64_t key) const {
  if (!slots_.empty()) __builtin_prefetch(&slots_[slot_of(key)]);
}

IkdTree::VoxelTable::Entry* IkdTree::VoxelTable::find(std::uint64_t key) {
  if (slots_.empty()) return nullptr;
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = slot_of(key);; i = (i + 1) & mask) {
    if (slots_[i].key == key) return &slots_[i];
    if (slots_[i].key == kEmpty) return nullptr;
  }
}

IkdTree::VoxelTable::Entry& IkdTree::VoxelTable::insert(std::uint64_t key, bool& fresh) {
  if (2 * (count_ + 1) > slots_.size()) grow(2 * (count_ + 1));
  const std::size_t mask = slots_.size() - 1;
  std::size_t i = slot_of(key);
  while (slots_[i].key != kEmpty && slots_[i].key != key) i = (i + 1) & mask;
  fresh = slots_[i].key == kEmpty;
  if (fresh) {
    slots_[i] = Entry{key, kNone, std::numeric_limits<float>::infinity()};
    ++count_;
  }
  return slots_[i];
}

void IkdTree::VoxelTable::assign(std::uint64_t key, std::int32_t value, float hint) {
  bool fresh;
  Entry& e = insert(key, fresh);
  e.value = value;
  e.hint = hint;
}

void IkdTree::VoxelTable::reserve(std::size_t count) {
  if (2 * count > slots_.size()) grow(2 * count);
}

/// Linear-probing delete by backward shift: no tombstones, so look-ups stay short.
void IkdTree::VoxelTable::erase(std::uint64_t key) {
  if (slots_.empty()) return;
  const std::size_t mask = slots_.size() - 1;
  std::size_t i = slot_of(key);
  while (slots_[i].key != key) {
    if (slots_[i].key == kEmpty) return;
    i = (i + 1) & mask;
  }
  for (std::size_t j = (i + 1) & mask; slots_[j].key != kEmpty; j = (j + 1) & mask) {
    const std::size_t home = slot_of(slots_[j].key);
    // The entry at j may move to the hole at i unless its home lies cyclically in (i, j].
    const bool stays = i < j ? (home > i && home <= j) : (home > i || home <= j);
    if (stays) continue;
    slots_[i] = slots_[j];
    i = j;
  }
  slots_[i].key = kEmpty;
  --count_;
  ++moves_;
}

void IkdTree::VoxelTable::clear() {
  std::fill(slots_.begin(), slots_.end(), Entry{});
  count_ = 0;
  ++moves_;
}

/// Rehashes into a capacity of at least `slots` (a power of two, at least twice the old).
void IkdTree::VoxelTable::grow(std::size_t slots) {
  ++moves_;
  std::vector<Entry> old = std::move(slots_);
  std::size_t capacity = std::max<std::size_t>(64, 2 * old.size());
  while (capacity < slots) capacity *= 2;
  slots_.assign(capacity, Entry{});
  count_ = 0;
  for (const Entry& e : old)
    if (e.key != kEmpty) assign(e.key, e.value, e.hint);
}

// ---------------------------------------------------------------- queries

/// kNN search (Arya & Mount's incremental distance): `d2` of a pending subtree is the
/// squared distance from q to its cell, built from the per-axis offsets `offset` to
/// the split planes crossed so far (left subtree <= split <= right subtree on the
/// node's axis, kept by build and insert). The search walks down to the leaf of q,
/// keeping each far sibling on a stack, scans the leaf, then takes the deepest
/// sibling whose cell can still hold a point nearer than `worst` (checked again when
/// taken: `worst` shrinks meanwhile), so pruned subtrees are never loaded. `out` is
/// kept sorted.
void IkdTree::knn_search(std::int32_t root, float root_d2, const Eigen::Vector3f& root_offset,
                         KnnState& st) const {
  const Eigen::Vector3f& q = st.q;
  struct Pending {
    Eigen::Vector3f offset;
    float d2;
    std::int32_t idx;
  };
  std::array<Pending, 48> stack;  // deeper trees fall back to a recursive call
  std::size_t top = 0;
  stack[top++] = Pending{root_offset, root_d2, root};
  while (top > 0) {
    const Pending cur = stack[--top];
    if (!(cur.d2 <= st.worst * kBoundSlack)) continue;
    std::int32_t idx = cur.idx;
    for (;;) {
      const Node& n = nodes_[idx];
      if (n.tree_deleted) break;
      if (n.leaf) {
        knn_leaf(buckets_[std::size_t(n.left)], std::uint32_t(n.right), st);
        break;
      }
      const int axis = n.axis;
      const float diff = q[axis] - n.split;
      const std::int32_t near = diff < 0.f ? n.left : n.right;
      const std::int32_t far = diff < 0.f ? n.right : n.left;
      const float far_d2 = cur.d2 - cur.offset[axis] * cur.offset[axis] + diff * diff;
      if (far != kNone && far_d2 <= st.worst * kBoundSlack) {
        Pending sibling{cur.offset, far_d2, far};
        sibling.offset[axis] = diff;
        if (top < stack.size()) {
          stack[top++] = sibling;
        } else {
          knn_search(far, far_d2, sibling.offset, st);
        }
      }
      if (near == kNone) break;
      idx = near;
    }
  }
}

/// The leaf scan: all kBucket distances at once (unused slots hold +inf and are
/// masked out with the deleted ones), then the admitted ones into the sorted list.
void IkdTree::knn_leaf(const Bucket& b, std::uint32_t live, KnnState& st) const {
  const float qx = st.q.x(), qy = st.q.y(), qz = st.q.z();
  std::array<float, kBucket> d2;
  for (std::uint32_t s = 0; s < kBucket; ++s) {
    const float dx = b.x[s] - qx, dy = b.y[s] - qy, dz = b.z[s] - qz;
    d2[s] = dx * dx + dy * dy + dz * dz;
  }
  float worst = st.worst;
  std::uint32_t admit = 0;
  for (std::uint32_t s = 0; s < kBucket; ++s) admit |= std::uint32_t(d2[s] <= worst) << s;
  admit &= live;
  if (admit == 0) return;
  Neighbor* best = st.best;
  const std::size_t k = st.k;
  std::size_t count = st.count;
  for (; admit != 0; admit &= admit - 1) {
    const auto s = std::uint32_t(std::countr_zero(admit));
    const float d = d2[s];
    // Full list: only strictly nearer than the k-th enters (the first of ties stays).
    if (count == k && !(d < worst)) continue;
    std::size_t i = count < k ? count++ : k - 1;
    for (; i > 0 && best[i - 1].squared_distance > d; --i) best[i] = best[i - 1];
    best[i] = Neighbor{b.point(s), d};
    if (count == k) worst = best[k - 1].squared_distance;
  }
  st.count = count;
  st.worst = worst;
}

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
        if (inside(p, box)) fn(p);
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

int IkdTree::depth_rec(std::int32_t idx) const {
  if (idx == kNone) return 0;
  if (nodes_[idx].leaf) return 1;
  return 1 + std::max(depth_rec(nodes_[idx].left), depth_rec(nodes_[idx].right));
}

}  // namespace limo
