#include "harness/map_product.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <stdexcept>

#include "common/json_path.hpp"
#include "harness/run_folder.hpp"
#include "limo/sim/metrics/statistics.hpp"

namespace limo::sim::harness {
namespace {

using Json = nlohmann::ordered_json;
using common::json_number;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::ofstream open_text(const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
  out << std::setprecision(10);
  return out;
}

/// Each colour's cones in the order a track file lists them: nearest-neighbour chaining from
/// the cone nearest the start.
std::vector<Eigen::Vector2d> chained(const std::vector<limo::MappedCone>& cones,
                                     limo::ConeColour colour, const world::Pose2d& start) {
  std::vector<Eigen::Vector2d> left;
  for (const limo::MappedCone& c : cones)
    if (c.colour == colour) left.push_back(c.xy);
  std::vector<Eigen::Vector2d> out;
  Eigen::Vector2d at = start.xy;
  while (!left.empty()) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < left.size(); ++i)
      if ((left[i] - at).squaredNorm() < (left[best] - at).squaredNorm()) best = i;
    at = left[best];
    out.push_back(at);
    left.erase(left.begin() + std::ptrdiff_t(best));
  }
  return out;
}

}  // namespace

std::vector<limo::FusedMap::Point> fused_in_world(const RunRecord& record) {
  std::vector<limo::FusedMap::Point> out;
  if (!record.T_world_coreworld) return out;
  const Eigen::Isometry3f T = record.T_world_coreworld->cast<float>();
  out.reserve(record.fused_points.size());
  for (limo::FusedMap::Point q : record.fused_points) {
    q.p = T * q.p;
    out.push_back(q);
  }
  return out;
}

limo::ConeColour colour_of(world::ConeType type) {
  switch (type) {
    case world::ConeType::kBlue:
      return limo::ConeColour::kBlue;
    case world::ConeType::kYellow:
      return limo::ConeColour::kYellow;
    case world::ConeType::kOrange:
      return limo::ConeColour::kOrange;
    case world::ConeType::kBigOrange:
      return limo::ConeColour::kBigOrange;
  }
  return limo::ConeColour::kUnknown;
}

std::vector<limo::MappedCone> true_cones(const world::Track& track) {
  std::vector<limo::MappedCone> out;
  for (const world::Cone& c : track.cones) {
    limo::MappedCone m;
    m.xy = c.xy;
    m.colour = colour_of(c.type);
    out.push_back(m);
  }
  return out;
}

ConeMatch match_cones(const std::vector<limo::MappedCone>& estimated, const world::Track& track,
                      const metrics::Trajectory& truth, double visible_range, double match_radius) {
  ConeMatch m;
  m.true_of_estimate.assign(estimated.size(), -1);
  m.visible.assign(track.cones.size(), false);
  for (std::size_t k = 0; k < track.cones.size(); ++k) {
    for (std::size_t i = 0; i < truth.size() && !m.visible[k]; ++i)
      m.visible[k] = (truth.position(i).head<2>() - track.cones[k].xy).norm() <= visible_range;
  }
  struct Pair {
    double d;
    std::size_t e, t;
  };
  std::vector<Pair> pairs;
  for (std::size_t e = 0; e < estimated.size(); ++e) {
    for (std::size_t t = 0; t < track.cones.size(); ++t) {
      const double d = (estimated[e].xy - track.cones[t].xy).norm();
      if (d <= match_radius) pairs.push_back({d, e, t});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.d != b.d ? a.d < b.d : (a.e != b.e ? a.e < b.e : a.t < b.t);
  });
  std::vector<bool> taken(track.cones.size(), false);
  for (const Pair& p : pairs) {
    if (m.true_of_estimate[p.e] >= 0 || taken[p.t]) continue;
    m.true_of_estimate[p.e] = int(p.t);
    taken[p.t] = true;
  }
  return m;
}

