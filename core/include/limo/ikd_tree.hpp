// The map: an incremental kd-tree after the ideas of the ikd-Tree paper
// (Cai, Xu, Zhang, "ikd-Tree: An Incremental K-D Tree for Robotic Applications", 2021):
// point-wise insertion with on-tree voxel downsampling, lazy deletion labels
// (pushed down / pulled up along the visited path), and partial rebuilding of any
// subtree that breaks the balance criterion (paper eq. 1, alpha_bal) or the delete
// criterion (paper eq. 2, alpha_del).
//
// Beyond the paper (measured, see bench/core/bench_ikd_tree.cpp):
//  * points live in leaf buckets of up to kBucket points, coordinates in separate
//    arrays, so the kNN scans a leaf in one vectorised pass; interior nodes are 16
//    bytes. The kNN walks down to the query's leaf, keeps the far siblings on a stack
//    and enters one only if its cell is still nearer than the current k-th distance;
//  * the downsampling finds a voxel's kept point by a hash index (voxel -> point id)
//    instead of a box search, and a nearer point replaces it in its slot when it lies
//    in that leaf's cell, so a rotation over mapped ground costs O(1) per point; a
//    point keeps its id while rebuilds move it (id -> slot table), so a rebuild never
//    touches the hash index; a batch descends the tree as a whole, so fresh ground
//    rebuilds each tipped subtree once;
//  * an index entry (16 bytes: key, id, and a float upper bound of the point's rank, its
//    squared distance to the voxel centre, or 0 when a voxel keeps its first point)
//    decides most points of a revisit alone: a point ranked no lower than that bound
//    cannot win (a voxel's rank only drops during a batch), so a first pass drops those
//    at one cache line each (with VoxelKeep::kFirst every point of an occupied voxel);
//    only the others read the kept point, in input order;
//  * builds place split planes on voxel faces (from a histogram of voxel slabs, where
//    the balance allows), so a voxel lies in one leaf's cell and a nearer point almost
//    always replaces the kept one in place rather than by delete + insert;
//  * a rebuild after one-sided growth (one child broke the balance criterion) splits
//    across the growth direction 55/45, the growing side the smaller share, so a map
//    growing at its front (the car driving on) is rebuilt less often.
//
// Large rebuilds (measured, BM_Ikd_MovingMap): the paper rebuilds subtrees of >= 1500
// points in a second thread. Here a subtree of >= incremental_rebuild_size points is
// rebuilt incrementally in the calling thread instead: a snapshot of its points, a
// balanced replacement built by rebuild_step_work points of work per update while the
// old subtree keeps serving queries and updates (which are logged), the log replayed
// on the replacement, then the swap. Per-update work is bounded (besides the O(n)
// copies at the snapshot and the swap), the result is deterministic (counts, not
// clocks, pace it), and there are no threads, locks or data races. Contents and query
// results do not depend on when a rebuild happens, only the tree's shape does.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "limo/voxel_key.hpp"

