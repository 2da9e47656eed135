#include "limo/mapper.hpp"

#include <stdexcept>

#include "limo/ikd_tree.hpp"
#include "limo/voxel_hash_map.hpp"

namespace limo {

/// The map's data structure behind the Mapper (params.backend): what the Mapper asks of it.
struct Mapper::Backend {
  virtual ~Backend() = default;
  virtual void insert(std::span<const Eigen::Vector3f> points) = 0;  ///< downsampled
  virtual void knn(const Eigen::Vector3f& q, int k, float max_distance,
                   std::vector<Neighbour>& out) const = 0;
  virtual void remove_outside(const AlignedBox& keep) = 0;
  virtual std::size_t size() const = 0;
  virtual std::vector<Eigen::Vector3f> points() const = 0;
};

namespace {

class IkdBackend final : public Mapper::Backend {
 public:
  explicit IkdBackend(const MapperParams& params) : tree_(tree_params(params)) {}
  void insert(std::span<const Eigen::Vector3f> points) override {
    tree_.insert(points, /*downsample=*/true);
  }
  void knn(const Eigen::Vector3f& q, int k, float max_distance,
           std::vector<Neighbour>& out) const override {
    tree_.knn(q, k, max_distance, out);
  }
  void remove_outside(const AlignedBox& keep) override { tree_.remove_outside(keep); }
  std::size_t size() const override { return tree_.size(); }
  std::vector<Eigen::Vector3f> points() const override { return tree_.points(); }

 private:
  static IkdTreeParams tree_params(const MapperParams& params) {
    IkdTreeParams p;
    p.downsample_voxel = params.voxel;
    p.downsample_keep = params.voxel_keep;
    return p;
  }
  IkdTree tree_;  // the incremental kd-tree (seed §5.2.4)
};

class VoxelHashBackend final : public Mapper::Backend {
 public:
  explicit VoxelHashBackend(const MapperParams& params)
      : map_(VoxelHashMapParams{params.voxel, params.hash_max_cells, params.hash_search_rings,
                                params.voxel_keep}) {}
  void insert(std::span<const Eigen::Vector3f> points) override { map_.insert(points); }
  void knn(const Eigen::Vector3f& q, int k, float max_distance,
           std::vector<Neighbour>& out) const override {
    map_.knn(q, k, max_distance, out);
  }
  void remove_outside(const AlignedBox& keep) override { map_.remove_outside(keep); }
  std::size_t size() const override { return map_.size(); }
  std::vector<Eigen::Vector3f> points() const override { return map_.points(); }

 private:
  VoxelHashMap map_;  // Faster-LIO's iVox idea
};

std::unique_ptr<Mapper::Backend> make_backend(const MapperParams& params) {
  switch (params.backend) {
    case MapBackend::kVoxelHash:
      if (!(params.voxel > 0.0))
        throw std::invalid_argument(
            "limo::Params: mapper.voxel must be > 0 with backend voxel_hash");
      if (params.hash_max_cells < 1)
        throw std::invalid_argument("limo::Params: mapper.hash_max_cells must be >= 1");
      if (params.hash_search_rings < 1 || params.hash_search_rings > VoxelHashMap::kMaxSearchRings)
        throw std::invalid_argument("limo::Params: mapper.hash_search_rings must be in [1, 4]");
      return std::make_unique<VoxelHashBackend>(params);
    case MapBackend::kIkdTree:
      break;
  }
  return std::make_unique<IkdBackend>(params);
}

}  // namespace

Mapper::Mapper(const MapperParams& params) : params_(params), map_(make_backend(params)) {}
Mapper::~Mapper() = default;
Mapper::Mapper(Mapper&&) noexcept = default;
Mapper& Mapper::operator=(Mapper&&) noexcept = default;

void Mapper::add(std::span<const Eigen::Vector3d> world_points,
                 const Eigen::Vector3d& car_position) {
  follow(car_position);
  std::vector<Eigen::Vector3f> keep;
  keep.reserve(world_points.size());
  for (const Eigen::Vector3d& p : world_points) {
    if ((p.array() >= box_.min.array()).all() && (p.array() <= box_.max.array()).all()) {
      keep.push_back(p.cast<float>());
    }
  }
  map_->insert(keep);
}

void Mapper::nearest(const Eigen::Vector3d& q, int k, double max_distance,
                     std::vector<Eigen::Vector3d>& out) const {
  thread_local std::vector<Neighbour> found;
  map_->knn(q.cast<float>(), k, float(max_distance), found);
  out.clear();
  for (const Neighbour& n : found) out.push_back(n.point.cast<double>());
}

std::size_t Mapper::size() const {
  return map_->size();
}
std::vector<Eigen::Vector3f> Mapper::points() const {
  return map_->points();
}

void Mapper::follow(const Eigen::Vector3d& car_position) {
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(params_.local_map_half_size);
  const bool near_side = ((car_position - box_.min).array() < params_.box_move_margin).any() ||
                         ((box_.max - car_position).array() < params_.box_move_margin).any();
  if (box_set_ && !near_side) return;
  box_ = Box{car_position - half, car_position + half};
  if (box_set_) map_->remove_outside({box_.min.cast<float>(), box_.max.cast<float>()});
  box_set_ = true;
}

}  // namespace limo
