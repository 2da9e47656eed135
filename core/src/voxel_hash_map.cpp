// VoxelHashMap: the downsampled insert with its recency list, the 3 x 3 x 3 k-NN, the box
// trimming, and the open-addressing table (see voxel_hash_map.hpp for the design).
#include "limo/voxel_hash_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace limo {
namespace {

bool is_finite(const Eigen::Vector3f& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

/// The cell of a voxel: its index halved, rounded down (an arithmetic shift in C++20).
VoxelIndex cell_of(const VoxelIndex& v) {
  static_assert(VoxelHashMap::kCellVoxels == 2, "cell_of() and voxel_in_cell() assume 2");
  return {v[0] >> 1, v[1] >> 1, v[2] >> 1};
}

/// The voxel's number inside its cell: bit a set when its index on axis a is odd.
std::uint8_t voxel_in_cell(const VoxelIndex& v) {
  return std::uint8_t((v[0] & 1) | ((v[1] & 1) << 1) | ((v[2] & 1) << 2));
}

constexpr int kMaxRings = VoxelHashMap::kMaxSearchRings;
constexpr std::size_t kBlock = (2 * kMaxRings + 1) * (2 * kMaxRings + 1) * (2 * kMaxRings + 1);

/// The cells' offsets, shell by shell (shell r: Chebyshev distance r from the own cell), within
/// a shell by the number of non-zero axes (faces, then edges, then corners, so the nearer cells
/// come first and the far ones are mostly skipped by their box); kShellEnd[r]: end of shell r.
constexpr std::array<std::array<int, 3>, kBlock> kOffsets = [] {
  std::array<std::array<int, 3>, kBlock> out{};
  std::size_t n = 0;
  for (int r = 0; r <= kMaxRings; ++r)
    for (int nonzero = 0; nonzero <= 3; ++nonzero)
      for (int dx = -r; dx <= r; ++dx)
        for (int dy = -r; dy <= r; ++dy)
          for (int dz = -r; dz <= r; ++dz)
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) == r &&
                (dx != 0) + (dy != 0) + (dz != 0) == nonzero)
              out[n++] = {dx, dy, dz};
  return out;
}();
constexpr std::array<std::size_t, kMaxRings + 1> kShellEnd = [] {
  std::array<std::size_t, kMaxRings + 1> out{};
  for (int r = 0; r <= kMaxRings; ++r)
    out[std::size_t(r)] = std::size_t((2 * r + 1) * (2 * r + 1) * (2 * r + 1));
  return out;
}();

}  // namespace

VoxelHashMap::VoxelHashMap(const VoxelHashMapParams& params)
    : params_(params), cell_edge_(kCellVoxels * params.voxel) {
  if (!(params.voxel > 0) || !std::isfinite(params.voxel))
    throw std::invalid_argument("VoxelHashMap: voxel must be > 0");
  if (params.max_cells == 0) throw std::invalid_argument("VoxelHashMap: max_cells must be >= 1");
  if (params.search_rings < 1 || params.search_rings > kMaxSearchRings)
    throw std::invalid_argument("VoxelHashMap: search_rings must be in [1, 4]");
}

// ---------------------------------------------------------------- insert and recency

