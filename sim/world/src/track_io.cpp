#include "limo/sim/world/track_io.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace limo::sim::world {

namespace {

[[noreturn]] void fail(const std::string& path, int line, const std::string& what) {
  std::ostringstream os;
  os << path;
  if (line > 0) os << ":" << line;
  os << ": " << what;
  throw TrackFileError(os.str());
}

std::string stem(const std::string& path) {
  return std::filesystem::path(path).stem().string();
}

bool is_closed(const std::vector<Eigen::Vector2d>& side, double open_gap) {
  return side.size() >= 3 && (side.front() - side.back()).norm() <= open_gap;
}

void build_geometry(Track& track, const std::string& path, bool ordered,
                    const std::vector<Eigen::Vector2d>& left,
                    const std::vector<Eigen::Vector2d>& right, const TrackGeometryParams& params) {
  try {
    if (ordered) {
      track.build(left, right, params);
    } else {
      track.build_from_cones(params);
    }
  } catch (const std::invalid_argument& e) {
    fail(path, 0, e.what());
  }
}

// ------------------------------------------------------------------ FSSIM YAML

std::vector<Eigen::Vector2d> read_points(const YAML::Node& root, const std::string& key,
                                         const std::string& path, bool required) {
  std::vector<Eigen::Vector2d> out;
  const YAML::Node node = root[key];
  if (!node) {
    if (required) fail(path, 0, "missing key '" + key + "'");
    return out;
  }
  if (!node.IsSequence()) fail(path, node.Mark().line + 1, "'" + key + "' is not a list");
  for (const auto& item : node) {
    const int line = item.Mark().line + 1;
    if (!item.IsSequence() || item.size() < 2) {
      fail(path, line, "'" + key + "': each cone must be a list [x, y]");
    }
    Eigen::Vector2d p;
    try {
      p = {item[0].as<double>(), item[1].as<double>()};
    } catch (const YAML::Exception&) {
      fail(path, line, "'" + key + "': coordinates are not numbers");
    }
    if (!p.allFinite()) fail(path, line, "'" + key + "': non-finite coordinate");
    out.push_back(p);
  }
  return out;
}

// ------------------------------------------------------------------ EUFS CSV

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    const auto b = cell.find_first_not_of(" \t\r");
    const auto e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double parse_number(const std::string& cell, const std::string& path, int line,
                    const char* column) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(cell, &used);
  } catch (const std::exception&) {
    fail(path, line, std::string("column '") + column + "': not a number: '" + cell + "'");
  }
  if (used != cell.size()) {
    fail(path, line, std::string("column '") + column + "': not a number: '" + cell + "'");
  }
  if (!std::isfinite(v)) fail(path, line, std::string("column '") + column + "': non-finite");
  return v;
}

}  // namespace

Track load_fssim_yaml(const std::string& path, const TrackGeometryParams& params, double open_gap) {
  if (!std::filesystem::exists(path)) fail(path, 0, "file not found");
  if (std::filesystem::is_directory(path)) fail(path, 0, "is a directory, not a track file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail(path, e.mark.line + 1, std::string("YAML error: ") + e.msg);
  }
  if (!root.IsMap()) fail(path, 0, "not a YAML map of cone lists");
  static const char* kKnown[] = {"cones_left",       "cones_right",   "cones_orange",
                                 "cones_orange_big", "cones_unknown", "starting_pose_front_wing",
                                 "tk_device"};
  for (const auto& kv : root) {
    const auto key = kv.first.as<std::string>();
    if (std::find(std::begin(kKnown), std::end(kKnown), key) == std::end(kKnown)) {
      fail(path, kv.first.Mark().line + 1, "unknown key '" + key + "'");
    }
  }
  Track track;
  track.name = stem(path);
  const auto left = read_points(root, "cones_left", path, true);
  const auto right = read_points(root, "cones_right", path, true);
  const auto orange = read_points(root, "cones_orange", path, false);
  const auto big = read_points(root, "cones_orange_big", path, false);
  for (const auto& p : left) track.cones.push_back({p, ConeType::kBlue});
  for (const auto& p : right) track.cones.push_back({p, ConeType::kYellow});
  for (const auto& p : orange) track.cones.push_back({p, ConeType::kOrange});
  for (const auto& p : big) track.cones.push_back({p, ConeType::kBigOrange});
  track.unknown_cones = read_points(root, "cones_unknown", path, false);
  if (const YAML::Node sp = root["starting_pose_front_wing"]) {
    const int line = sp.Mark().line + 1;
    if (!sp.IsSequence() || sp.size() != 3) {
      fail(path, line, "'starting_pose_front_wing' must be [x, y, yaw]");
    }
    try {
      track.start.xy = {sp[0].as<double>(), sp[1].as<double>()};
      track.start.yaw = sp[2].as<double>();
    } catch (const YAML::Exception&) {
      fail(path, line, "'starting_pose_front_wing': not numbers");
    }
    if (!track.start.xy.allFinite() || !std::isfinite(track.start.yaw)) {
      fail(path, line, "'starting_pose_front_wing': non-finite value");
    }
  }
  if (left.size() < 2 || right.size() < 2) {
    fail(path, 0, "too few cones (need >= 2 in cones_left and cones_right)");
  }
  track.closed = is_closed(left, open_gap) && is_closed(right, open_gap);
  build_geometry(track, path, true, left, right, params);
  return track;
}

