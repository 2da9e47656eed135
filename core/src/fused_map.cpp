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

bool FusedMap::keyed(const Eigen::Vector3d& p, float intensity, Keyed& out) const {
  const VoxelIndex v = voxel_of(p, params_.voxel);
  if (!pack_voxel(v, out.key)) return false;  // beyond the key's range
  out.home = std::size_t(mix(out.key)) & (table_.size() - 1);
  const double e = params_.voxel;
  out.dx = float(p.x() - double(v[0]) * e);
  out.dy = float(p.y() - double(v[1]) * e);
  out.dz = float(p.z() - double(v[2]) * e);
  out.intensity = intensity;
  return true;
}

void FusedMap::add(const Eigen::Vector3d& p, float intensity) {
  if (!p.allFinite()) return;
  if (table_.empty()) allocate();
  Keyed q;
  if (!keyed(p, intensity, q)) return;
  const std::size_t slot = find_or_open(q.key, q.home);
  if (slot != kNoSlot) accumulate(table_[slot], q);
}

void FusedMap::add(std::span<const limo::Point> points, std::span<const Eigen::Vector3d> world) {
  if (points.size() != world.size())
    throw std::invalid_argument("FusedMap::add: points and world positions differ in number");
  if (table_.empty()) allocate();
  // Keys and home slots first, then the inserts with the slot of the point kAhead later
  // fetched: the table is tens of megabytes, and a slot's cache miss is what an insert waits
  // for. Consecutive points of a scan often share a voxel: they reuse its slot.
  constexpr std::size_t kAhead = 16;
  const double r2 = params_.max_range * params_.max_range;
  thread_local std::vector<Keyed> batch;
  batch.clear();
  for (std::size_t i = 0; i < world.size(); ++i) {
    if (points[i].xyz().squaredNorm() > r2 || !world[i].allFinite()) continue;
    Keyed q;
    if (keyed(world[i], points[i].intensity, q)) batch.push_back(q);
  }
  std::uint64_t last_key = kEmpty;
  std::size_t last_slot = 0;
  for (std::size_t k = 0; k < batch.size(); ++k) {
    if (k + kAhead < batch.size()) __builtin_prefetch(&table_[batch[k + kAhead].home]);
    const Keyed& q = batch[k];
    if (q.key != last_key) {
      const std::size_t slot = find_or_open(q.key, q.home);
      if (slot == kNoSlot) continue;
      last_key = q.key;
      last_slot = slot;
    }
    accumulate(table_[last_slot], q);
  }
}

std::size_t FusedMap::find_or_open(std::uint64_t key, std::size_t home) {
  const std::size_t mask = table_.size() - 1;
  std::size_t i = home;
  while (table_[i].key != kEmpty && table_[i].key != key) i = (i + 1) & mask;
  if (table_[i].key == kEmpty) {
    if (size_ >= params_.max_voxels) {
      ++refused_;
      return kNoSlot;
    }
    table_[i].key = key;
    ++size_;
  }
  return i;
}

void FusedMap::accumulate(Cell& c, const Keyed& q) {
  c.sx += q.dx;
  c.sy += q.dy;
  c.sz += q.dz;
  c.si += q.intensity;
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
