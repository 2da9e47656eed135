#include "limo/cone_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Dense>

#include "limo/voxel_key.hpp"

namespace limo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Fused points a voxel needs to split a too-wide cluster (mixed pixels are seen rarely).
constexpr std::uint32_t kSplitMinCount = 3;

/// A cell of an x-y grid, keyed as voxel_key.hpp keys voxels (z index 0).
std::uint64_t cell_key(std::int64_t ix, std::int64_t iy) {
  return pack_voxel_wrapped({ix, iy, 0});
}

void check(const ConeMapParams& p) {
  auto fail = [](const char* field, const char* what) {
    throw std::invalid_argument(std::string("limo::Params: cone_map.") + field + " " + what);
  };
  if (!(p.ground_cell > 0)) fail("ground_cell", "must be > 0");
  if (!(p.cluster_radius > 0)) fail("cluster_radius", "must be > 0");
  if (!(p.min_height >= 0 && p.max_height > p.min_height))
    fail("max_height", "must be > min_height >= 0");
  if (p.min_points < 3) fail("min_points", "must be >= 3");
  if (!(p.max_extent > 0)) fail("max_extent", "must be > 0");
  for (const ConeShape* s : {&p.small, &p.big}) {
    if (!(s->height > s->plate && s->plate >= 0 && s->bottom_radius > 0 && s->top_radius >= 0))
      fail(s == &p.small ? "small" : "big",
           "must have height > plate >= 0, bottom_radius > 0, top_radius >= 0");
  }
}

/// Union-find with path halving.
struct Sets {
  std::vector<std::size_t> parent;
  explicit Sets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(std::size_t a, std::size_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace

const char* cone_colour_name(ConeColour c) {
  switch (c) {
    case ConeColour::kBlue:
      return "blue";
    case ConeColour::kYellow:
      return "yellow";
    case ConeColour::kOrange:
      return "orange";
    case ConeColour::kBigOrange:
      return "big_orange";
    case ConeColour::kUnknown:
      break;
  }
  return "unknown";
}

Eigen::Vector2d fit_cone_axis(std::span<const Eigen::Vector3d> xyz, double ground_z,
                              const ConeShape& shape, const Eigen::Vector2d& start, double* rms,
                              std::span<const double> weights) {
  if (!weights.empty() && weights.size() != xyz.size())
    throw std::invalid_argument("fit_cone_axis: weights and points differ in number");
  Eigen::Vector2d c = start;
  // The body only: the plate is square, and the tip's few points carry little.
  std::vector<Eigen::Vector3d> body;
  std::vector<double> weight;
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    const double h = xyz[i].z() - ground_z;
    if (h > shape.plate + 0.01 && h < shape.height) {
      body.push_back(xyz[i]);
      weight.push_back(weights.empty() ? 1.0 : weights[i]);
    }
  }
  if (rms) *rms = kNaN;
  if (body.size() < 3) return start;
  constexpr double kHuber = 0.03;  // m: residuals beyond it weigh less (a stray voxel)
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < body.size(); ++i) {
      const Eigen::Vector3d& p = body[i];
      const Eigen::Vector2d q = p.head<2>() - c;
      const double d = q.norm();
      if (d < 1e-9) continue;
      const double r = d - shape.radius_at(p.z() - ground_z);
      const Eigen::Vector2d J = -q / d;  // dr/dc
      const double w = weight[i] * (std::abs(r) <= kHuber ? 1.0 : kHuber / std::abs(r));
      H += w * J * J.transpose();
      g += w * J * r;
    }
    if (std::abs(H.determinant()) < 1e-18) break;
    const Eigen::Vector2d step = -H.ldlt().solve(g);
    // A step longer than the cone is wide is a fit running off: halve it.
    const double limit = shape.bottom_radius;
    c += step.norm() > limit ? Eigen::Vector2d(step * (limit / step.norm())) : step;
    if (step.norm() < 1e-7) break;
  }
  if (rms) {
    double sum = 0.0, wsum = 0.0;
    for (std::size_t i = 0; i < body.size(); ++i) {
      const double r = (body[i].head<2>() - c).norm() - shape.radius_at(body[i].z() - ground_z);
      sum += weight[i] * r * r;
      wsum += weight[i];
    }
    *rms = wsum > 0 ? std::sqrt(sum / wsum) : kNaN;
  }
  return c;
}