std::size_t VoxelHashMap::insert(std::span<const Eigen::Vector3f> points) {
  ++batch_;
  // 1. Each point's voxel and packed cell key (kSkip: rejected).
  constexpr std::uint64_t kSkip = Table::kEmpty;
  const std::size_t n = points.size();
  keys_.assign(n, kSkip);
  voxels_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_finite(points[i])) {
      ++stats_.rejected;
      continue;
    }
    voxels_[i] = voxel_of(points[i], params_.voxel);
    if (!pack_voxel(cell_of(voxels_[i]), keys_[i])) {
      keys_[i] = kSkip;
      ++stats_.rejected;
    }
  }
  // 2. In input order, each point against its voxel's kept point; the table slot is loaded
  //    kSlotAhead points ahead, the cell kCellAhead ahead (hints only).
  constexpr std::size_t kSlotAhead = 16, kCellAhead = 4;
  std::size_t changed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i + kSlotAhead < n && keys_[i + kSlotAhead] != kSkip)
      table_.prefetch(keys_[i + kSlotAhead]);
    if (i + kCellAhead < n && keys_[i + kCellAhead] != kSkip) {
      const std::int32_t ahead = table_.find(keys_[i + kCellAhead]);
      if (ahead != kNone) {
        __builtin_prefetch(&cells_[std::size_t(ahead)]);
        __builtin_prefetch(reinterpret_cast<const char*>(&cells_[std::size_t(ahead)]) + 64);
      }
    }
    if (keys_[i] == kSkip) continue;
    std::int32_t c = table_.find(keys_[i]);
    if (c == kNone) {
      c = new_cell(keys_[i]);
    } else if (cells_[std::size_t(c)].batch != batch_) {
      touch(c);  // first use in this batch
    }
    Cell& cell = cells_[std::size_t(c)];
    cell.batch = batch_;
    const Eigen::Vector3f& p = points[i];
    const VoxelIndex& v = voxels_[i];
    const std::uint8_t slot_voxel = voxel_in_cell(v);
    std::uint32_t s = 0;
    while (s < cell.count && cell.voxel[s] != slot_voxel) ++s;
    if (s == cell.count) {  // a new voxel
      cell.voxel[s] = slot_voxel;
      ++cell.count;
      ++points_;
    } else if (keep_rank(p, v, params_.voxel, params_.keep) >=
               keep_rank(cell.point(s), v, params_.voxel, params_.keep)) {
      continue;  // the kept point ranks no lower (voxel_key.hpp)
    }
    cell.x[s] = p.x();
    cell.y[s] = p.y();
    cell.z[s] = p.z();
    ++changed;
  }
  // 3. Least recently used cells beyond the capacity.
  while (table_.size() > params_.max_cells) {
    ++stats_.evicted_cells;
    stats_.evicted_points += cells_[std::size_t(tail_)].count;
    free_cell(tail_);
  }
  return changed;
}

std::int32_t VoxelHashMap::new_cell(std::uint64_t key) {
  std::int32_t c;
  if (!free_.empty()) {
    c = free_.back();
    free_.pop_back();
  } else {
    c = std::int32_t(cells_.size());
    cells_.emplace_back();
  }
  Cell& cell = cells_[std::size_t(c)];
  cell.key = key;
  cell.count = 0;
  table_.insert(key, c);
  push_front(c);
  return c;
}

void VoxelHashMap::free_cell(std::int32_t c) {
  Cell& cell = cells_[std::size_t(c)];
  points_ -= cell.count;
  cell.count = 0;
  table_.erase(cell.key);
  unlink(c);
  free_.push_back(c);
}

void VoxelHashMap::unlink(std::int32_t c) {
  Cell& cell = cells_[std::size_t(c)];
  (cell.prev == kNone ? head_ : cells_[std::size_t(cell.prev)].next) = cell.next;
  (cell.next == kNone ? tail_ : cells_[std::size_t(cell.next)].prev) = cell.prev;
  cell.prev = cell.next = kNone;
}

void VoxelHashMap::push_front(std::int32_t c) {
  Cell& cell = cells_[std::size_t(c)];
  cell.prev = kNone;
  cell.next = head_;
  (head_ == kNone ? tail_ : cells_[std::size_t(head_)].prev) = c;
  head_ = c;
}

void VoxelHashMap::touch(std::int32_t c) {
  if (c == head_) return;
  unlink(c);
  push_front(c);
}

// ---------------------------------------------------------------- k-NN