namespace limo {

struct IkdTreeParams {
  double downsample_voxel = 0.2;  ///< m, edge of the on-tree downsampling voxel (<=0: off)
  VoxelKeep downsample_keep = VoxelKeep::kNearestCentre;  ///< which point a voxel keeps
  double alpha_balance = 0.6;         ///< -, balance criterion: a child may hold at most this
                                      ///< fraction of its parent's subtree (paper eq. 1)
  double alpha_delete = 0.5;          ///< -, delete criterion: at most this fraction of a
                                      ///< subtree may be lazily deleted (paper eq. 2)
  std::size_t min_rebuild_size = 64;  ///< points, smaller subtrees are never rebuilt for balance
                                      ///< (at most ~2 levels deeper; builds split small sets on
                                      ///< voxel faces up to the criterion, so smaller ones
                                      ///< would tip and be rebuilt by the next few inserts)
  std::size_t background_rebuild_size = 1500;   ///< points, the paper's threshold for a rebuild
                                                ///< in a second thread; here only the size from
                                                ///< which IkdTreeStats::large_rebuild_seconds
                                                ///< counts a synchronous rebuild
  std::size_t incremental_rebuild_size = 8192;  ///< points, a subtree at least this large that
                                                ///< breaks a criterion is rebuilt over several
                                                ///< updates while the old one serves (0: never)
  std::size_t rebuild_step_work = 100'000;      ///< points, work of a pending rebuild per update
                                                ///< (a median split or leaf costs its points, a
                                                ///< replayed update 16)
};

/// Axis-aligned box, closed on both ends: a point p is inside iff min <= p <= max.
struct AlignedBox {
  Eigen::Vector3f min;  ///< m, lower corner
  Eigen::Vector3f max;  ///< m, upper corner
};

/// One kNN result.
struct Neighbour {
  Eigen::Vector3f point;   ///< m, the map point
  float squared_distance;  ///< m^2, to the query
};

/// Counters for the caller's diagnostics (cumulative since construction or build()).
struct IkdTreeStats {
  std::size_t rejected_nonfinite = 0;  ///< points skipped by build/insert for NaN/inf coordinates
  std::size_t rebuilds = 0;            ///< partial (or full) rebuilds at once (leaf splits not
                                       ///< counted)
  std::size_t rebuilt_nodes = 0;       ///< point slots visited by those rebuilds
  std::size_t largest_rebuild = 0;     ///< point slots, largest single rebuilt subtree
  double rebuild_seconds = 0.0;        ///< s (wall), spent in rebuilds (diagnostic only)
  double large_rebuild_seconds = 0.0;  ///< s (wall), of that in synchronous rebuilds of at
                                       ///< least background_rebuild_size points
  std::size_t started_incremental_rebuilds = 0;     ///< rebuilds begun over several updates
  std::size_t incremental_rebuilds = 0;             ///< of those, completed (swapped in)
  std::size_t largest_incremental_rebuild = 0;      ///< points (slots), largest such subtree
  std::size_t incremental_rebuilt_nodes = 0;        ///< point slots of the subtrees whose
                                                    ///< incremental rebuild began
  std::size_t superseded_incremental_rebuilds = 0;  ///< dropped for a rebuild of an ancestor
  double incremental_rebuild_seconds = 0.0;         ///< s (wall), their steps (in rebuild_seconds)
};

/// Incremental kd-tree over 3-D points (in leaf buckets of up to kBucket points).
///
/// Bad input: points with NaN/inf coordinates given to build()/insert() are skipped
/// and counted in stats().rejected_nonfinite; a non-finite query point, box or
/// radius, k <= 0, or a negative max distance/radius throws std::invalid_argument.
/// Equal points (with downsampling off) are kept as separate points.
class IkdTree {
 public:
  /// Points per leaf bucket at most (a build fills leaves up to this; an insert into a
  /// full leaf splits it).
  static constexpr std::uint32_t kBucket = 16;

  explicit IkdTree(IkdTreeParams params = {});

  /// Replaces the contents by `points` (no downsampling), as one balanced tree.
  void build(std::span<const Eigen::Vector3f> points);

  /// Adds points; with `downsample` and a positive voxel each occupied voxel keeps
  /// one point, by params.downsample_keep: the one nearest its centre (kNearestCentre: a
  /// new point replaces the kept one only if strictly nearer), or the first it received
  /// (kFirst: a point goes only into an empty voxel; a voxel that holds several points,
  /// after build() or a raw insert, keeps them). Returns the number of points added to
  /// the tree (new voxels and replacements). The batch descends the tree as a whole, each subtree
  /// that would break the criteria is rebuilt once with its share; a batch of at least half the
  /// tree's size is merged by one full rebuild. Either way the contents are the same.
  std::size_t insert(std::span<const Eigen::Vector3f> points, bool downsample = true);