std::vector<MappedCone> extract_cones(std::span<const FusedMap::Point> points,
                                      const ConeMapParams& params) {
  check(params);
  // 1. Ground height per cell: the 10th percentile of the heights there (the ground's points
  // outnumber a cone's, and the fused noise is small).
  std::unordered_map<std::uint64_t, std::vector<float>> column;
  auto cell_of = [&](const Eigen::Vector3f& p) {
    return cell_key(floor_index(double(p.x()) / params.ground_cell),
                    floor_index(double(p.y()) / params.ground_cell));
  };
  for (const FusedMap::Point& q : points)
    if (q.p.allFinite()) column[cell_of(q.p)].push_back(q.p.z());
  std::unordered_map<std::uint64_t, float> ground;
  for (auto& [key, z] : column) {
    const std::size_t k = z.size() / 10;
    std::nth_element(z.begin(), z.begin() + std::ptrdiff_t(k), z.end());
    ground[key] = z[k];
  }

  // 2. Candidates, in a fixed order (the input's order does not matter).
  struct Candidate {
    Eigen::Vector3f p;
    float h, intensity;
    std::uint32_t count;
  };
  std::vector<Candidate> cand;
  // The ground's own points, by cells of kRingOuter: the ground right around a cone is
  // measured from them (a cell's percentile is off by the slope across the cell).
  constexpr double kRingInner = 0.25, kRingOuter = 0.6;  // m, around a cone's axis
  std::unordered_map<std::uint64_t, std::vector<Eigen::Vector3f>> ground_points;
  auto ring_cell = [&](double v) { return floor_index(v / kRingOuter); };
  for (const FusedMap::Point& q : points) {
    if (!q.p.allFinite()) continue;
    const float h = q.p.z() - ground.at(cell_of(q.p));
    if (h >= params.min_height && h <= params.max_height) {
      cand.push_back({q.p, h, q.intensity, q.count});
    } else if (h < params.min_height) {
      ground_points[cell_key(ring_cell(q.p.x()), ring_cell(q.p.y()))].push_back(q.p);
    }
  }
  // Median height of the ground points kRingInner..kRingOuter from xy (NaN: none).
  auto ground_around = [&](const Eigen::Vector2d& xy) {
    std::vector<float> z;
    const std::int64_t cx = ring_cell(xy.x()), cy = ring_cell(xy.y());
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        const auto it = ground_points.find(cell_key(cx + dx, cy + dy));
        if (it == ground_points.end()) continue;
        for (const Eigen::Vector3f& p : it->second) {
          const double d = (p.head<2>().cast<double>() - xy).norm();
          if (d >= kRingInner && d <= kRingOuter) z.push_back(p.z());
        }
      }
    if (z.empty()) return kNaN;
    std::nth_element(z.begin(), z.begin() + std::ptrdiff_t(z.size() / 2), z.end());
    return double(z[z.size() / 2]);
  };
  std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
    if (a.p.x() != b.p.x()) return a.p.x() < b.p.x();
    if (a.p.y() != b.p.y()) return a.p.y() < b.p.y();
    return a.p.z() < b.p.z();
  });
  // Single-linkage clusters in x-y of the candidates `subset` (indices into cand, in order),
  // at linkage distance r; each cluster's members in the subset's order.
  auto cluster = [&](const std::vector<std::size_t>& subset, double r) {
    std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;  // position in subset
    auto grid_x = [&](double v) { return floor_index(v / r); };
    for (std::size_t k = 0; k < subset.size(); ++k) {
      const Eigen::Vector3f& p = cand[subset[k]].p;
      grid[cell_key(grid_x(p.x()), grid_x(p.y()))].push_back(k);
    }
    Sets sets(subset.size());
    for (std::size_t k = 0; k < subset.size(); ++k) {
      const Eigen::Vector3f& p = cand[subset[k]].p;
      const std::int64_t gx = grid_x(p.x()), gy = grid_x(p.y());
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        for (std::int64_t dy = -1; dy <= 1; ++dy) {
          const auto it = grid.find(cell_key(gx + dx, gy + dy));
          if (it == grid.end()) continue;
          for (std::size_t l : it->second) {
            if (l <= k) continue;
            if ((p.head<2>() - cand[subset[l]].p.head<2>()).squaredNorm() <= r * r) sets.join(k, l);
          }
        }
      }
    }
    std::unordered_map<std::size_t, std::size_t> slot_of_root;
    std::vector<std::vector<std::size_t>> out;
    for (std::size_t k = 0; k < subset.size(); ++k) {
      const auto [it, fresh] = slot_of_root.try_emplace(sets.find(k), out.size());
      if (fresh) out.emplace_back();
      out[it->second].push_back(subset[k]);
    }
    return out;
  };
  // The diagonal of a cluster's x-y box (m).
  auto extent = [&](const std::vector<std::size_t>& m) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector2d hi = -lo;
    for (std::size_t i : m) {
      const Eigen::Vector2d xy = cand[i].p.head<2>().cast<double>();
      lo = lo.cwiseMin(xy), hi = hi.cwiseMax(xy);
    }
    return (hi - lo).norm();
  };
  std::vector<std::size_t> all(cand.size());
  std::iota(all.begin(), all.end(), 0);
  std::vector<std::vector<std::size_t>> clusters;
  for (std::vector<std::size_t>& m : cluster(all, params.cluster_radius)) {
    if (extent(m) <= params.max_extent || int(m.size()) < 2 * params.min_points) {
      clusters.push_back(std::move(m));
      continue;
    }
    // Too wide for a cone: two cones close together (a start line's big and small cone, half a
    // metre apart) may be joined by mixed pixels, returns between an edge and what lies behind
    // it. Those are seen rarely: the well-measured voxels alone, at half the linkage, split the
    // cones apart (a wall stays too wide and is dropped below).
    std::vector<std::size_t> solid;
    for (std::size_t i : m)
      if (cand[i].count >= kSplitMinCount) solid.push_back(i);
    for (std::vector<std::size_t>& part : cluster(solid, 0.5 * params.cluster_radius))
      clusters.push_back(std::move(part));
  }

  // 3-4. Cone tests, shape fit, colour.
  std::vector<MappedCone> cones;
  for (const std::vector<std::size_t>& m : clusters) {
    if (int(m.size()) < params.min_points) continue;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    double top = 0.0, ground_z = 0.0;
    for (std::size_t i : m) {
      mean += cand[i].p.head<2>().cast<double>();
      top = std::max(top, double(cand[i].h));
      ground_z += double(cand[i].p.z() - cand[i].h);
    }
    mean /= double(m.size());
    ground_z /= double(m.size());
    if (extent(m) > params.max_extent || top < params.min_cone_height) continue;
    // The ground right around the cone, when it was seen there; the heights follow it.
    const double around = ground_around(mean);
    if (std::isfinite(around)) {
      top += ground_z - around;
      for (std::size_t i : m) cand[i].h = float(double(cand[i].p.z()) - around);
      ground_z = around;
    }
    const bool big = top >= params.big_height;
    const ConeShape& shape = big ? params.big : params.small;
    std::vector<Eigen::Vector3d> xyz;
    std::vector<double> counts;
    xyz.reserve(m.size());
    for (std::size_t i : m) {
      xyz.push_back(cand[i].p.cast<double>());
      counts.push_back(std::max(1.0, double(cand[i].count)));
    }
    MappedCone cone;
    cone.ground_z = ground_z;
    cone.height = top;
    cone.points = int(m.size());
    cone.xy = fit_cone_axis(xyz, ground_z, shape, mean, &cone.fit_rms, counts);
    // Stripe against body, by height fractions of the known shape (the edges left out: a
    // fused voxel there mixes both).
    double stripe = 0, body = 0;
    int n_stripe = 0, n_body = 0;
    for (std::size_t i : m) {
      const double f = double(cand[i].h) / shape.height;
      if (f >= 0.44 && f <= 0.61) {
        stripe += cand[i].intensity;
        ++n_stripe;
      } else if ((f >= 0.08 && f <= 0.33) || (f >= 0.72 && f <= 0.95)) {
        body += cand[i].intensity;
        ++n_body;
      }
    }
    cone.stripe_ratio =
        (n_stripe > 0 && n_body > 0 && body > 0) ? (stripe / n_stripe) / (body / n_body) : kNaN;
    if (big) {
      cone.colour = ConeColour::kBigOrange;
    } else if (!std::isfinite(cone.stripe_ratio)) {
      cone.colour = ConeColour::kUnknown;
    } else if (cone.stripe_ratio < params.yellow_ratio) {
      cone.colour = ConeColour::kYellow;
    } else if (cone.stripe_ratio > params.blue_ratio) {
      cone.colour = ConeColour::kBlue;
    } else {
      cone.colour = ConeColour::kOrange;
    }
    cones.push_back(cone);
  }
  std::sort(cones.begin(), cones.end(), [](const MappedCone& a, const MappedCone& b) {
    return a.xy.x() != b.xy.x() ? a.xy.x() < b.xy.x() : a.xy.y() < b.xy.y();
  });
  return cones;
}

}  // namespace limo