void VoxelHashMap::knn(const Eigen::Vector3f& q, int k, float max_distance,
                       std::vector<Neighbour>& out) const {
  if (!is_finite(q) || k <= 0 || !(max_distance >= 0))
    throw std::invalid_argument("VoxelHashMap::knn: non-finite query, k <= 0 or negative distance");
  out.clear();
  if (points_ == 0) return;
  const VoxelIndex home = cell_of(voxel_of(q, params_.voxel));
  // Per axis: the side of q's cell that q is nearer (-1 or +1) and the distances of q to the
  // near and the far face, shrunk by a rounding margin so that no cell's box is ever judged
  // farther than a point in it.
  std::array<int, 3> near_side{};
  std::array<float, 3> near{}, far{};
  for (int a = 0; a < 3; ++a) {
    const double lo = double(home[a]) * cell_edge_;
    const double margin = 1e-6 * (std::abs(lo) + cell_edge_);
    const double below = std::max(0.0, double(q[a]) - lo - margin);
    const double above = std::max(0.0, lo + cell_edge_ - double(q[a]) - margin);
    near_side[a] = below <= above ? -1 : 1;
    near[a] = float(std::min(below, above));
    far[a] = float(std::max(below, above));
  }
  const float edge = float(cell_edge_);
  const auto box_d2 = [&](const std::array<int, 3>& o) {  // of the cell at offset o
    float d2 = 0;
    for (int a = 0; a < 3; ++a) {
      if (o[a] == 0) continue;
      const float d =
          ((o[a] > 0) == (near_side[a] > 0) ? near[a] : far[a]) + float(std::abs(o[a]) - 1) * edge;
      d2 += d * d;
    }
    return d2;
  };
  const std::size_t kk = std::size_t(k);
  out.reserve(kk);
  // worst: the admission distance, the k-th squared distance once k are found, else the limit.
  float worst = max_distance * max_distance;
  const auto scan = [&](std::int32_t c) {
    const Cell& cell = cells_[std::size_t(c)];
    std::array<float, kCellPoints> d2;
    for (int s = 0; s < kCellPoints; ++s) {  // all slots at once; the unused ones are ignored
      const float dx = cell.x[s] - q.x(), dy = cell.y[s] - q.y(), dz = cell.z[s] - q.z();
      d2[s] = dx * dx + dy * dy + dz * dz;
    }
    for (std::uint32_t s = 0; s < cell.count; ++s) {
      const bool full = out.size() == kk;
      if (full ? !(d2[s] < worst) : !(d2[s] <= worst)) continue;
      // Insert behind every point at most as far (the earlier of equals first).
      if (full) out.pop_back();
      out.push_back(Neighbour{cell.point(s), d2[s]});
      for (std::size_t i = out.size() - 1; i > 0 && out[i - 1].squared_distance > d2[s]; --i)
        std::swap(out[i - 1], out[i]);
      if (out.size() == kk) worst = out.back().squared_distance;
    }
  };
  const auto key_of = [&](const std::array<int, 3>& o, std::uint64_t& key) {
    return pack_voxel({home[0] + o[0], home[1] + o[1], home[2] + o[2]}, key);
  };

  // 1. The 2 x 2 x 2 cells nearest q (its own and the near neighbour on each axis): they
  //    hold the ball of radius min(far) around q. Their table slots, then their cells, are
  //    loaded ahead of the scans.
  std::array<std::int32_t, 8> found{};
  std::array<std::uint64_t, 8> keys{};
  std::array<float, 8> found_d2{};
  std::size_t n = 0;
  for (int i = 0; i < 8; ++i) {
    const std::array<int, 3> o = {(i & 1) ? near_side[0] : 0, (i & 2) ? near_side[1] : 0,
                                  (i & 4) ? near_side[2] : 0};
    const float d2 = box_d2(o);
    if (d2 > worst || !key_of(o, keys[n])) continue;
    found_d2[n] = d2;
    table_.prefetch(keys[n++]);
  }
  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t c = table_.find(keys[i]);
    if (c == kNone) continue;
    __builtin_prefetch(&cells_[std::size_t(c)]);
    __builtin_prefetch(reinterpret_cast<const char*>(&cells_[std::size_t(c)]) + 64);
    found_d2[m] = found_d2[i];
    found[m++] = c;
  }
  for (std::size_t i = 0; i < m; ++i)
    if (!(found_d2[i] > worst)) scan(found[i]);

  // 2. The other 19 cells of the first shell, each at least min(far) away, then the further
  //    shells up to search_rings (shell r at least min(near) + (r - 1) e away): only while the
  //    k-th distance (or the limit) reaches that far, each cell skipped by its box.
  const float min_far = std::min({far[0], far[1], far[2]});
  if (min_far * min_far > worst) return;
  const float min_near = std::min({near[0], near[1], near[2]});
  for (int r = 1; r <= params_.search_rings; ++r) {
    const float shell = min_near + float(r - 1) * edge;
    if (r > 1 && shell * shell > worst) return;
    for (std::size_t i = kShellEnd[std::size_t(r - 1)]; i < kShellEnd[std::size_t(r)]; ++i) {
      const std::array<int, 3>& o = kOffsets[i];
      if (r == 1 && (o[0] == 0 || o[0] == near_side[0]) && (o[1] == 0 || o[1] == near_side[1]) &&
          (o[2] == 0 || o[2] == near_side[2]))
        continue;  // one of the near cells
      std::uint64_t key = 0;
      if (box_d2(o) > worst || !key_of(o, key)) continue;
      const std::int32_t c = table_.find(key);
      if (c != kNone) scan(c);
    }
  }
}

