// IkdTree, the voxel index of the downsampling: VoxelTable (an open-addressing hash map,
// packed voxel key -> point id, with a distance hint per entry) and its upkeep, an
// entry for every new point (index_point(), called by add_batch() in
// ikd_tree_insert.cpp), dropped with a deleted point (unindex_point(), called by
// retire_point() in ikd_tree_delete.cpp), all of them again after build()
// (reindex_all()), or none when a point lies beyond the key range
// (invalidate_voxels()). The voxel of a point and its packed key are
// limo/voxel_key.hpp's; ikd_tree_downsample.cpp reads the index. Its invariant: see
// ikd_tree.cpp.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "ikd_tree_internal.hpp"

namespace limo {
namespace {

using ikd_detail::hint_of;

}  // namespace

// ---------------------------------------------------------------- the voxel index

/// Packs p's voxel index into 63 bits (21 per axis); false if it does not fit.
bool IkdTree::voxel_key(const Eigen::Vector3f& p, std::uint64_t& key) const {
  return pack_voxel(voxel_of(p, params_.downsample_voxel), key);
}

/// Enters a new point in the voxel index.
void IkdTree::index_point(const Eigen::Vector3f& p, std::int32_t id) {
  if (!voxels_valid_) return;
  std::uint64_t key;
  if (!voxel_key(p, key)) {
    invalidate_voxels();
    return;
  }
  bool fresh;
  VoxelTable::Entry& entry = voxels_.insert(key, fresh);
  if (entry.value == kMulti) return;
  // New, or a placeholder of a raw insert, or a queued point of a downsampled one.
  entry.value = id;
  entry.hint = hint_of(keep_rank(p, voxel_of(p, params_.downsample_voxel), params_.downsample_voxel,
                                 params_.downsample_keep));
}

/// Drops the entry of a valid point that is being deleted (a kMulti entry stays).
void IkdTree::unindex_point(Handle h) {
  if (!voxels_valid_) return;
  std::uint64_t key;
  if (!voxel_key(point_at(h), key)) return;
  const VoxelTable::Entry* entry = voxels_.find(key);
  if (entry != nullptr && entry->value == id_at(h)) voxels_.erase(key);
}

void IkdTree::invalidate_voxels() {
  voxels_valid_ = false;
  voxels_.clear();
}

/// Indexes every valid point (after build()); false (index cleared) if a point lies
/// beyond the packed key range.
bool IkdTree::reindex_all() {
  voxels_.clear();
  const double voxel = params_.downsample_voxel;
  if (voxel <= 0.0) return false;
  voxels_.reserve(size());
  // Keys first, then the table entries, each loaded kAhead points ahead.
  std::vector<std::uint64_t>& keys = scratch_.keys;
  std::vector<double>& dist2 = scratch_.dist2;
  std::vector<Item>& items = scratch_.rebuild;
  keys.clear();
  dist2.clear();
  items.clear();
  collect_items(root_, items);
  for (const Item& it : items) {
    const VoxelIndex cell = voxel_of(it.p, voxel);
    std::uint64_t key;
    if (!pack_voxel(cell, key)) {
      voxels_.clear();
      scratch_.clear();
      return false;
    }
    keys.push_back(key);
    dist2.push_back(keep_rank(it.p, cell, voxel, params_.downsample_keep));
  }
  constexpr std::size_t kAhead = 16;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i + kAhead < items.size()) voxels_.prefetch(keys[i + kAhead]);
    bool fresh;
    VoxelTable::Entry& entry = voxels_.insert(keys[i], fresh);
    if (fresh) {
      entry.value = items[i].id;
      entry.hint = hint_of(dist2[i]);
    } else {
      entry.value = kMulti;
    }
  }
  scratch_.clear();
  return true;
}

// ---------------------------------------------------------------- the hash table

namespace {
std::size_t mix(std::uint64_t x) {
  // splitmix64 finaliser: spreads the packed voxel coordinates over all bits.
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return std::size_t(x);
}
}  // namespace

std::size_t IkdTree::VoxelTable::slot_of(std::uint64_t key) const {
  return mix(key) & (slots_.size() - 1);
}

void IkdTree::VoxelTable::prefetch(std::uint64_t key) const {
  if (!slots_.empty()) __builtin_prefetch(&slots_[slot_of(key)]);
}

IkdTree::VoxelTable::Entry* IkdTree::VoxelTable::find(std::uint64_t key) {
  if (slots_.empty()) return nullptr;
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = slot_of(key);; i = (i + 1) & mask) {
    if (slots_[i].key == key) return &slots_[i];
    if (slots_[i].key == kEmpty) return nullptr;
  }
}

IkdTree::VoxelTable::Entry& IkdTree::VoxelTable::insert(std::uint64_t key, bool& fresh) {
  if (2 * (count_ + 1) > slots_.size()) grow(2 * (count_ + 1));
  const std::size_t mask = slots_.size() - 1;
  std::size_t i = slot_of(key);
  while (slots_[i].key != kEmpty && slots_[i].key != key) i = (i + 1) & mask;
  fresh = slots_[i].key == kEmpty;
  if (fresh) {
    slots_[i] = Entry{key, kNone, std::numeric_limits<float>::infinity()};
    ++count_;
  }
  return slots_[i];
}

void IkdTree::VoxelTable::assign(std::uint64_t key, std::int32_t value, float hint) {
  bool fresh;
  Entry& e = insert(key, fresh);
  e.value = value;
  e.hint = hint;
}

void IkdTree::VoxelTable::reserve(std::size_t count) {
  if (2 * count > slots_.size()) grow(2 * count);
}

/// Linear-probing delete by backward shift: no tombstones, so look-ups stay short.
void IkdTree::VoxelTable::erase(std::uint64_t key) {
  if (slots_.empty()) return;
  const std::size_t mask = slots_.size() - 1;
  std::size_t i = slot_of(key);
  while (slots_[i].key != key) {
    if (slots_[i].key == kEmpty) return;
    i = (i + 1) & mask;
  }
  for (std::size_t j = (i + 1) & mask; slots_[j].key != kEmpty; j = (j + 1) & mask) {
    const std::size_t home = slot_of(slots_[j].key);
    // The entry at j may move to the hole at i unless its home lies cyclically in (i, j].
    const bool stays = i < j ? (home > i && home <= j) : (home > i || home <= j);
    if (stays) continue;
    slots_[i] = slots_[j];
    i = j;
  }
  slots_[i].key = kEmpty;
  --count_;
  ++moves_;
}

void IkdTree::VoxelTable::clear() {
  std::fill(slots_.begin(), slots_.end(), Entry{});
  count_ = 0;
  ++moves_;
}

/// Rehashes into a capacity of at least `slots` (a power of two, at least twice the old).
void IkdTree::VoxelTable::grow(std::size_t slots) {
  ++moves_;
  std::vector<Entry> old = std::move(slots_);
  std::size_t capacity = std::max<std::size_t>(64, 2 * old.size());
  while (capacity < slots) capacity *= 2;
  slots_.assign(capacity, Entry{});
  count_ = 0;
  for (const Entry& e : old)
    if (e.key != kEmpty) assign(e.key, e.value, e.hint);
}

}  // namespace limo
