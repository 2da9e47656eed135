// Mapper (seed §5.2.4): owns the map and registers world points onto it. The map is a
// local box that follows the car, so memory stays bounded on long runs. Its data structure
// is MapperParams::backend: the incremental kd-tree (ikd_tree.hpp) or the voxel hash
// (voxel_hash_map.hpp), behind the same calls.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "limo/params.hpp"

namespace limo {

class Mapper {
 public:
  /// The axis-aligned box of the world that the map keeps.
  struct Box {
    Eigen::Vector3d min = Eigen::Vector3d::Zero();  ///< m, world frame
    Eigen::Vector3d max = Eigen::Vector3d::Zero();  ///< m, world frame
  };

  explicit Mapper(const MapperParams& params = {});
  ~Mapper();
  Mapper(Mapper&&) noexcept;
  Mapper& operator=(Mapper&&) noexcept;

  /// Inserts world points (downsampled to one per voxel, params.voxel_keep says which),
  /// then moves the local box if the car at `car_position` came near its side, dropping
  /// what fell outside.
  void add(std::span<const Eigen::Vector3d> world_points, const Eigen::Vector3d& car_position);

  /// The k nearest map points to q within max_distance, nearest first.
  void nearest(const Eigen::Vector3d& q, int k, double max_distance,
               std::vector<Eigen::Vector3d>& out) const;

  /// The map's data structure (mapper.cpp has the two).
  struct Backend;

  bool empty() const { return size() == 0; }
  std::size_t size() const;
  std::vector<Eigen::Vector3f> points() const;
  const Box& local_box() const { return box_; }

 private:
  void follow(const Eigen::Vector3d& car_position);

  MapperParams params_;
  std::unique_ptr<Backend> map_;  // params_.backend's data structure
  Box box_;
  bool box_set_ = false;
};

}  // namespace limo