  /// Deletes every valid point exactly equal to one of `points`. Returns #deleted.
  std::size_t remove_points(std::span<const Eigen::Vector3f> points);
  /// Deletes every valid point inside `box`. Returns #deleted.
  std::size_t remove_box(const AlignedBox& box);
  /// Deletes every valid point outside `keep` (the local map). Returns #deleted.
  std::size_t remove_outside(const AlignedBox& keep);

  /// The (up to) k nearest points within `max_distance` (m) of q, ascending distance.
  void knn(const Eigen::Vector3f& q, int k, float max_distance, std::vector<Neighbour>& out) const;
  /// All points within `radius` (m) of q (distance <= radius), in no particular order.
  void radius_search(const Eigen::Vector3f& q, float radius,
                     std::vector<Eigen::Vector3f>& out) const;
  /// All points inside `box`, in no particular order.
  void box_search(const AlignedBox& box, std::vector<Eigen::Vector3f>& out) const;

  std::size_t size() const;  ///< valid (non-deleted) points
  int depth() const;         ///< longest root-to-leaf path in nodes, the leaf counted (0: empty)
  std::vector<Eigen::Vector3f> points() const;  ///< all valid points, in tree order
  std::size_t node_count() const;  ///< point slots in the tree, lazily deleted ones included
  const IkdTreeStats& stats() const { return stats_; }
  /// For tests: "" if the internal invariants hold (counts, boxes, split planes,
  /// parents, point locations), else a description of the first violation found.
  std::string check_invariants() const;
  const IkdTreeParams& params() const { return params_; }

 private:
  static constexpr std::int32_t kNone = -1;
  static constexpr std::int32_t kMulti = -2;  // voxel index: the voxel may hold several points

  // A node is split in two parallel arrays: what kNN reads (16 bytes, four nodes per
  // cache line) and what the updates and range queries need besides. Points live in
  // the leaves only, in buckets of up to kBucket points.
  struct alignas(16) Node {
    float split = 0.f;           // internal: left subtree <= split <= right subtree on `axis`
    std::int32_t left = kNone;   // internal: children (kNone: empty); leaf: the bucket
    std::int32_t right = kNone;  // leaf: the bucket's live_mask() (kNN skips the header)
    std::uint8_t axis = 0;       // split axis
    bool leaf = false;           // a leaf: `left` indexes buckets_
    bool tree_deleted = false;   // lazy label: the whole subtree is deleted
    bool touched = false;        // visited by the current update; checked by rebalance()
  };
  /// A leaf's points, coordinates in separate arrays (the kNN scan computes all
  /// kBucket distances at once). Slots at and beyond `count` are unused.
  struct alignas(64) Bucket {
    std::array<float, kBucket> x{}, y{}, z{};
    std::uint32_t count = 0;     // slots in use
    std::uint32_t deleted = 0;   // bit s: slot s is (lazily) deleted
    std::uint32_t replaced = 0;  // bit s: slot s came from the current downsampled insert
    std::int32_t owner = kNone;  // the leaf node
    // A copy of the owner's cell (Meta::cell_*, fixed for a node's life), on the line
    // of the counts, so an in-place replacement checks it without loading the Meta.
    Eigen::Vector3f cell_min = Eigen::Vector3f::Zero(), cell_max = Eigen::Vector3f::Zero();
    Eigen::Vector3f point(std::uint32_t s) const { return {x[s], y[s], z[s]}; }
    bool in_cell(const Eigen::Vector3f& p) const {
      return (p.array() >= cell_min.array()).all() && (p.array() <= cell_max.array()).all();
    }
    void set(std::uint32_t s, const Eigen::Vector3f& p) {
      x[s] = p.x();
      y[s] = p.y();
      z[s] = p.z();
    }
    std::uint32_t used_mask() const {
      return count >= 32 ? ~std::uint32_t(0) : (std::uint32_t(1) << count) - 1u;
    }
    std::uint32_t live_mask() const { return used_mask() & ~deleted; }
  };
  struct Meta {
    Eigen::Vector3f box_min;  // bounding box of the subtree's valid points
    Eigen::Vector3f box_max;  // (empty: min = +inf, max = -inf)
    // (a superset after an in-place replacement or a delete by handle; pull_up tightens;
    // meaningless without valid points, see live_box())
    Eigen::Vector3f cell_min;  // the region the split planes of the ancestors leave to
    Eigen::Vector3f cell_max;  // this subtree (+-inf where unbounded)
    std::int32_t parent = kNone;
    std::uint32_t size = 0;     // point slots in the subtree, deleted ones included
    std::uint32_t invalid = 0;  // deleted slots in the subtree
    /// The box an insert grows from: the valid-point box, or empty when the subtree
    /// has no valid point (a lazy delete, by handle or replayed on a pending rebuild,
    /// leaves that box stale, possibly outside the ancestors' boxes).
    void live_box(Eigen::Vector3f& lo, Eigen::Vector3f& hi) const {
      if (invalid == size) {
        lo.setConstant(std::numeric_limits<float>::infinity());
        hi.setConstant(-std::numeric_limits<float>::infinity());
      } else {
        lo = box_min;
        hi = box_max;
      }
    }
  };
  /// A point's place: bucket * kBucket + slot. A point keeps its id (index into loc_,
  /// what the voxel index stores) while it moves between buckets in rebuilds.
  using Handle = std::int32_t;
  struct Item {
    Eigen::Vector3f p;
    std::int32_t id;  // kNone: a new point
  };

