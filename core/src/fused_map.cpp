#include "limo/fused_map.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "limo/voxel_key.hpp"

namespace limo {
namespace {

std::uint64_t mix(std::uint64_t k) {  // splitmix64's finaliser
  k ^= k >> 30;
  k *= 0xbf58476d1ce4e5b9ull;
  k ^= k >> 27;
  k *= 0x94d049bb133111ebull;
  return k ^ (k >> 31);
}

}  // namespace

FusedMap::FusedMap(const FusedMapParams& params) : params_(params) {
  if (!(params.voxel > 0) || !std::isfinite(params.voxel))
    throw std::invalid_argument("limo::Params: fused_map.voxel must be > 0");
  if (!(params.max_range > 0))
    throw std::invalid_argument("limo::Params: fused_map.max_range must be > 0");
  if (params.max_voxels < 1 || params.max_voxels > 100000000)
    throw std::invalid_argument("limo::Params: fused_map.max_voxels must be in [1, 1e8]");
}

void FusedMap::allocate() {
  // The whole table at once, at most 3/4 full at max_voxels: it never grows during a run (a
  // doubling would hold both tables at once, and a run's memory would step up mid-lap).
  std::size_t n = 1024;
  while (4 * params_.max_voxels > 3 * n) n *= 2;
  table_.assign(n, Cell{});
}

void FusedMap::add(const Eigen::Vector3d& p, float intensity) {
  if (!p.allFinite()) return;
  const VoxelIndex v = voxel_of(p, params_.voxel);
  std::uint64_t key = 0;
  if (!pack_voxel(v, key)) return;  // beyond the key's range (millions of voxels away)
  add_to(p, v, key, intensity);
}

void FusedMap::add(std::span<const Eigen::Vector3d> world, std::span<const float> intensity,
                   std::span<const char> use) {
  if (world.size() != intensity.size() || world.size() != use.size())
    throw std::invalid_argument("FusedMap::add: spans of different lengths");
  // Keys first, then the inserts with the slot of the point kAhead later fetched: the table is
  // tens of megabytes, and a slot's cache miss is what an insert waits for.
  constexpr std::size_t kAhead = 8;
  if (table_.empty()) allocate();
  thread_local std::vector<std::pair<std::uint64_t, std::size_t>> keyed;  // key, point index
  keyed.clear();
  for (std::size_t i = 0; i < world.size(); ++i) {
    if (!use[i] || !world[i].allFinite()) continue;
    std::uint64_t key = 0;
    if (pack_voxel(voxel_of(world[i], params_.voxel), key)) keyed.emplace_back(key, i);
  }
  for (std::size_t k = 0; k < keyed.size(); ++k) {
    if (k + kAhead < keyed.size())
      __builtin_prefetch(&table_[mix(keyed[k + kAhead].first) & (table_.size() - 1)]);
    const std::size_t i = keyed[k].second;
    add_to(world[i], unpack_voxel(keyed[k].first), keyed[k].first, intensity[i]);
  }
}

void FusedMap::add_to(const Eigen::Vector3d& p, const VoxelIndex& v, std::uint64_t key,
                      float intensity) {
  if (table_.empty()) allocate();
  const std::size_t mask = table_.size() - 1;
  std::size_t i = mix(key) & mask;
  while (table_[i].key != kEmpty && table_[i].key != key) i = (i + 1) & mask;
  if (table_[i].key == kEmpty) {
    if (size_ >= params_.max_voxels) {
      ++refused_;
      return;
    }
    table_[i].key = key;
    ++size_;
  }
  Cell& c = table_[i];
  const double e = params_.voxel;
  c.sx += float(p.x() - double(v[0]) * e);
  c.sy += float(p.y() - double(v[1]) * e);
  c.sz += float(p.z() - double(v[2]) * e);
  c.si += intensity;
  ++c.n;
  ++fused_;
}

std::vector<FusedMap::Point> FusedMap::points(std::uint32_t min_count) const {
  std::vector<Point> out;
  out.reserve(size_);
  const double e = params_.voxel;
  for (const Cell& c : table_) {
    if (c.key == kEmpty || c.n < min_count) continue;
    const VoxelIndex v = unpack_voxel(c.key);
    const double n = double(c.n);
    Point q;
    q.p = Eigen::Vector3f(float(double(v[0]) * e + double(c.sx) / n),
                          float(double(v[1]) * e + double(c.sy) / n),
                          float(double(v[2]) * e + double(c.sz) / n));
    q.intensity = float(double(c.si) / n);
    q.count = c.n;
    out.push_back(q);
  }
  return out;
}

}  // namespace limo
