#include "voxel_grid_map.hpp"

#include <algorithm>
#include <cmath>

namespace limo::detail {

VoxelGridMap::VoxelGridMap(float downsample_voxel, float bucket_size)
    : voxel_(downsample_voxel), bucket_(bucket_size) {}

VoxelGridMap::Key VoxelGridMap::key_of(const Eigen::Vector3i& c) {
  // 21 bits per axis: +-1e6 cells.
  const auto u = [](int v) { return std::uint64_t(std::uint32_t(v + (1 << 20)) & 0x1FFFFF); };
  return (u(c.x()) << 42) | (u(c.y()) << 21) | u(c.z());
}

Eigen::Vector3i VoxelGridMap::cell_of(const Eigen::Vector3f& p, float size) const {
  return Eigen::Vector3i(int(std::floor(p.x() / size)), int(std::floor(p.y() / size)),
                         int(std::floor(p.z() / size)));
}

void VoxelGridMap::insert(std::span<const Eigen::Vector3f> points, bool downsample) {
  for (const Eigen::Vector3f& p : points) {
    if (p.allFinite()) insert_one(p, downsample && voxel_ > 0.f);
  }
}

void VoxelGridMap::insert_one(const Eigen::Vector3f& p, bool downsample) {
  if (downsample) {
    const Eigen::Vector3i v = cell_of(p, voxel_);
    const Eigen::Vector3f centre = (v.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * voxel_;
    auto [it, inserted] = voxels_.try_emplace(key_of(v), p);
    if (!inserted) {
      if ((p - centre).squaredNorm() >= (it->second - centre).squaredNorm()) return;
      // Replace the stored point by the one nearer the voxel centre.
      std::vector<Eigen::Vector3f>& old_bucket = buckets_[key_of(cell_of(it->second, bucket_))];
      auto pos = std::find(old_bucket.begin(), old_bucket.end(), it->second);
      if (pos != old_bucket.end()) {
        *pos = old_bucket.back();
        old_bucket.pop_back();
        --size_;
      }
      it->second = p;
    }
  }
  buckets_[key_of(cell_of(p, bucket_))].push_back(p);
  ++size_;
}

void VoxelGridMap::remove_outside(const Box& keep) {
  const auto inside = [&](const Eigen::Vector3f& p) {
    return (p.array() >= keep.min.array()).all() && (p.array() <= keep.max.array()).all();
  };
  for (auto it = buckets_.begin(); it != buckets_.end();) {
    std::vector<Eigen::Vector3f>& pts = it->second;
    for (std::size_t i = 0; i < pts.size();) {
      if (inside(pts[i])) {
        ++i;
        continue;
      }
      voxels_.erase(key_of(cell_of(pts[i], voxel_)));
      pts[i] = pts.back();
      pts.pop_back();
      --size_;
    }
    it = pts.empty() ? buckets_.erase(it) : std::next(it);
  }
}

void VoxelGridMap::knn(const Eigen::Vector3f& q, int k, float max_distance,
                       std::vector<Neighbor>& out) const {
  out.clear();
  if (k <= 0 || size_ == 0) return;
  const float max_d2 = max_distance * max_distance;
  const Eigen::Vector3i c = cell_of(q, bucket_);
  // Distance from q to the faces of its own bucket: ring r covers at least r * bucket + margin.
  const Eigen::Vector3f lo = c.cast<float>() * bucket_;
  const float margin =
      std::min({q.x() - lo.x(), q.y() - lo.y(), q.z() - lo.z(), lo.x() + bucket_ - q.x(),
                lo.y() + bucket_ - q.y(), lo.z() + bucket_ - q.z()});
  const int max_ring = int(std::ceil(max_distance / bucket_));
  for (int r = 0; r <= max_ring; ++r) {
    for (int dx = -r; dx <= r; ++dx)
      for (int dy = -r; dy <= r; ++dy)
        for (int dz = -r; dz <= r; ++dz) {
          if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;  // shell only
          auto it = buckets_.find(key_of(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == buckets_.end()) continue;
          for (const Eigen::Vector3f& p : it->second) {
            const float d2 = (p - q).squaredNorm();
            if (d2 > max_d2) continue;
            if (int(out.size()) == k && d2 >= out.back().squared_distance) continue;
            Neighbor n{p, d2};
            auto pos = std::upper_bound(out.begin(), out.end(), n,
                                        [](const Neighbor& a, const Neighbor& b) {
                                          return a.squared_distance < b.squared_distance;
                                        });
            out.insert(pos, n);
            if (int(out.size()) > k) out.pop_back();
          }
        }
    // Everything within r * bucket + margin has been seen: stop once the k-th is inside.
    const float covered = float(r) * bucket_ + margin;
    if (int(out.size()) == k && out.back().squared_distance <= covered * covered) return;
    if (covered >= max_distance) return;
  }
}

std::vector<Eigen::Vector3f> VoxelGridMap::points() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(size_);
  for (const auto& [key, pts] : buckets_) out.insert(out.end(), pts.begin(), pts.end());
  return out;
}

}  // namespace limo::detail
