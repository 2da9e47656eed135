// The map: an incremental kd-tree after the ideas of the ikd-Tree paper
// (Cai, Xu, Zhang, "ikd-Tree: An Incremental K-D Tree for Robotic Applications", 2021):
// point-wise insertion with on-tree voxel downsampling, lazy deletion labels
// (pushed down / pulled up along the visited path), and partial rebuilding of any
// subtree that breaks the balance criterion (paper eq. 1, alpha_bal) or the delete
// criterion (paper eq. 2, alpha_del).
//
// Design choice (measured, see bench/core/bench_ikd_tree.cpp): the paper rebuilds
// subtrees of >= 1500 points in a second thread. Here every rebuild runs
// synchronously in the calling thread: the pipeline is single-threaded and
// lockstep-deterministic, the machine has few cores, and a synchronous tree needs no
// operation log, no locks and has no data races by construction; the cost is the
// occasional large rebuild inside one update (reported by the benchmark as the
// per-update p99/max and IkdTreeStats::large_rebuild_seconds).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace limo {

struct IkdTreeParams {
  double downsample_voxel = 0.2;      ///< m, edge of the on-tree downsampling voxel (<=0: off)
  double alpha_balance = 0.6;         ///< -, balance criterion: a child may hold at most this
                                      ///< fraction of its parent's subtree (paper eq. 1)
  double alpha_delete = 0.5;          ///< -, delete criterion: at most this fraction of a
                                      ///< subtree may be lazily deleted (paper eq. 2)
  std::size_t min_rebuild_size = 16;  ///< nodes, subtrees smaller than this are never rebuilt
  std::size_t background_rebuild_size = 1500;  ///< nodes, the paper's threshold for a rebuild in
                                               ///< a second thread; this tree rebuilds
                                               ///< synchronously (see the header comment) and
                                               ///< only times such rebuilds separately
};

/// Axis-aligned box, closed on both ends: a point p is inside iff min <= p <= max.
struct AlignedBox {
  Eigen::Vector3f min;  ///< m, lower corner
  Eigen::Vector3f max;  ///< m, upper corner
};

/// One kNN result.
struct Neighbor {
  Eigen::Vector3f point;   ///< m, the map point
  float squared_distance;  ///< m^2, to the query
};

/// Counters for the caller's diagnostics (cumulative since construction or build()).
struct IkdTreeStats {
  std::size_t rejected_nonfinite = 0;  ///< points skipped by build/insert for NaN/inf coordinates
  std::size_t rebuilds = 0;            ///< partial (or full) rebuilds performed
  std::size_t rebuilt_nodes = 0;       ///< nodes visited by those rebuilds
  std::size_t largest_rebuild = 0;     ///< nodes, largest single rebuilt subtree
  double rebuild_seconds = 0.0;        ///< s (wall), spent in rebuilds (diagnostic only)
  double large_rebuild_seconds = 0.0;  ///< s (wall), of that in subtrees of at least
                                       ///< background_rebuild_size nodes: what the paper's
                                       ///< second thread would take off the caller
};

/// Incremental kd-tree over 3-D points (one point per node, as in the paper).
///
/// Bad input: points with NaN/inf coordinates given to build()/insert() are skipped
/// and counted in stats().rejected_nonfinite; a non-finite query point, box or
/// radius, k <= 0, or a negative max distance/radius throws std::invalid_argument.
/// Equal points (with downsampling off) are kept as separate points.
class IkdTree {
 public:
  explicit IkdTree(IkdTreeParams params = {});

  /// Replaces the contents by `points` (no downsampling), as one balanced tree.
  void build(std::span<const Eigen::Vector3f> points);

  /// Adds points; with `downsample` and a positive voxel each occupied voxel keeps
  /// one point, the one nearest its centre (a new point replaces the kept one only if
  /// strictly nearer). Returns the number of points added to the tree. The points go
  /// in one by one in Z-order; a batch of at least half the tree's size is instead
  /// merged by one full rebuild. Either way the contents are the same.
  std::size_t insert(std::span<const Eigen::Vector3f> points, bool downsample = true);

