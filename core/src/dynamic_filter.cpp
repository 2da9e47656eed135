#include "limo/dynamic_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "limo/voxel_key.hpp"

namespace limo {
namespace {

void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("limo::Params: dynamic.") + field + " " + what);
}

constexpr int kMaxRings = 512;

}  // namespace

DynamicFilter::DynamicFilter(const DynamicParams& params, double sweep_period)
    : params_(params), period_(sweep_period), generations_(params.lag_rotations + 3) {
  require(params.lag_rotations >= 2 && params.lag_rotations <= 50, "lag_rotations",
          "must be in [2, 50]");
  require(params.azimuth_bins >= 90 && params.azimuth_bins <= 36000, "azimuth_bins",
          "must be in [90, 36000]");
  require(params.margin >= 0.0 && std::isfinite(params.margin), "margin", "must be >= 0 m");
  require(params.margin_per_m >= 0.0 && params.margin_per_m < 1.0, "margin_per_m",
          "must be in [0, 1)");
  require(params.max_range > 0.0, "max_range", "must be > 0 m");
  require(params.cell > 0.0 && std::isfinite(params.cell), "cell", "must be > 0 m");
  require(params.mask_seconds >= 0.0 && std::isfinite(params.mask_seconds), "mask_seconds",
          "must be >= 0 s");
}

int DynamicFilter::bin_of(double x, double y) const {
  const double u = (std::atan2(y, x) + M_PI) / (2.0 * M_PI);  // [0, 1]
  const int b = int(u * params_.azimuth_bins);
  return std::clamp(b, 0, params_.azimuth_bins - 1);
}

void DynamicFilter::grow_rings(int rings) {
  rings = std::min(rings, kMaxRings);
  if (rings <= rings_) return;
  table_.resize(std::size_t(rings) * std::size_t(params_.azimuth_bins) * std::size_t(generations_));
  elevation_sum_.resize(std::size_t(rings), 0.0);
  elevation_count_.resize(std::size_t(rings), 0);
  fired_.assign(std::size_t(params_.azimuth_bins), -1e30f);
  rings_ = rings;
}

DynamicFilter::Return* DynamicFilter::slot(int ring, int bin, float t, bool& same) {
  Return* slots = cell(ring, bin);
  Return* oldest = &slots[0];
  for (int g = 0; g < generations_; ++g) {
    if (std::abs(slots[g].t - t) < float(0.5 * period_)) {
      same = true;
      return &slots[g];
    }
    if (slots[g].t < oldest->t) oldest = &slots[g];
  }
  same = false;
  return oldest;
}

void DynamicFilter::observe(std::span<const Point> raw, std::span<const Eigen::Vector3d> world,
                            const Eigen::Isometry3d& T_world_lidar, double t_end) {
  if (params_.mode != DynamicParams::Mode::kDetect) return;
  if (!poses_.empty() && t_end <= poses_.back().first) return;  // not in time order
  if (!have_t0_) {
    t0_ = t_end;
    have_t0_ = true;
  }
  poses_.emplace_back(t_end, T_world_lidar);
  const double keep = (double(params_.lag_rotations) + 2.0) * period_;
  while (poses_.size() > 2 && poses_[1].first < t_end - keep) poses_.pop_front();
  int max_ring = -1;
  for (const Point& p : raw) max_ring = std::max(max_ring, int(p.ring));
  grow_rings(max_ring + 1);
  const float half = float(0.5 * period_);
  const Eigen::Vector3f o1f = T_world_lidar.translation().cast<float>();  // ranks two returns
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const Point& p = raw[i];
    if (int(p.ring) >= rings_) continue;
    const double rxy = std::hypot(double(p.x), double(p.y));
    elevation_sum_[p.ring] += std::atan2(double(p.z), rxy);
    ++elevation_count_[p.ring];
    const float t = float(p.t - t0_);
    // Two columns of one revolution in one bin: the nearer return stays, so that a thin object
    // one of them hit is not seen through.
    const int bin = bin_of(double(p.x), double(p.y));
    fired_[std::size_t(bin)] = t;
    bool same = false;
    Return* target = slot(p.ring, bin, t, same);
    const Eigen::Vector3f hit = world[i].cast<float>();
    if (same && !std::isnan(target->hit.x()) &&
        (target->hit - o1f).squaredNorm() <= (hit - o1f).squaredNorm())
      continue;
    target->hit = hit;
    target->t = t;
  }
  // The upward rings of a fired column that returned nothing saw their whole beam empty (the
  // sky): a NaN hit says so. The columns of this slice are the bins it touched.
  for (int b = 0; b < params_.azimuth_bins; ++b) {
    const float t = fired_[std::size_t(b)];
    if (!(t > -1e29f)) continue;
    fired_[std::size_t(b)] = -1e30f;
    for (int r = 0; r < rings_; ++r) {
      // Only upward beams: a downward one always meets the ground within range, so its silence
      // means a return the core does not get (nearer than preprocess.min_range: the car itself),
      // not free space.
      if (elevation_count_[std::size_t(r)] == 0 || elevation_sum_[std::size_t(r)] <= 0.0) continue;
      // A return of this ring and revolution here or in a neighbouring bin (a column's rings
      // can straddle a bin boundary by rounding) means the beam did return.
      bool have = false;
      for (int db = -1; db <= 1 && !have; ++db) {
        const Return* near = cell(r, (b + db + params_.azimuth_bins) % params_.azimuth_bins);
        for (int g = 0; g < generations_ && !have; ++g) {
          have = std::abs(near[g].t - t) < half && !std::isnan(near[g].hit.x());
        }
      }
      if (have) continue;
      bool same = false;  // this revolution's slot can only hold a no-return already
      Return* target = slot(r, b, t, same);
      target->hit = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
      target->t = t;
    }
  }
}