Track load_eufs_csv(const std::string& path, const TrackGeometryParams& params, double open_gap) {
  if (std::filesystem::is_directory(path)) fail(path, 0, "is a directory, not a track file");
  std::ifstream in(path);
  if (!in) fail(path, 0, "cannot open file");
  Track track;
  track.name = stem(path);
  std::string line;
  int line_no = 0;
  if (!std::getline(in, line)) fail(path, 1, "empty file (expected header tag,x,y,direction)");
  ++line_no;
  const auto header = split_csv(line);
  if (header.size() < 4 || header[0] != "tag" || header[1] != "x" || header[2] != "y" ||
      header[3] != "direction") {
    fail(path, 1, "header must start with tag,x,y,direction");
  }
  bool have_start = false;
  std::vector<Eigen::Vector2d> blue, yellow;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cells = split_csv(line);
    if (cells.size() < 4) {
      fail(path, line_no,
           "expected at least 4 columns (tag,x,y,direction), got " + std::to_string(cells.size()));
    }
    const std::string& tag = cells[0];
    const Eigen::Vector2d xy(parse_number(cells[1], path, line_no, "x"),
                             parse_number(cells[2], path, line_no, "y"));
    const double direction = parse_number(cells[3], path, line_no, "direction");
    if (tag == "blue") {
      track.cones.push_back({xy, ConeType::kBlue});
    } else if (tag == "yellow") {
      track.cones.push_back({xy, ConeType::kYellow});
    } else if (tag == "orange") {
      track.cones.push_back({xy, ConeType::kOrange});
    } else if (tag == "big_orange") {
      track.cones.push_back({xy, ConeType::kBigOrange});
    } else if (tag == "car_start") {
      if (have_start) fail(path, line_no, "second car_start row");
      track.start = {xy, direction};
      have_start = true;
    } else if (tag == "unknown") {
      track.unknown_cones.push_back(xy);  // a cone map's cone of undetermined colour
    } else if (tag == "midpoint") {
      // Centreline hints: ignored, the centreline is derived from the cones.
    } else {
      fail(path, line_no, "unknown tag '" + tag + "'");
    }
    if (tag == "blue") blue.push_back(xy);
    if (tag == "yellow") yellow.push_back(xy);
  }
  if (blue.size() < 2 || yellow.size() < 2) {
    fail(path, 0, "too few cones (need >= 2 blue and >= 2 yellow)");
  }
  // Closed if the chained boundary returns near its start.
  Track probe = track;
  track.closed = true;
  try {
    probe.closed = false;
    probe.build_from_cones(params);
    const auto& pts = probe.left_boundary().points();
    track.closed = (pts.front() - pts.back()).norm() <= open_gap;
  } catch (const std::invalid_argument& e) {
    fail(path, 0, e.what());
  }
  build_geometry(track, path, false, {}, {}, params);
  return track;
}

Track load_track(const std::string& path, const TrackGeometryParams& params) {
  if (std::filesystem::is_directory(path)) fail(path, 0, "is a directory, not a track file");
  const auto ext = std::filesystem::path(path).extension().string();
  if (ext == ".yaml" || ext == ".yml") return load_fssim_yaml(path, params);
  if (ext == ".csv") return load_eufs_csv(path, params);
  fail(path, 0, "unknown track file extension '" + ext + "' (expected .yaml, .yml or .csv)");
}

}  // namespace limo::sim::world
