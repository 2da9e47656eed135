// FusedMap: the map as a product (issue #21). The localisation map keeps one point per 15 cm
// voxel (the one nearest the voxel's centre), so each of its points carries the sensor's full
// range noise. The fused map keeps, per small voxel, the running mean of every point that fell
// in it (position and intensity) and how many did: on a surface the mean's scatter off the
// surface falls as 1/sqrt(count), and the intensity mean is what the cone colours are read from
// (cone_map.hpp). It is fed by Odometry with the same re-deskewed points the Mapper gets
// (rotations mapped offline, seed §5.1.2), and is never searched: it costs one hash insert
// per point and nothing in the Localizer.
//
// Memory: a fixed budget. At the first point the table is allocated whole for
// params.max_voxels voxels (32 bytes a slot, at most 3/4 full: 64 MB for the default 1.5 M);
// it never grows, so a long run's memory stays flat. Points that would open a voxel beyond
// max_voxels are counted in refused() instead: on laps of one track the first laps fill the
// table with the track's surfaces and later ones mostly refine them (what is refused then is
// the noise's tails and the ground at the edge of max_range).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "limo/params.hpp"
#include "limo/types.hpp"
#include "limo/voxel_key.hpp"

namespace limo {

class FusedMap {
 public:
  /// One voxel's fused point.
  struct Point {
    Eigen::Vector3f p = Eigen::Vector3f::Zero();  ///< m, mean of the voxel's points
    float intensity = 0.f;                        ///< mean of their intensities
    std::uint32_t count = 0;                      ///< points fused
  };

  explicit FusedMap(const FusedMapParams& params = {});

  /// Fuses one world point (m) with its intensity (no range gate: the sensor is not known).
  /// Non-finite points are ignored.
  void add(const Eigen::Vector3d& p, float intensity);
  /// Fuses world[i], the world position of the sensor's points[i] (the spans of equal length),
  /// with its intensity, for the points within params().max_range of the sensor: as add() one by
  /// one, with the table slots fetched a few points ahead.
  void add(std::span<const limo::Point> points, std::span<const Eigen::Vector3d> world);

  /// Every voxel with at least min_count points, in no particular order.
  std::vector<Point> points(std::uint32_t min_count = 1) const;

  std::size_t size() const { return size_; }          ///< voxels held
  std::uint64_t fused() const { return fused_; }      ///< points fused since construction
  std::uint64_t refused() const { return refused_; }  ///< points left out: the table was full
  const FusedMapParams& params() const { return params_; }

 private:
  struct Cell {
    std::uint64_t key = kEmpty;
    float sx = 0.f, sy = 0.f, sz = 0.f;  // sums of the offsets from the voxel's lower corner
    float si = 0.f;                      // sum of the intensities
    std::uint32_t n = 0;
  };
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);

  void allocate();
  static constexpr std::size_t kNoSlot = ~std::size_t(0);
  /// The slot of `key` (probing from its home slot), opened if new; kNoSlot when full.
  std::size_t find_or_open(std::uint64_t key, std::size_t home);
  /// A point ready for its cell: its voxel's key, its offset from the voxel's lower corner.
  struct Keyed {
    std::uint64_t key;
    std::size_t home;  // the key's first slot
    float dx, dy, dz, intensity;
  };
  /// The key, home slot and offset of world point p (finite); false beyond the key's range.
  bool keyed(const Eigen::Vector3d& p, float intensity, Keyed& out) const;
  /// Adds the keyed point to cell c.
  void accumulate(Cell& c, const Keyed& q);

  FusedMapParams params_;
  std::vector<Cell> table_;  // open addressing, linear probing, size a power of two
  std::size_t size_ = 0;
  std::uint64_t fused_ = 0, refused_ = 0;
};

}  // namespace limo