bool DynamicFilter::bracket(double t, std::size_t& after, double& u) const {
  if (poses_.size() < 2 || t < poses_.front().first || t > poses_.back().first) return false;
  after = std::size_t(std::lower_bound(poses_.begin(), poses_.end(), t,
                                       [](const auto& e, double x) { return e.first < x; }) -
                      poses_.begin());
  u = after == 0 ? 1.0
                 : (t - poses_[after - 1].first) / (poses_[after].first - poses_[after - 1].first);
  return true;
}

bool DynamicFilter::pose_at(double t, Eigen::Isometry3d& T) const {
  std::size_t k = 0;
  double u = 0.0;
  if (!bracket(t, k, u)) return false;
  if (k == 0) {
    T = poses_[0].second;
    return true;
  }
  const Eigen::Isometry3d& a = poses_[k - 1].second;
  const Eigen::Isometry3d& b = poses_[k].second;
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  T = Eigen::Isometry3d::Identity();
  T.linear() = qa.slerp(u, qb).normalized().toRotationMatrix();
  T.translation() = (1.0 - u) * a.translation() + u * b.translation();
  return true;
}

bool DynamicFilter::position_at(double t, Eigen::Vector3d& p) const {
  std::size_t k = 0;
  double u = 0.0;
  if (!bracket(t, k, u)) return false;
  p = k == 0 ? Eigen::Vector3d(poses_[0].second.translation())
             : Eigen::Vector3d((1.0 - u) * poses_[k - 1].second.translation() +
                               u * poses_[k].second.translation());
  return true;
}

bool DynamicFilter::free_at(const Eigen::Vector3d& X, double t_ref) const {
  if (order_.size() < 2) return false;
  Eigen::Isometry3d T;
  if (!pose_at(t_ref, T)) return false;
  const Return* picked[6];
  int count[2] = {0, 0};
  int n = 0;
  for (int pass = 0; pass < 2; ++pass) {
    const Eigen::Vector3d x = T.inverse() * X;
    const double elevation = std::atan2(x.z(), std::hypot(x.x(), x.y()));
    const auto above =
        std::upper_bound(order_elevation_.begin(), order_elevation_.end(), elevation);
    if (above == order_elevation_.begin() || above == order_elevation_.end()) return false;
    const std::size_t hi = std::size_t(above - order_elevation_.begin());
    const int rings[2] = {order_[hi - 1], order_[hi]};
    const int b0 = bin_of(x.x(), x.y());
    n = 0;
    count[0] = count[1] = 0;
    double t_sum = 0.0;
    for (int k = 0; k < 2; ++k) {
      for (int db = -1; db <= 1; ++db) {
        const int b = (b0 + db + params_.azimuth_bins) % params_.azimuth_bins;
        const Return* slots = cell(rings[k], b);
        const Return* best = nullptr;
        double best_dt = 0.5 * period_;
        for (int g = 0; g < generations_; ++g) {
          const double dt = std::abs(double(slots[g].t) + t0_ - t_ref);
          if (dt < best_dt) {
            best = &slots[g];
            best_dt = dt;
          }
        }
        if (!best) continue;
        picked[n++] = best;
        ++count[k];
        t_sum += double(best->t) + t0_;
      }
    }
    if (count[0] == 0 || count[1] == 0) return false;
    // The head met X's direction when those beams fired: look again from the pose then (the
    // car turns and moves while the head comes round).
    const double t_seen = t_sum / n;
    if (pass == 1 || std::abs(t_seen - t_ref) < 0.002 || !pose_at(t_seen, T)) break;
    t_ref = t_seen;
  }
  for (int i = 0; i < n; ++i) {
    if (std::isnan(picked[i]->hit.x())) continue;  // no return: the beam went past X
    Eigen::Vector3d o;
    if (!position_at(double(picked[i]->t) + t0_, o)) return false;
    const Eigen::Vector3d ray = picked[i]->hit.cast<double>() - o;
    const double length = ray.norm();
    if (!(length > 0.0)) return false;
    const double along = (X - o).dot(ray) / length;
    if (!(along > 0.0 && along < length - params_.margin - params_.margin_per_m * length))
      return false;
  }
  return true;
}