// ---------------------------------------------------------------- trimming and listing

std::size_t VoxelHashMap::remove_outside(const AlignedBox& keep) {
  const auto inside = [&](const Eigen::Vector3f& p) {
    return (p.array() >= keep.min.array()).all() && (p.array() <= keep.max.array()).all();
  };
  std::size_t removed = 0;
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    Cell& cell = cells_[c];
    if (cell.count == 0) continue;
    std::uint32_t kept = 0;
    for (std::uint32_t s = 0; s < cell.count; ++s) {
      if (!inside(cell.point(s))) continue;
      cell.x[kept] = cell.x[s];
      cell.y[kept] = cell.y[s];
      cell.z[kept] = cell.z[s];
      cell.voxel[kept] = cell.voxel[s];
      ++kept;
    }
    removed += cell.count - kept;
    points_ -= cell.count - kept;
    cell.count = kept;
    if (kept == 0) {
      // free_cell() subtracts the (now zero) count; the points were counted above.
      table_.erase(cell.key);
      unlink(std::int32_t(c));
      free_.push_back(std::int32_t(c));
    }
  }
  stats_.trimmed_points += removed;
  return removed;
}

std::vector<Eigen::Vector3f> VoxelHashMap::points() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(points_);
  for (std::int32_t c = head_; c != kNone; c = cells_[std::size_t(c)].next) {
    const Cell& cell = cells_[std::size_t(c)];
    for (std::uint32_t s = 0; s < cell.count; ++s) out.push_back(cell.point(s));
  }
  return out;
}

std::vector<VoxelIndex> VoxelHashMap::cells_by_recency() const {
  std::vector<VoxelIndex> out;
  out.reserve(table_.size());
  for (std::int32_t c = tail_; c != kNone; c = cells_[std::size_t(c)].prev)
    out.push_back(unpack_voxel(cells_[std::size_t(c)].key));
  return out;
}

// ---------------------------------------------------------------- the table

std::size_t VoxelHashMap::Table::slot_of(std::uint64_t key) const {
  // Fibonacci hashing: the multiplier spreads the three packed fields over the high bits.
  const std::uint64_t h = key * 0x9E3779B97F4A7C15ull;
  return std::size_t(h >> 32) & (entries_.size() - 1);
}

void VoxelHashMap::Table::prefetch(std::uint64_t key) const {
  if (count_ > 0) __builtin_prefetch(&entries_[slot_of(key)]);
}

std::int32_t VoxelHashMap::Table::find(std::uint64_t key) const {
  if (count_ == 0) return kNone;
  const std::size_t mask = entries_.size() - 1;
  for (std::size_t i = slot_of(key);; i = (i + 1) & mask) {
    const Entry& e = entries_[i];
    if (e.key == key) return e.value;
    if (e.key == kEmpty) return kNone;
  }
}

void VoxelHashMap::Table::insert(std::uint64_t key, std::int32_t value) {
  if (2 * (count_ + 1) > entries_.size()) grow();
  const std::size_t mask = entries_.size() - 1;
  std::size_t i = slot_of(key);
  while (entries_[i].key != kEmpty) i = (i + 1) & mask;
  entries_[i] = {key, value};
  ++count_;
}

void VoxelHashMap::Table::erase(std::uint64_t key) {
  if (count_ == 0) return;
  const std::size_t mask = entries_.size() - 1;
  std::size_t i = slot_of(key);
  while (entries_[i].key != key) {
    if (entries_[i].key == kEmpty) return;
    i = (i + 1) & mask;
  }
  // Backward-shift deletion: pull later entries of the probe run into the hole when their
  // home slot does not lie cyclically in (hole, their slot].
  std::size_t hole = i;
  for (std::size_t j = (i + 1) & mask; entries_[j].key != kEmpty; j = (j + 1) & mask) {
    const std::size_t home = slot_of(entries_[j].key);
    const bool stays = hole <= j ? (hole < home && home <= j) : (hole < home || home <= j);
    if (stays) continue;
    entries_[hole] = entries_[j];
    hole = j;
  }
  entries_[hole] = Entry{};
  --count_;
}

void VoxelHashMap::Table::grow() {
  std::vector<Entry> old = std::move(entries_);
  entries_.assign(std::max<std::size_t>(64, 2 * old.size()), Entry{});
  count_ = 0;
  for (const Entry& e : old)
    if (e.key != kEmpty) insert(e.key, e.value);
}

}  // namespace limo