  /// Open-addressing hash map, packed voxel key -> point id (linear probing,
  /// backward-shift deletion), one 16-byte entry per slot so a look-up reads one cache
  /// line. While `voxels_valid_`: a voxel without entry holds no valid point; an entry
  /// with value i >= 0 means point id i is the voxel's only valid point, and its `hint`
  /// is a float at least that point's rank (keep_rank(): its squared distance to the
  /// voxel centre, or 0 when the first point stays; +inf: unknown), so a candidate
  /// ranked at least that high loses without a look at the point;
  /// kMulti means any number (a box search decides).
  class VoxelTable {
   public:
    static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
    struct Entry {
      std::uint64_t key = kEmpty;
      std::int32_t value = kNone;
      float hint = std::numeric_limits<float>::infinity();  // m^2, see above
    };
    Entry* find(std::uint64_t key);
    /// The key's entry, added (value kNone, hint +inf; `fresh` set) if it had none.
    Entry& insert(std::uint64_t key, bool& fresh);
    void prefetch(std::uint64_t key) const;
    void assign(std::uint64_t key, std::int32_t value,
                float hint = std::numeric_limits<float>::infinity());
    void reserve(std::size_t count);  ///< room for `count` entries without a rehash
    void erase(std::uint64_t key);
    void clear();
    std::size_t size() const { return count_; }
    /// Counts the operations that may move or drop entries (erase, grow, clear): an
    /// Entry* stays valid while this is unchanged.
    std::uint64_t moves() const { return moves_; }

   private:
    std::size_t slot_of(std::uint64_t key) const;
    void grow(std::size_t slots);
    std::vector<Entry> slots_;
    std::size_t count_ = 0;
    std::uint64_t moves_ = 0;
  };

  /// Which side of a rebuilt subtree grew (the one that broke the balance criterion,
  /// paper eq. 1): splits of the rebuild across that direction leave it the smaller
  /// share. Handed down to the children that border the growing side.
  struct Growth {
    std::int8_t axis = -1;  // -1: no hint
    bool high = false;      // toward larger coordinates on `axis`
    /// The hint for a child of a split on `axis` (left or right of it).
    Growth below(int split_axis, bool left) const {
      return split_axis != axis || left != high ? *this : Growth{};
    }
  };

  // Region test used by the erase traversal.
  enum class Overlap { kNone, kAll, kSome };

