// The map as a hash of small voxels, after the idea of Faster-LIO's iVox (Bai, Xu, Xu, Huang,
// Zhang, "Faster-LIO: Lightweight Tightly Coupled Lidar-Inertial Odometry Using Parallel Sparse
// Incremental Voxels", RA-L 2022, §III): the points live in small cells found by hashing their
// integer index, a k-NN looks only at the query's cell and the cells around it, and the least
// recently used cells are dropped so the count stays bounded. Our own code; the choices:
//
//  * Grid. The map's downsampling voxel v (one point per voxel, the one nearest the voxel's
//    centre or the first it received, params.keep, as the ikd-tree backend keeps it) and cells of
//    kCellVoxels^3 = 2 x 2 x 2 voxels, edge e = 2 v (0.3 m for the 0.15 m default), aligned with
//    the voxel grid (a voxel lies in exactly one cell; the cell index is the voxel index shifted
//    right by one bit). A cell thus holds at most 8 points, in fixed arrays (one voxel per slot):
//    no allocation per cell, and a k-NN scans a cell's coordinates in one vectorised pass (128
//    bytes a cell, two cache lines).
//  * Neighbour set: the query's cell and all 26 cells around it (iVox's NEARBY26), a 3 x 3 x 3
//    block. First the 2 x 2 x 2 cells nearest the query (its own and the nearer neighbour on
//    each axis, their look-ups and cells loaded ahead together): they hold the ball of radius
//    e / 2 around it, so the other 19 are visited only while the k-th distance (or
//    max_distance, before k are found) reaches beyond the nearest of their faces; any cell
//    whose box is farther than that distance is skipped without a look-up. The 6- and
//    18-neighbour sets are cheaper but have no exactness radius at all: a query at a cell's
//    corner touches the edge and corner cells they leave out. With 26 the block holds the
//    whole ball of radius e around the query (its cell's faces are at least 0 and the block's
//    faces at least e away), so:
//        Exactness bound: if the true k-th nearest map point lies within e of the query, the
//        result is exactly the k nearest (nearest first). Beyond that it is the k nearest of
//        the 3 x 3 x 3 block: a point up to 2 e away can be missed while a farther one of the
//        block is returned, and fewer than k points come back when the block holds fewer.
//    search_rings = r > 1 (default 3: the pipeline needed it, docs/core-parameters.md) widens
//    the block to (2r + 1)^3 cells, searched shell by shell while the k-th distance reaches the
//    next shell: exact when the k-th neighbour is within r e (the
//    Localizer's 20-neighbour fallback for ground rings a metre apart needs r of 3-4 to reach
//    the next ring; dense queries still stop after the near cells).
//    On a surface scanned at the map's voxel (the kind of scene the LiDAR sees, ~1 point per
//    v^2) the ball of radius e = 2 v holds ~pi * 4 = 12 points, so a 5-NN is exact where the map
//    is dense; where the map is sparse (far from the car's path) it is approximate, unlike the
//    ikd-tree, which is exact to max_distance.
//  * Recency: every insert touches the cells its points fall in (a doubly linked list, most
//    recent first; a cell moves to the front at its first point of a batch, so within one
//    batch the order is that of the first points); after a batch the least recently used cells are
//    dropped until at most max_cells remain. k-NN queries do not count as use: they are const, so
//    several threads may query at once (as Faster-LIO's do).
//  * The hash: open addressing with linear probing over packed voxel keys (voxel_key.hpp),
//    16-byte entries, at most half full, backward-shift deletion. Points whose cell index lies
//    outside the packed key range (+-2^20 cells, +-315 km at 0.3 m) are skipped and counted.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "limo/ikd_tree.hpp"  // AlignedBox, Neighbour: the map backends' shared types
#include "limo/voxel_key.hpp"

namespace limo {

struct VoxelHashMapParams {
  double voxel = 0.15;              ///< m, downsampling voxel: one point per voxel (> 0)
  std::size_t max_cells = 1000000;  ///< cells (2 x 2 x 2 voxels) kept at most, LRU dropped (>= 1)
  /// Shells of cells searched around the query's cell ([1, kMaxSearchRings]): 1 = the 27 cells
  /// of iVox's NEARBY26; r = the (2r + 1)^3 block, exact when the k-th neighbour is within r e
  int search_rings = 3;
  VoxelKeep keep = VoxelKeep::kNearestCentre;  ///< which point a voxel keeps (voxel_key.hpp)
};

/// Counters for diagnostics and tests (cumulative since construction).
struct VoxelHashMapStats {
  std::size_t rejected = 0;        ///< points skipped: non-finite or beyond the key range
  std::size_t evicted_cells = 0;   ///< cells dropped as least recently used
  std::size_t evicted_points = 0;  ///< points in them
  std::size_t trimmed_points = 0;  ///< points dropped by remove_outside()
};

/// A hash of small voxel cells with one point per map voxel (see the file comment).
///
/// Bad input: a non-positive voxel or zero max_cells throws std::invalid_argument at
/// construction; a non-finite query, k <= 0 or a negative max distance throws too.
class VoxelHashMap {
 public:
  static constexpr int kCellVoxels = 2;  ///< cell edge in map voxels
  static constexpr int kCellPoints = kCellVoxels * kCellVoxels * kCellVoxels;  ///< slots a cell
  static constexpr int kMaxSearchRings = 4;  ///< VoxelHashMapParams::search_rings at most