  /// Deletes every valid point exactly equal to one of `points`. Returns #deleted.
  std::size_t remove_points(std::span<const Eigen::Vector3f> points);
  /// Deletes every valid point inside `box`. Returns #deleted.
  std::size_t remove_box(const AlignedBox& box);
  /// Deletes every valid point outside `keep` (the local map). Returns #deleted.
  std::size_t remove_outside(const AlignedBox& keep);

  /// The (up to) k nearest points within `max_distance` (m) of q, ascending distance.
  void knn(const Eigen::Vector3f& q, int k, float max_distance, std::vector<Neighbor>& out) const;
  /// All points within `radius` (m) of q (distance <= radius), in no particular order.
  void radius_search(const Eigen::Vector3f& q, float radius,
                     std::vector<Eigen::Vector3f>& out) const;
  /// All points inside `box`, in no particular order.
  void box_search(const AlignedBox& box, std::vector<Eigen::Vector3f>& out) const;

  std::size_t size() const;                     ///< valid (non-deleted) points
  int depth() const;                            ///< longest root-to-leaf path in nodes (0: empty)
  std::vector<Eigen::Vector3f> points() const;  ///< all valid points, in tree order
  std::size_t node_count() const;               ///< nodes in the tree, lazily deleted ones included
  const IkdTreeStats& stats() const { return stats_; }
  const IkdTreeParams& params() const { return params_; }

 private:
  static constexpr std::int32_t kNone = -1;

  // A node is split in two parallel arrays: what kNN reads (32 bytes, two nodes per
  // cache line) and what the updates and range queries need besides.
  struct alignas(32) Node {
    Eigen::Vector3f point;
    std::int32_t left = kNone;
    std::int32_t right = kNone;
    std::uint8_t axis = 0;      // split axis; left subtree <= point[axis] <= right subtree
    bool deleted = false;       // this node's point is deleted
    bool tree_deleted = false;  // lazy label: the whole subtree is deleted
    bool touched = false;       // visited by the current update; checked by rebalance()
  };
  struct Meta {
    Eigen::Vector3f box_min;    // bounding box of the subtree's valid points
    Eigen::Vector3f box_max;    // (empty: min = +inf, max = -inf)
    std::uint32_t size = 1;     // nodes in the subtree, deleted ones included
    std::uint32_t invalid = 0;  // deleted nodes in the subtree
  };

  // Region test used by the erase traversal.
  enum class Overlap { kNone, kAll, kSome };

  // Tree construction and maintenance.
  std::int32_t new_node(const Eigen::Vector3f& p);
  std::int32_t build_rec(std::vector<Eigen::Vector3f>& pts, std::size_t lo, std::size_t hi);
  void collect_valid(std::int32_t idx, std::vector<Eigen::Vector3f>& out) const;
  void free_subtree(std::int32_t idx);
  std::int32_t rebuild(std::int32_t idx, const Eigen::Vector3f* extra);
  std::int32_t rebalance(std::int32_t idx, bool& changed);
  bool needs_rebuild(std::int32_t idx) const;
  void push_down(std::int32_t idx);
  void pull_up(std::int32_t idx);
  void mark_subtree_deleted(std::int32_t idx);

  // Updates.
  void add_batch(std::vector<Eigen::Vector3f>& batch);
  std::int32_t insert_rec(std::int32_t idx, const Eigen::Vector3f& p);
  template <class Classify, class Match>
  std::size_t erase(const Classify& classify, const Match& match);
  template <class Classify, class Match>
  std::size_t erase_rec(std::int32_t idx, const Classify& classify, const Match& match);
  std::size_t insert_downsampled(std::span<const Eigen::Vector3f> points);

  // Queries.
  void knn_rec(std::int32_t idx, const Eigen::Vector3f& q, std::size_t k, float& worst,
               float cell_d2, Eigen::Vector3f& offset, std::vector<Neighbor>& out) const;
  template <class Fn>
  void box_visit(std::int32_t idx, const AlignedBox& box, const Fn& fn) const;
  int depth_rec(std::int32_t idx) const;

  IkdTreeParams params_;
  std::vector<Node> nodes_;  // indexed like meta_
  std::vector<Meta> meta_;
  std::vector<std::int32_t> free_;
  std::int32_t root_ = kNone;
  IkdTreeStats stats_;
};

}  // namespace limo