  // Tree construction and maintenance.
  std::int32_t new_node();
  std::int32_t new_leaf(std::span<const Item> pts, const Eigen::Vector3f& cell_min,
                        const Eigen::Vector3f& cell_max);
  void append_to_leaf(std::int32_t leaf, std::span<const Item> pts);
  std::int32_t new_id(Handle h);
  std::int32_t build_rec(std::vector<Item>& pts, std::size_t lo, std::size_t hi,
                         const Eigen::Vector3f& cell_min, const Eigen::Vector3f& cell_max,
                         Growth growth);
  std::size_t split_items(std::vector<Item>& pts, std::size_t lo, std::size_t hi, int axis,
                          float axis_min, float axis_max, double share, float& split) const;
  double left_share(Growth g, int axis) const;
  void set_root(std::int32_t idx);
  void set_child(std::int32_t parent, bool left, std::int32_t child);
  void collect_items(std::int32_t idx, std::vector<Item>& out) const;
  void free_subtree(std::int32_t idx);
  std::int32_t rebuild(std::int32_t idx, std::span<const Item> extra, Growth growth);
  std::int32_t rebalance(std::int32_t idx, bool& changed);
  bool needs_rebuild(std::int32_t idx) const;
  void push_down(std::int32_t idx);
  void pull_up(std::int32_t idx);
  void mark_subtree_deleted(std::int32_t idx);

  // Updates.
  void add_batch(std::span<const Eigen::Vector3f> points);
  std::int32_t insert_batch_rec(std::int32_t idx, std::vector<Item>& pts, std::size_t lo,
                                std::size_t hi, const Eigen::Vector3f& cell_min,
                                const Eigen::Vector3f& cell_max);
  template <class Classify, class Match>
  std::size_t erase(const Classify& classify, const Match& match);
  template <class Classify, class Match>
  std::size_t erase_rec(std::int32_t idx, const Classify& classify, const Match& match,
                        bool in_pending = false);
  std::size_t insert_raw(std::span<const Eigen::Vector3f> points);
  std::size_t insert_downsampled(std::span<const Eigen::Vector3f> points);
  std::size_t insert_downsampled_indexed(std::span<const Eigen::Vector3f> points);
  bool settle_voxel(const VoxelIndex& key, const Eigen::Vector3f& candidate, double candidate_d2,
                    std::vector<Eigen::Vector3f>& adds, std::vector<Eigen::Vector3f>& in_voxel,
                    std::size_t& erased);
  void delete_handle(Handle h);
  void replace_point(Handle h, const Eigen::Vector3f& p);
  Eigen::Vector3f point_at(Handle h) const;
  void sync_live(const Bucket& b) { nodes_[b.owner].right = std::int32_t(b.live_mask()); }
  std::int32_t id_at(Handle h) const;

  // The voxel index of the downsampling (see VoxelTable; keys from voxel_key.hpp).
  bool voxel_key(const Eigen::Vector3f& p, std::uint64_t& key) const;
  void index_point(const Eigen::Vector3f& p, std::int32_t id);
  void unindex_point(Handle h);
  void retire_point(Handle h, bool in_pending);
  void retire_subtree(std::int32_t idx, bool in_pending);

