// Private stand-in for the incremental kd-tree, with the same shape of interface
// (insert with voxel downsampling, remove_outside, knn, size, points), so that the
// Mapper can switch to limo::IkdTree by changing mapper.cpp only.
// Layout: points live in 1 m buckets (searched ring by ring for exact kNN); a voxel
// index keeps one point per downsampling voxel, the one nearest the voxel centre.
#pragma once

#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace limo::detail {

class VoxelGridMap {
 public:
  struct Neighbor {
    Eigen::Vector3f point;
    float squared_distance;
  };
  struct Box {
    Eigen::Vector3f min, max;
  };

  explicit VoxelGridMap(float downsample_voxel, float bucket_size = 1.0f);

  void insert(std::span<const Eigen::Vector3f> points, bool downsample = true);
  void remove_outside(const Box& keep);
  /// The k nearest points within max_distance, sorted by distance (exact).
  void knn(const Eigen::Vector3f& q, int k, float max_distance, std::vector<Neighbor>& out) const;
  std::size_t size() const { return size_; }
  std::vector<Eigen::Vector3f> points() const;

 private:
  using Key = std::uint64_t;
  static Key key_of(const Eigen::Vector3i& c);
  Eigen::Vector3i cell_of(const Eigen::Vector3f& p, float size) const;
  void insert_one(const Eigen::Vector3f& p, bool downsample);

  float voxel_;
  float bucket_;
  std::size_t size_ = 0;
  std::unordered_map<Key, std::vector<Eigen::Vector3f>> buckets_;
  std::unordered_map<Key, Eigen::Vector3f> voxels_;  // downsampling voxel -> its point
};

}  // namespace limo::detail