  explicit VoxelHashMap(const VoxelHashMapParams& params = {});

  /// Adds points, one per voxel: a point replaces its voxel's kept point only if strictly
  /// nearer the voxel's centre (so the first of equals stays), or with params.keep = kFirst
  /// never (a point goes only into an empty voxel). Touches every cell a point
  /// falls in, then drops least recently used cells beyond max_cells. Returns the points
  /// added or replaced.
  std::size_t insert(std::span<const Eigen::Vector3f> points);

  /// The (up to) k nearest points within max_distance (m) of q among the 3 x 3 x 3 cells
  /// around q, ascending distance (exact under the bound of the file comment).
  void knn(const Eigen::Vector3f& q, int k, float max_distance, std::vector<Neighbour>& out) const;

  /// Deletes every point outside `keep` (the local map), and cells left empty. Returns #deleted.
  std::size_t remove_outside(const AlignedBox& keep);

  std::size_t size() const { return points_; }  ///< points
  std::size_t cell_count() const { return table_.size(); }
  std::vector<Eigen::Vector3f> points() const;  ///< all points, most recently used cell first
  /// The cells' indices (voxel index >> 1 per axis), least recently used first.
  std::vector<VoxelIndex> cells_by_recency() const;
  double cell_edge() const { return cell_edge_; }  ///< m, e = kCellVoxels * voxel
  const VoxelHashMapParams& params() const { return params_; }
  const VoxelHashMapStats& stats() const { return stats_; }

 private:
  static constexpr std::int32_t kNone = -1;

  /// A cell's points, coordinates in separate arrays; slot s < count holds the point of the
  /// cell's voxel number voxel[s] (bit a: the voxel's index on axis a is odd).
  struct alignas(64) Cell {
    std::array<float, kCellPoints> x{}, y{}, z{};
    std::array<std::uint8_t, kCellPoints> voxel{};
    std::uint64_t key = 0;      // packed cell index
    std::int32_t prev = kNone;  // more recently used neighbour in the recency list
    std::int32_t next = kNone;  // less recently used neighbour
    std::uint32_t count = 0;    // slots in use (0: the cell is free)
    std::uint32_t batch = 0;    // the insert that last used it
    Eigen::Vector3f point(std::uint32_t s) const { return {x[s], y[s], z[s]}; }
  };

  /// Open-addressing hash map, packed cell key -> cell number.
  class Table {
   public:
    static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);  // never a packed key
    std::int32_t find(std::uint64_t key) const;
    void prefetch(std::uint64_t key) const;  ///< loads the key's first slot (a hint only)
    void insert(std::uint64_t key, std::int32_t value);  ///< key must be absent
    void erase(std::uint64_t key);
    std::size_t size() const { return count_; }

   private:
    struct Entry {
      std::uint64_t key = kEmpty;
      std::int32_t value = kNone;
    };
    std::size_t slot_of(std::uint64_t key) const;
    void grow();
    std::vector<Entry> entries_;  // size a power of two (or 0)
    std::size_t count_ = 0;
  };

  std::int32_t new_cell(std::uint64_t key);
  void free_cell(std::int32_t c);
  void unlink(std::int32_t c);
  void push_front(std::int32_t c);
  void touch(std::int32_t c);

  VoxelHashMapParams params_;
  double cell_edge_;
  std::vector<Cell> cells_;
  std::vector<std::int32_t> free_;  // free cell numbers
  Table table_;
  std::int32_t head_ = kNone;  // most recently used cell
  std::int32_t tail_ = kNone;  // least recently used cell
  std::size_t points_ = 0;
  std::uint32_t batch_ = 0;  // inserts so far (wraps; only equality is used)
  VoxelHashMapStats stats_;
  std::vector<std::uint64_t> keys_;  // insert()'s buffers, kept for their capacity
  std::vector<VoxelIndex> voxels_;
};

}  // namespace limo