  // The incremental rebuild of a large subtree (bounded work per update).
  enum class LogKind : std::uint8_t { kInsert, kDelete, kReplace };
  struct LogEntry {  // an update of the pending subtree since its snapshot
    LogKind kind;
    Eigen::Vector3f p;  // kInsert, kReplace: the point
    std::int32_t id;
  };
  struct BuildTask {  // build items[lo, hi) below `parent` (kNone: the new root)
    std::size_t lo, hi;
    Eigen::Vector3f cell_min, cell_max;
    std::int32_t parent;
    bool left;
    Growth growth;
  };
  struct PendingRebuild {
    std::int32_t old_root = kNone;  // the subtree being replaced (still in the tree)
    std::int32_t new_root = kNone;  // its replacement (detached) as far as built
    std::size_t slots = 0;          // of the old subtree at the snapshot
    Eigen::Vector3f cell_min = Eigen::Vector3f::Zero(), cell_max = Eigen::Vector3f::Zero();
    std::vector<Item> items;  // the snapshot of its valid points
    std::vector<BuildTask> tasks;
    std::vector<Handle> loc;         // id -> place in the replacement (its ids only)
    std::size_t replayed = 0;        // log entries applied to the replacement
    std::size_t logged_at_step = 0;  // log size at the last replay step
    std::vector<LogEntry> log;
    std::vector<std::int32_t> freed_ids;  // held back until the swap (see free_id())
    bool active() const { return old_root != kNone; }
  };
  bool defer_rebuild(std::int32_t idx, Growth growth);
  void start_rebuild(std::int32_t idx, Growth growth);
  void cancel_rebuild();
  void free_id(std::int32_t id);
  void advance_rebuild();
  void run_task(const BuildTask& task);
  void replay(std::size_t begin, std::size_t end);
  void finish_rebuild();
  void relocate_subtree(std::int32_t idx);
  bool below(std::int32_t idx, std::int32_t top) const;
  void log_insert(std::span<const Item> items);
  void invalidate_voxels();
  bool reindex_all();

  // Queries.
  struct KnnState {  // the search's sorted result list and its admission distance
    Eigen::Vector3f q;
    Neighbour* best;  // best[0, count), ascending distance, room for k
    std::size_t k;
    std::size_t count;
    float worst;  // m^2: the k-th distance when full, else the limit
  };
  void knn_search(std::int32_t root, float root_d2, const Eigen::Vector3f& root_offset,
                  KnnState& st) const;
  void knn_leaf(const Bucket& b, std::uint32_t live, KnnState& st) const;
  template <class Fn>
  void box_visit(std::int32_t idx, const AlignedBox& box, const Fn& fn) const;
  int depth_rec(std::int32_t idx) const;
  void check_rec(std::int32_t idx, std::string& err) const;

  struct Contender {
    std::uint32_t index;       // in the batch
    std::int32_t id;           // the voxel index's entry before the batch (kNone: no entry)
    VoxelTable::Entry* entry;  // that entry (nullptr: none), while the table moves none
  };
  /// Buffers of one update, kept between calls so a batch neither allocates nor
  /// faults in fresh pages; empty between calls (only their capacity stays).
  struct Scratch {
    std::vector<std::uint64_t> keys;    // the batch's packed voxel keys
    std::vector<double> dist2;          // m^2, each point's distance to its voxel centre
    std::vector<Contender> contenders;  // points that may win their voxel
    std::vector<Eigen::Vector3f> adds, in_voxel;
    std::vector<double> add_d2;
    std::vector<bool> add_from_batch;
    std::vector<Handle> replaced;
    std::vector<Item> batch;    // add_batch()
    std::vector<Item> rebuild;  // rebuild()
    /// Empties every buffer (the capacity stays), so a copy of the tree copies none.
    void clear() {
      keys.clear();
      dist2.clear();
      contenders.clear();
      adds.clear();
      in_voxel.clear();
      add_d2.clear();
      add_from_batch.clear();
      replaced.clear();
      batch.clear();
      rebuild.clear();
    }
  };

  IkdTreeParams params_;
  Scratch scratch_;
  std::vector<Node> nodes_;  // indexed like meta_
  std::vector<Meta> meta_;
  std::vector<std::int32_t> free_;  // unused node indices
  std::vector<Bucket> buckets_;
  std::vector<std::int32_t> free_buckets_;
  std::vector<std::int32_t> slot_id_;   // handle -> the id of the point in that slot
  std::vector<Handle> loc_;             // point id -> its place (stale for free ids)
  std::vector<std::int32_t> free_ids_;  // ids of points no longer stored
  PendingRebuild pending_;
  bool staging_ = false;    // new leaves belong to pending_'s replacement: no loc_ update
  bool replaying_ = false;  // finish_rebuild() replays the log: no new pending rebuild
  std::int32_t root_ = kNone;
  IkdTreeStats stats_;
  VoxelTable voxels_;
  bool voxels_valid_ = true;
};

}  // namespace limo
