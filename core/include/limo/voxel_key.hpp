// Voxel keys: which voxel of a regular grid a point lies in, and that voxel's integer
// index packed into one 64-bit key. One definition for both downsamplings: the
// pipeline's (Odometry::downsample, first point per voxel of a slice) and the map's
// (IkdTree's voxel index and the VoxelHashMap: per voxel the first point or the one nearest
// its centre, VoxelKeep below), so both grid space the same way.
//
// The grid is aligned at integer multiples of the voxel edge v: voxel index i on an
// axis holds the coordinates x with floor(x / v) == i, the quotient taken in double.
// A packed key holds kVoxelKeyBits bits per axis, axis a (x, y, z) in bits
// [a * kVoxelKeyBits, (a + 1) * kVoxelKeyBits), each index offset by kVoxelKeyHalf, so
// indices in [-kVoxelKeyHalf, kVoxelKeyHalf) fit; bit 63 stays clear, so ~0 is never a
// key (hash tables use it as their empty mark).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

namespace limo {

/// Which point a map voxel keeps of the points that fall in it (both map backends).
///
/// kNearestCentre is the ikd-Tree paper's rule (§III-B; Faster-LIO's iVox keeps it too): a
/// point replaces the kept one when it is nearer the voxel's centre. Among many noisy samples
/// of a surface that is a selection by position: the winner is the sample nearest the centre,
/// so a surface lying off the voxels' centre plane is pulled towards it, and one lying on a
/// voxel face is split into two layers that lean away from it. The map then depends on where
/// the grid happens to fall (docs/core-parameters.md, `mapper.voxel_keep`).
/// kFirst keeps the first point a voxel receives and adds a point only to an empty voxel
/// (KISS-ICP's rule, with one point a voxel): the kept point is an unselected sample.
enum class VoxelKeep {
  kNearestCentre,  ///< replace when strictly nearer the voxel's centre (first of equals stays)
  kFirst,          ///< keep the first point; later ones in an occupied voxel are dropped
};

/// A voxel's integer index per axis.
using VoxelIndex = std::array<std::int64_t, 3>;

inline constexpr int kVoxelKeyBits = 21;  ///< bits per axis in a packed key
/// Offset of each index in its field: indices in [-kVoxelKeyHalf, kVoxelKeyHalf) fit.
inline constexpr std::int64_t kVoxelKeyHalf = std::int64_t(1) << (kVoxelKeyBits - 1);
/// One axis' field of a packed key.
inline constexpr std::uint64_t kVoxelKeyMask = (std::uint64_t(1) << kVoxelKeyBits) - 1;

/// floor(t) as an integer; the same as std::floor, without its library call (the
/// build targets baseline x86-64, which has no rounding instruction for it).
inline std::int64_t floor_index(double t) {
  if (!(std::abs(t) < 0x1p62)) return static_cast<std::int64_t>(std::floor(t));
  const auto i = static_cast<std::int64_t>(t);  // truncated towards zero, exact here
  return i - std::int64_t(double(i) > t);
}

/// The voxel index of coordinate x (m) on one axis, for the voxel edge `voxel` (m).
inline std::int64_t voxel_coordinate(double x, double voxel) {
  return floor_index(x / voxel);
}

/// The voxel index of p (each float coordinate converted to double first).
inline VoxelIndex voxel_of(const Eigen::Vector3f& p, double voxel) {
  return {voxel_coordinate(double(p.x()), voxel), voxel_coordinate(double(p.y()), voxel),
          voxel_coordinate(double(p.z()), voxel)};
}

/// The voxel index of p.
inline VoxelIndex voxel_of(const Eigen::Vector3d& p, double voxel) {
  return {voxel_coordinate(p.x(), voxel), voxel_coordinate(p.y(), voxel),
          voxel_coordinate(p.z(), voxel)};
}

/// Squared distance (m^2) of p to the centre of voxel k, in double.
inline double squared_distance_to_centre(const Eigen::Vector3f& p, const VoxelIndex& k,
                                         double voxel) {
  double sum = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = double(p[a]) - (double(k[a]) + 0.5) * voxel;
    sum += d * d;
  }
  return sum;
}

/// A map downsampling's rank of p in its voxel k (the lower stays; strictly lower replaces):
/// the squared distance to the centre (VoxelKeep::kNearestCentre), or 0 for every point
/// (VoxelKeep::kFirst: no later point is ever strictly lower, so the first stays).
inline double keep_rank(const Eigen::Vector3f& p, const VoxelIndex& k, double voxel,
                        VoxelKeep rule) {
  return rule == VoxelKeep::kFirst ? 0.0 : squared_distance_to_centre(p, k, voxel);
}

/// Packs k into `key`; false (key unspecified) if an index lies outside
/// [-kVoxelKeyHalf, kVoxelKeyHalf), where keys would no longer be unique.
inline bool pack_voxel(const VoxelIndex& k, std::uint64_t& key) {
  key = 0;
  for (int a = 0; a < 3; ++a) {
    if (k[a] < -kVoxelKeyHalf || k[a] >= kVoxelKeyHalf) return false;
    key |= std::uint64_t(k[a] + kVoxelKeyHalf) << (kVoxelKeyBits * a);
  }
  return true;
}

/// Packs k with each index taken modulo 2^kVoxelKeyBits: the same key as pack_voxel()
/// inside its range; beyond it, voxels 2^kVoxelKeyBits apart on an axis share a key.
inline std::uint64_t pack_voxel_wrapped(const VoxelIndex& k) {
  std::uint64_t key = 0;
  for (int a = 0; a < 3; ++a)
    key |= ((std::uint64_t(k[a]) + std::uint64_t(kVoxelKeyHalf)) & kVoxelKeyMask)
           << (kVoxelKeyBits * a);
  return key;
}

/// The index packed in `key` (the inverse of pack_voxel()).
inline VoxelIndex unpack_voxel(std::uint64_t key) {
  VoxelIndex k;
  for (int a = 0; a < 3; ++a)
    k[a] = std::int64_t((key >> (kVoxelKeyBits * a)) & kVoxelKeyMask) - kVoxelKeyHalf;
  return k;
}

}  // namespace limo