std::uint64_t DynamicFilter::key_of(const Eigen::Vector3d& p) const {
  return pack_voxel_wrapped(voxel_of(p, params_.cell));
}

std::vector<bool> DynamicFilter::classify(std::span<const Point> raw,
                                          std::span<const Eigen::Vector3d> world) {
  std::vector<bool> dynamic(raw.size(), false);
  if (!active()) {
    for (const Point& p : raw) counters_.labelled += p.label == kLabelMoving;
    return dynamic;
  }
  if (params_.mode == DynamicParams::Mode::kDetect) {
    // Rings by their mean elevation (the beam table, learnt from the points).
    order_.clear();
    for (int r = 0; r < rings_; ++r)
      if (elevation_count_[std::size_t(r)] > 0) order_.push_back(r);
    auto elevation = [this](int r) {
      return elevation_sum_[std::size_t(r)] / double(elevation_count_[std::size_t(r)]);
    };
    std::sort(order_.begin(), order_.end(),
              [&](int a, int b) { return elevation(a) < elevation(b); });
    order_elevation_.clear();
    for (const int r : order_) order_elevation_.push_back(elevation(r));
  }
  // One verdict per cell and call, its first point's: 0 static, 1 seen moving (the free-space
  // test or the label: it marks the mask), 2 next to a masked cell (kept out, marks nothing: the
  // mask must not grow over the static scene by its own verdicts).
  std::unordered_map<std::uint64_t, std::uint8_t> verdict;
  const double max_range2 = params_.max_range * params_.max_range;
  double t_newest = -1e300;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const Point& p = raw[i];
    ++counters_.tested;
    const bool labelled = p.label == kLabelMoving;
    counters_.labelled += labelled;
    t_newest = std::max(t_newest, p.t);
    std::uint8_t v = 0;
    const std::uint64_t key = key_of(world[i]);
    if (params_.mode == DynamicParams::Mode::kOracle) {
      v = labelled ? 1 : 0;
    } else if (p.xyz().squaredNorm() <= max_range2) {
      const auto found = verdict.find(key);
      if (found != verdict.end()) {
        v = found->second;
      } else {
        if (free_at(world[i], p.t + period_) || free_at(world[i], p.t - period_) ||
            free_at(world[i], p.t - double(params_.lag_rotations) * period_)) {
          v = 1;
        } else if (masked_near(world[i], p.t)) {
          // A cell next to (or in) one that held a dynamic point within mask_seconds: the same
          // object (a marshal moves 14 cm a rotation; a car's wheels and wing beside its
          // detected body, too low for the free-space test above the ground) or its shadow.
          v = 2;
        }
        verdict.emplace(key, v);
      }
    }
    if (v == 0) continue;
    dynamic[i] = true;
    ++counters_.dynamic;
    counters_.labelled_dynamic += labelled;
    if (v == 2) {
      ++counters_.near_masked;
      continue;
    }
    mask_[key] = p.t;
    coarse_[pack_voxel_wrapped(voxel_of(world[i], kCoarse * params_.cell))] = p.t;
  }
  // Bounded memory: expired cells go, once per mask period.
  if (t_newest - last_purge_ > params_.mask_seconds) {
    for (auto* m : {&mask_, &coarse_}) {
      for (auto it = m->begin(); it != m->end();) {
        it = t_newest - it->second > params_.mask_seconds ? m->erase(it) : std::next(it);
      }
    }
    last_purge_ = t_newest;
  }
  return dynamic;
}

bool DynamicFilter::masked_near(const Eigen::Vector3d& p, double t) const {
  // The coarse mask first: most points are nowhere near a dynamic one.
  const VoxelIndex v = voxel_of(p, params_.cell);
  const VoxelIndex c = voxel_of(p, kCoarse * params_.cell);
  const auto coarse = coarse_.find(pack_voxel_wrapped(c));
  if (coarse == coarse_.end() || t - coarse->second > params_.mask_seconds) {
    // The fine cells of p may still straddle a coarse boundary: check the coarse neighbours'
    // only when p is within a cell of one (rare).
    bool edge = false;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t local = v[std::size_t(a)] - kCoarse * c[std::size_t(a)];
      edge = edge || local == 0 || local == kCoarse - 1;
    }
    if (!edge) return false;
  }
  for (std::int64_t dx = -1; dx <= 1; ++dx) {
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      for (std::int64_t dz = -1; dz <= 1; ++dz) {
        const auto found = mask_.find(pack_voxel_wrapped({v[0] + dx, v[1] + dy, v[2] + dz}));
        if (found != mask_.end() && t - found->second <= params_.mask_seconds) return true;
      }
    }
  }
  return false;
}

bool DynamicFilter::masked(const Eigen::Vector3d& world, double t) const {
  if (mask_.empty()) return false;
  const auto found = mask_.find(key_of(world));
  return found != mask_.end() && t - found->second <= params_.mask_seconds;
}

}  // namespace limo