Json cones_block(const std::vector<limo::MappedCone>& estimated, const world::Track& track,
                 const ConeMatch& match) {
  std::vector<double> err;
  std::size_t false_cones = 0, right_colour = 0, visible = 0, matched_visible = 0;
  Json confusion = Json::object();  // true colour -> estimated colour -> count
  for (std::size_t e = 0; e < estimated.size(); ++e) {
    const int t = match.true_of_estimate[e];
    if (t < 0) {
      ++false_cones;
      continue;
    }
    const world::Cone& truth = track.cones[std::size_t(t)];
    err.push_back((estimated[e].xy - truth.xy).norm());
    if (estimated[e].colour == colour_of(truth.type)) ++right_colour;
    Json& row = confusion[world::cone_type_name(truth.type)];
    const char* name = limo::cone_colour_name(estimated[e].colour);
    row[name] = (row.is_object() && row.contains(name) ? row[name].get<int>() : 0) + 1;
    if (match.visible[std::size_t(t)]) ++matched_visible;
  }
  for (bool v : match.visible) visible += v ? 1 : 0;
  const auto pct = [&](double q) { return err.empty() ? kNaN : metrics::percentile(err, q); };
  Json j;
  j["pos_err_p50_m"] = json_number(pct(50.0));
  j["pos_err_p95_m"] = json_number(pct(95.0));
  j["recall"] = json_number(visible > 0 ? double(matched_visible) / double(visible) : kNaN);
  j["false_cones"] = false_cones;
  j["colour_accuracy"] =
      json_number(err.empty() ? kNaN : double(right_colour) / double(err.size()));
  j["estimated"] = estimated.size();
  j["visible"] = visible;
  j["matched"] = err.size();
  j["confusion"] = confusion;
  return j;
}

void write_cones_eufs_csv(const std::filesystem::path& path,
                          const std::vector<limo::MappedCone>& cones, const world::Pose2d& start) {
  std::ofstream out = open_text(path);
  out << "tag,x,y,direction,x_variance,y_variance,xy_covariance\n";
  out << "car_start," << start.xy.x() << "," << start.xy.y() << "," << start.yaw << ",0,0,0\n";
  for (limo::ConeColour c :
       {limo::ConeColour::kBlue, limo::ConeColour::kYellow, limo::ConeColour::kOrange,
        limo::ConeColour::kBigOrange, limo::ConeColour::kUnknown}) {
    for (const Eigen::Vector2d& xy : chained(cones, c, start))
      out << limo::cone_colour_name(c) << "," << xy.x() << "," << xy.y() << ",0,0,0,0\n";
  }
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

void write_cones_fssim_yaml(const std::filesystem::path& path,
                            const std::vector<limo::MappedCone>& cones,
                            const world::Pose2d& start) {
  std::ofstream out = open_text(path);
  out << "# cone map of a limo-velo-sim run (FSSIM track format, world frame, m)\n";
  const std::pair<const char*, limo::ConeColour> lists[] = {
      {"cones_left", limo::ConeColour::kBlue},
      {"cones_right", limo::ConeColour::kYellow},
      {"cones_orange", limo::ConeColour::kOrange},
      {"cones_orange_big", limo::ConeColour::kBigOrange},
      {"cones_unknown", limo::ConeColour::kUnknown}};
  for (const auto& [key, colour] : lists) {
    const std::vector<Eigen::Vector2d> xy = chained(cones, colour, start);
    out << key << ":" << (xy.empty() ? " []" : "") << "\n";
    for (const Eigen::Vector2d& p : xy) out << "  - [" << p.x() << ", " << p.y() << "]\n";
  }
  out << "starting_pose_front_wing: [" << start.xy.x() << ", " << start.xy.y() << ", " << start.yaw
      << "]\n";
  if (!out) throw std::runtime_error(path.string() + ": write failed");
}

void write_map_product(const std::filesystem::path& dir,
                       const std::vector<limo::FusedMap::Point>& fused,
                       const std::vector<limo::MappedCone>& cones, const world::Pose2d& start) {
  std::vector<Eigen::Vector3f> xyz;
  xyz.reserve(fused.size());
  for (const limo::FusedMap::Point& q : fused) xyz.push_back(q.p);
  write_ply(dir / "map_fused.ply", xyz);
  write_cones_eufs_csv(dir / "cones.csv", cones, start);
  write_cones_fssim_yaml(dir / "cones.yaml", cones, start);
}

}  // namespace limo::sim::harness
