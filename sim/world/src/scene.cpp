#include "limo/sim/world/scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>

namespace limo::sim::world {

namespace {

constexpr double kPi = std::numbers::pi;

// Official FS cone sizes (FS Handbook, DV cones): base plate x height.
constexpr double kSmallBase = 0.228, kSmallHeight = 0.325;
constexpr double kBigBase = 0.285, kBigHeight = 0.505;

std::string vec(std::initializer_list<double> v) {
  std::ostringstream os;
  os << std::setprecision(9);
  bool first = true;
  for (double x : v) {
    if (!first) os << ' ';
    os << x;
    first = false;
  }
  return os.str();
}

std::string quat_attr(const Eigen::Quaterniond& q) {
  return vec({q.w(), q.x(), q.y(), q.z()});
}

Eigen::Quaterniond rpy_quat(const Eigen::Vector3d& rpy) {
  return Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
}

const char* cone_rgba(ConeType t) {
  switch (t) {
    case ConeType::kBlue:
      return "0.1 0.25 0.9 1";
    case ConeType::kYellow:
      return "0.95 0.85 0.1 1";
    case ConeType::kOrange:
      return "1 0.45 0.05 1";
    case ConeType::kBigOrange:
      return "1 0.35 0.0 1";
  }
  return "1 1 1 1";
}

void write_mesh_asset(std::ostringstream& os, const char* name, bool big) {
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> f;
  cone_mesh(big, v, f);
  os << "    <mesh name=\"" << name << "\" vertex=\"";
  for (const auto& p : v) os << p.x() << ' ' << p.y() << ' ' << p.z() << ' ';
  os << "\" face=\"";
  for (const auto& t : f) os << t.x() << ' ' << t.y() << ' ' << t.z() << ' ';
  os << "\"/>\n";
}

/// Shell, front wing and tyre sizes of write_car (car_footprint mirrors them; the scene test
/// checks the two against the compiled model).
constexpr double kShellRearOverhang = 0.25, kShellHalfWidth = 0.32;
constexpr double kWingDepth = 0.24, kWingHalfWidth = 0.7;

/// The IMU site, bolted to the chassis or on its isolator body (six spring-damper joints, the
/// springs preloaded so that the mount sits at q = 0 under gravity with the car level).
void write_imu(std::ostringstream& os, const CarParams& c) {
  const Mount& mount = c.imu_mount;
  const ImuIsolator& iso = c.imu_isolator;
  if (!iso.enabled) {
    os << "      <site name=\"" << CarNames::kImuSite << "\" pos=\""
       << vec({mount.xyz.x(), mount.xyz.y(), mount.xyz.z()}) << "\" quat=\""
       << quat_attr(rpy_quat(mount.rpy)) << "\" size=\"0.02\"/>\n";
    return;
  }
  const double w = 2.0 * kPi * iso.natural_frequency;
  const double inertia = iso.mass * iso.size * iso.size / 6.0;  // a cube about its centre
  const Eigen::Quaterniond q = rpy_quat(mount.rpy);
  // Weight in the mount's frame, carried by the translational springs at q = 0.
  const Eigen::Vector3d support = q.conjugate() * Eigen::Vector3d(0, 0, iso.mass * 9.81);
  os << "      <body name=\"" << CarNames::kImuMount << "\" pos=\""
     << vec({mount.xyz.x(), mount.xyz.y(), mount.xyz.z()}) << "\" quat=\"" << quat_attr(q)
     << "\">\n";
  const char* axes[3] = {"1 0 0", "0 1 0", "0 0 1"};
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const double stiffness = iso.mass * w * w;
    os << "        <joint name=\"imu_iso_" << names[k] << "\" type=\"slide\" axis=\"" << axes[k]
       << "\" stiffness=\"" << stiffness << "\" damping=\""
       << 2.0 * iso.damping_ratio * iso.mass * w << "\" springref=\"" << support[k] / stiffness
       << "\"/>\n";
  }
  for (int k = 0; k < 3; ++k) {
    os << "        <joint name=\"imu_iso_r" << names[k] << "\" type=\"hinge\" axis=\"" << axes[k]
       << "\" stiffness=\"" << inertia * w * w << "\" damping=\""
       << 2.0 * iso.damping_ratio * inertia * w << "\"/>\n";
  }
  os << "        <inertial pos=\"0 0 0\" mass=\"" << iso.mass << "\" diaginertia=\""
     << vec({inertia, inertia, inertia}) << "\"/>\n"
     << "        <site name=\"" << CarNames::kImuSite << "\" pos=\"0 0 0\" size=\"0.02\"/>\n"
     << "      </body>\n";
}

/// World xy of the four wheel centres at the start pose (index order of CarNames::kWheel).
std::array<Eigen::Vector2d, 4> start_wheel_xy(const Track& track, const CarParams& c) {
  const double yaw = track.start.yaw;
  const Eigen::Vector2d dir(std::cos(yaw), std::sin(yaw)), left(-dir.y(), dir.x());
  const Eigen::Vector2d p0 = track.start.xy - c.front_wing_x * dir;
  return {p0 + c.wheelbase * dir + c.track_front / 2 * left,
          p0 + c.wheelbase * dir - c.track_front / 2 * left, p0 + c.track_rear / 2 * left,
          p0 - c.track_rear / 2 * left};
}

void write_car(std::ostringstream& os, const Track& track, const CarParams& c, double z0) {
  const double yaw = track.start.yaw;
  const Eigen::Vector2d dir(std::cos(yaw), std::sin(yaw));
  const Eigen::Vector2d p0 = track.start.xy - c.front_wing_x * dir;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  const double r = c.wheel_radius;
  const double g = 9.81;
  const double cog_z = c.cog_height;
  os << "    <body name=\"" << CarNames::kChassis << "\" pos=\"" << vec({p0.x(), p0.y(), z0})
     << "\" quat=\"" << quat_attr(q) << "\">\n"
     << "      <freejoint name=\"chassis_free\"/>\n"
     << "      <inertial pos=\"" << vec({c.cog_to_rear, 0, cog_z}) << "\" mass=\"" << c.chassis_mass
     << "\" diaginertia=\""
     << vec({c.chassis_inertia.x(), c.chassis_inertia.y(), c.chassis_inertia.z()}) << "\"/>\n";
  // Chassis shell (collides with ground and barriers only, e.g. when rolled over).
  const double len = c.front_wing_x + kShellRearOverhang;
  os << "      <geom name=\"chassis_shell\" type=\"box\" group=\"2\" contype=\"0\" "
        "conaffinity=\"0\" condim=\"3\" friction=\"0.8 0.005 0.0001\" size=\""
     << vec({len / 2, kShellHalfWidth, 0.16}) << "\" pos=\""
     << vec({len / 2 - kShellRearOverhang, 0, 0.33}) << "\" rgba=\"0.8 0.1 0.1 1\" mass=\"0\"/>\n"
     << "      <geom name=\"front_wing\" type=\"box\" group=\"2\" contype=\"0\" "
        "conaffinity=\"0\" size=\""
     << vec({kWingDepth / 2, kWingHalfWidth, 0.03}) << "\" pos=\""
     << vec({c.front_wing_x - kWingDepth / 2, 0, 0.08})
     << "\" rgba=\"0.1 0.1 0.1 1\" mass=\"0\"/>\n"
     << "      <geom name=\"rear_wing\" type=\"box\" group=\"2\" contype=\"0\" conaffinity=\"0\" "
        "size=\""
     << vec({0.15, 0.55, 0.02}) << "\" pos=\"" << vec({-0.25, 0, 1.0})
     << "\" rgba=\"0.1 0.1 0.1 1\" mass=\"0\"/>\n";
  write_imu(os, c);
  os << "      <site name=\"" << CarNames::kLidarSite << "\" pos=\""
     << vec({c.lidar_mount.xyz.x(), c.lidar_mount.xyz.y(), c.lidar_mount.xyz.z()}) << "\" quat=\""
     << quat_attr(rpy_quat(c.lidar_mount.rpy)) << "\" size=\"0.03\"/>\n";
  // Corners: suspension slide (spring preloaded so that q = 0 at static load).
  const double half_tf = c.track_front / 2, half_tr = c.track_rear / 2;
  const double xs[4] = {c.wheelbase, c.wheelbase, 0.0, 0.0};
  const double ys[4] = {half_tf, -half_tf, half_tr, -half_tr};
  const char* tag[4] = {"fl", "fr", "rl", "rr"};
  for (int i = 0; i < 4; ++i) {
    const bool front = i < 2;
    const double sprung_load =
        (front ? c.static_load_front() : c.static_load_rear()) - c.wheel_mass * g;
    const double springref = -sprung_load / c.spring_stiffness;
    os << "      <body name=\"susp_" << tag[i] << "\" pos=\"" << vec({xs[i], ys[i], r}) << "\">\n"
       << "        <joint name=\"susp_" << tag[i] << "\" type=\"slide\" axis=\"0 0 1\" "
       << "stiffness=\"" << c.spring_stiffness << "\" damping=\"" << c.damping << "\" springref=\""
       << springref << "\" range=\"" << vec({-c.suspension_travel, c.suspension_travel}) << "\"/>\n"
       << "        <inertial pos=\"0 0 0\" mass=\"" << 0.3 * c.wheel_mass
       << "\" diaginertia=\"0.05 0.05 0.05\"/>\n";
    std::string indent = "        ";
    if (front) {
      os << "        <body name=\"upright_" << tag[i] << "\">\n"
         << "          <joint name=\"steer_" << tag[i] << "\" type=\"hinge\" axis=\"0 0 1\" "
         << "damping=\"" << c.steer_damping << "\" range=\"" << vec({-0.7, 0.7}) << "\"/>\n"
         << "          <inertial pos=\"0 0 0\" mass=\"" << 0.1 * c.wheel_mass
         << "\" diaginertia=\"0.05 0.05 0.05\"/>\n";
      indent = "          ";
    }
    os << indent << "<body name=\"" << CarNames::kWheel[i] << "\">\n"
       << indent << "  <joint name=\"spin_" << tag[i]
       << "\" type=\"hinge\" axis=\"0 1 0\" armature=\"" << c.drivetrain_inertia << "\"/>\n"
       << indent << "  <inertial pos=\"0 0 0\" mass=\"" << (front ? 0.6 : 0.7) * c.wheel_mass
       << "\" diaginertia=\""
       << vec({0.6 * c.wheel_spin_inertia, c.wheel_spin_inertia, 0.6 * c.wheel_spin_inertia})
       << "\"/>\n"
       << indent << "  <geom name=\"" << CarNames::kWheel[i] << "\" type=\"sphere\" size=\"" << r
       << "\" group=\"2\" contype=\"0\" conaffinity=\"0\" condim=\"1\" rgba=\"0 0 0 0\" "
          "mass=\"0\"/>\n"
       << indent << "  <geom name=\"tyre_" << tag[i] << "\" type=\"cylinder\" size=\""
       << vec({r, c.wheel_width / 2})
       << "\" zaxis=\"0 1 0\" group=\"2\" contype=\"0\" "
          "conaffinity=\"0\" rgba=\"0.12 0.12 0.12 1\" mass=\"0\"/>\n"
       << indent << "</body>\n";
    if (front) os << "        </body>\n";
    os << "      </body>\n";
  }
  os << "    </body>\n";
}

void write_surroundings(std::ostringstream& os, const Track& track, const SurroundingsOptions& s,
                        std::vector<std::string>& obstacles) {
  if (!s.enabled || track.cones.empty()) return;
  Eigen::Vector2d lo = track.cones.front().xy, hi = lo;
  for (const auto& c : track.cones) lo = lo.cwiseMin(c.xy), hi = hi.cwiseMax(c.xy);
  lo.array() -= s.margin;
  hi.array() += s.margin;
  const double h = 0.8, th = 0.3, seg = 8.0;
  int n = 0;
  if (s.barriers) {
    auto wall = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      const double L = (b - a).norm();
      const int k = std::max(1, int(std::ceil(L / seg)));
      const Eigen::Vector2d d = (b - a) / L;
      const double yaw = std::atan2(d.y(), d.x());
      for (int i = 0; i < k; ++i) {
        const Eigen::Vector2d m = a + (b - a) * ((i + 0.5) / k);
        obstacles.push_back("barrier_" + std::to_string(n));
        os << "    <geom name=\"barrier_" << n++ << "\" type=\"box\" group=\"0\" contype=\"0\" "
           << "conaffinity=\"0\" condim=\"1\" size=\"" << vec({L / k / 2 - 0.02, th / 2, h / 2})
           << "\" pos=\"" << vec({m.x(), m.y(), h / 2}) << "\" euler=\"" << vec({0, 0, yaw})
           << "\" rgba=\"0.7 0.7 0.68 1\"/>\n";
      }
    };
    wall({lo.x(), lo.y()}, {hi.x(), lo.y()});
    wall({hi.x(), lo.y()}, {hi.x(), hi.y()});
    wall({hi.x(), hi.y()}, {lo.x(), hi.y()});
    wall({lo.x(), hi.y()}, {lo.x(), lo.y()});
  }
  if (s.tyre_walls) {
    int t = 0;
    for (const Eigen::Vector2d& corner :
         {Eigen::Vector2d(lo.x(), lo.y()), Eigen::Vector2d(hi.x(), lo.y()),
          Eigen::Vector2d(hi.x(), hi.y()), Eigen::Vector2d(lo.x(), hi.y())}) {
      const Eigen::Vector2d in = ((lo + hi) / 2 - corner).normalized();
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector2d p = corner + in * (1.5 + 0.65 * i);
        obstacles.push_back("tyrewall_" + std::to_string(t));
        os << "    <geom name=\"tyrewall_" << t++ << "\" type=\"cylinder\" group=\"0\" "
           << "contype=\"0\" conaffinity=\"0\" condim=\"1\" size=\"0.32 0.45\" pos=\""
           << vec({p.x(), p.y(), 0.45}) << "\" rgba=\"0.08 0.08 0.08 1\"/>\n";
      }
    }
  }
  if (s.buildings) {
    std::mt19937 rng(s.seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int b = 0; b < 6; ++b) {
      const double sx = 6 + 10 * u(rng), sy = 6 + 10 * u(rng), sz = 3 + 6 * u(rng);
      const double t = u(rng);
      const int side = b % 4;
      const double out = 15 + 15 * u(rng);
      Eigen::Vector2d p;
      if (side == 0) p = {lo.x() + t * (hi.x() - lo.x()), lo.y() - out};
      if (side == 1) p = {hi.x() + out, lo.y() + t * (hi.y() - lo.y())};
      if (side == 2) p = {lo.x() + t * (hi.x() - lo.x()), hi.y() + out};
      if (side == 3) p = {lo.x() - out, lo.y() + t * (hi.y() - lo.y())};
      obstacles.push_back("building_" + std::to_string(b));
      os << "    <geom name=\"building_" << b << "\" type=\"box\" group=\"0\" contype=\"0\" "
         << "conaffinity=\"0\" condim=\"1\" size=\"" << vec({sx / 2, sy / 2, sz / 2}) << "\" pos=\""
         << vec({p.x(), p.y(), sz / 2}) << "\" euler=\"" << vec({0, 0, u(rng) * kPi})
         << "\" rgba=\"0.55 0.5 0.45 1\"/>\n";
    }
  }
}

}  // namespace

FrictionPatch FrictionPatch::rectangle(const Eigen::Vector2d& min_xy, const Eigen::Vector2d& max_xy,
                                       double mu) {
  FrictionPatch p;
  p.polygon = {min_xy, {max_xy.x(), min_xy.y()}, max_xy, {min_xy.x(), max_xy.y()}};
  p.mu = mu;
  return p;
}

bool FrictionPatch::contains(const Eigen::Vector2d& p) const {
  // Even-odd rule ray crossing.
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const auto& a = polygon[i];
    const auto& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

double GroundFriction::mu_at(const Eigen::Vector2d& p) const {
  double mu = mu_default;
  for (const auto& patch : patches) {
    if (patch.contains(p)) mu = patch.mu;
  }
  return mu;
}

double cone_base_size(ConeType type) {
  return type == ConeType::kBigOrange ? kBigBase : kSmallBase;
}

std::vector<FootprintBox> car_footprint(const CarParams& c) {
  std::vector<FootprintBox> boxes;
  boxes.push_back({{-kShellRearOverhang, -kShellHalfWidth}, {c.front_wing_x, kShellHalfWidth}});
  boxes.push_back(
      {{c.front_wing_x - kWingDepth, -kWingHalfWidth}, {c.front_wing_x, kWingHalfWidth}});
  const double xs[4] = {c.wheelbase, c.wheelbase, 0.0, 0.0};
  const double ys[4] = {c.track_front / 2, -c.track_front / 2, c.track_rear / 2, -c.track_rear / 2};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d half(c.wheel_radius, c.wheel_width / 2);
    const Eigen::Vector2d centre(xs[i], ys[i]);
    boxes.push_back({centre - half, centre + half});
  }
  return boxes;
}

void cone_mesh(bool big, std::vector<Eigen::Vector3f>& v, std::vector<Eigen::Vector3i>& f) {
  v.clear();
  f.clear();
  const float b = float((big ? kBigBase : kSmallBase) / 2);
  const float h = float(big ? kBigHeight : kSmallHeight);
  const float plate = big ? 0.03f : 0.02f;
  const float r0 = 0.82f * b, r1 = big ? 0.030f : 0.025f;
  // Base plate: a closed box, outward-facing triangles (counter-clockwise from outside).
  for (int k = 0; k < 8; ++k) {
    v.emplace_back((k & 1) ? b : -b, (k & 2) ? b : -b, (k & 4) ? plate : 0.f);
  }
  const int box[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                          {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : box) f.emplace_back(t[0], t[1], t[2]);
  // Frustum: bottom ring on the plate, top ring, with both caps.
  const int n = 16, base = int(v.size());
  for (int ring = 0; ring < 2; ++ring) {
    const float r = ring ? r1 : r0, z = ring ? h : plate;
    for (int i = 0; i < n; ++i) {
      const float a = float(2 * kPi * i / n);
      v.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  const int bottom_c = int(v.size());
  v.emplace_back(0.f, 0.f, plate);
  const int top_c = int(v.size());
  v.emplace_back(0.f, 0.f, h);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const int b0 = base + i, b1 = base + j, t0 = base + n + i, t1 = base + n + j;
    f.emplace_back(b0, b1, t1);
    f.emplace_back(b0, t1, t0);
    f.emplace_back(bottom_c, b1, b0);
    f.emplace_back(top_c, t0, t1);
  }
}

// Moving actors as mocap bodies at their t = 0 pose (World moves them every step).
static void write_actors(std::ostream& os, const Track& track, const SceneOptions& o,
                         const Road* road) {
  if (o.actors.empty()) return;
  const ActorPaths paths(o.actors, track, road);
  static constexpr const char* kType[] = {"box", "cylinder", "capsule", "sphere"};
  for (std::size_t i = 0; i < paths.size(); ++i) {
    const Eigen::Isometry3d T = paths.pose(i, 0.0);
    const Eigen::Vector3d p = T.translation();
    os << "    <body name=\"" << actor_body_name(o.actors[i], i) << "\" mocap=\"true\" pos=\""
       << vec({p.x(), p.y(), p.z()}) << "\" quat=\"" << quat_attr(Eigen::Quaterniond(T.linear()))
       << "\">\n"
       << "      <inertial pos=\"0 0 0\" mass=\"1\" diaginertia=\"1 1 1\"/>\n";  // no dynamics
    const std::vector<ActorGeom> geoms = actor_geoms(o.actors[i].kind);
    for (std::size_t k = 0; k < geoms.size(); ++k) {
      const ActorGeom& g = geoms[k];
      os << "      <geom name=\"" << actor_body_name(o.actors[i], i) << "_" << k << "_"
         << g.material << "\" type=\"" << kType[int(g.type)] << "\" group=\"" << kGroupActors
         << "\" contype=\"0\" conaffinity=\"0\" size=\""
         << vec({g.size.x(), g.size.y(), g.size.z()}) << "\" pos=\""
         << vec({g.pos.x(), g.pos.y(), g.pos.z()}) << "\" quat=\"" << quat_attr(g.quat)
         << "\" rgba=\"" << actor_rgba(g.material) << "\"/>\n";
    }
    os << "    </body>\n";
  }
}

std::string build_world_mjcf(const Track& track, const CarParams& car, const SceneOptions& o,
                             const Road* road) {
  if (o.road.modelled() && road == nullptr) {
    throw std::invalid_argument("build_world_mjcf: a modelled road (class " +
                                std::string(road_class_name(o.road.road_class)) +
                                ") needs its generated Road");
  }
  if (!o.road.modelled()) road = nullptr;  // the ideal plane, whatever was passed
  const bool hfield = road != nullptr && road->has_grid();
  std::ostringstream os;
  os << std::setprecision(9);
  os << "<mujoco model=\"limo_world_" << track.name << "\">\n"
     << "  <compiler autolimits=\"true\" angle=\"radian\"/>\n"
     << "  <option timestep=\"" << o.timestep << "\" integrator=\"Euler\"/>\n"
     << "  <size nconmax=\"200\" njmax=\"1000\"/>\n"
     << "  <visual><global offwidth=\"1920\" offheight=\"1080\"/>"
        "<map znear=\"0.01\" zfar=\"2000\"/></visual>\n"
     << "  <asset>\n"
     << "    <texture name=\"grid\" type=\"2d\" builtin=\"checker\" rgb1=\"0.32 0.32 0.34\" "
        "rgb2=\"0.36 0.36 0.38\" width=\"512\" height=\"512\"/>\n"
     << "    <material name=\"asphalt\" texture=\"grid\" texrepeat=\"100 100\"/>\n";
  write_mesh_asset(os, "cone_small", false);
  write_mesh_asset(os, "cone_big", true);
  Eigen::Vector2d grid_lo = Eigen::Vector2d::Zero(), grid_hi = Eigen::Vector2d::Zero();
  std::vector<std::string> frame_names;  // the boxes around the road grid
  if (hfield) {
    const HeightGrid& g = road->grid();
    grid_lo = g.origin;
    grid_hi = g.max_xy();
    const Eigen::Vector2d half = (grid_hi - grid_lo) / 2;
    os << "    <hfield name=\"" << CarNames::kRoadHfield << "\" nrow=\"" << g.rows << "\" ncol=\""
       << g.cols << "\" size=\"" << vec({half.x(), half.y(), g.scale, 0.1}) << "\"/>\n";
  }
  os << "  </asset>\n  <worldbody>\n"
     << "    <light name=\"sun\" directional=\"true\" pos=\"0 0 50\" dir=\"0.3 0.2 -1\"/>\n";
  if (!hfield) {
    os << "    <geom name=\"ground\" type=\"plane\" group=\"0\" condim=\"1\" contype=\"0\" "
          "conaffinity=\"0\" size=\""
       << vec({o.ground_half_size, o.ground_half_size, 0.1}) << "\" material=\"asphalt\"/>\n";
  } else {
    const Eigen::Vector2d mid = (grid_lo + grid_hi) / 2;
    os << "    <geom name=\"ground\" type=\"hfield\" hfield=\"" << CarNames::kRoadHfield
       << "\" group=\"0\" condim=\"1\" contype=\"0\" conaffinity=\"0\" pos=\""
       << vec({mid.x(), mid.y(), road->grid().base}) << "\" material=\"asphalt\"/>\n";
    // The plane z = 0 around the grid, as four boxes (a plane cannot have a hole).
    const double h = o.ground_half_size;
    const double lo_x = std::max(-h, grid_lo.x()), hi_x = std::min(h, grid_hi.x());
    const std::array<std::array<double, 4>, 4> frame{{{-h, h, -h, grid_lo.y()},
                                                      {-h, h, grid_hi.y(), h},
                                                      {-h, lo_x, grid_lo.y(), grid_hi.y()},
                                                      {hi_x, h, grid_lo.y(), grid_hi.y()}}};
    for (std::size_t k = 0; k < frame.size(); ++k) {
      const auto& [x0, x1, y0, y1] = frame[k];
      if (x1 - x0 <= 0 || y1 - y0 <= 0) continue;
      frame_names.push_back("ground_frame_" + std::to_string(k));
      os << "    <geom name=\"ground_frame_" << k << "\" type=\"box\" group=\"0\" condim=\"1\" "
         << "contype=\"0\" conaffinity=\"0\" size=\"" << vec({(x1 - x0) / 2, (y1 - y0) / 2, 0.05})
         << "\" pos=\"" << vec({(x0 + x1) / 2, (y0 + y1) / 2, -0.05})
         << "\" material=\"asphalt\"/>\n";
    }
  }
  if (o.patch_decals && !hfield) {
    for (std::size_t i = 0; i < o.ground.patches.size(); ++i) {
      const auto& poly = o.ground.patches[i].polygon;
      if (poly.empty()) continue;
      Eigen::Vector2d lo = poly.front(), hi = lo;
      for (const auto& p : poly) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      const Eigen::Vector2d c = (lo + hi) / 2, hs = (hi - lo) / 2;
      os << "    <geom name=\"patch_" << i << "\" type=\"box\" group=\"1\" contype=\"0\" "
         << "conaffinity=\"0\" size=\"" << vec({hs.x(), hs.y(), 0.0005}) << "\" pos=\""
         << vec({c.x(), c.y(), 0.0005}) << "\" rgba=\"0.25 0.45 0.75 0.5\"/>\n";
    }
  }
  for (std::size_t i = 0; i < track.cones.size(); ++i) {
    const auto& c = track.cones[i];
    const bool big = c.type == ConeType::kBigOrange;
    const double z = hfield ? road->height_at(c.xy) : 0.0;
    os << "    <geom name=\"cone_" << cone_type_name(c.type) << "_" << i
       << "\" type=\"mesh\" mesh=\"" << (big ? "cone_big" : "cone_small")
       << "\" group=\"1\" contype=\"0\" conaffinity=\"0\" "
       << "pos=\"" << vec({c.xy.x(), c.xy.y(), z}) << "\" rgba=\"" << cone_rgba(c.type) << "\"/>\n";
  }
  std::vector<std::string> obstacles;
  write_surroundings(os, track, o.surroundings, obstacles);
  write_actors(os, track, o, road);
  // On a road the car starts with its wheel centres one rolling radius above the road.
  double z0 = -0.002;
  if (road != nullptr) {
    z0 = 0.0;
    for (const Eigen::Vector2d& w : start_wheel_xy(track, car)) z0 += road->height_at(w) / 4;
  }
  write_car(os, track, car, z0);
  os << "  </worldbody>\n";
  // Explicit contact pairs only (every geom has contype = conaffinity = 0): the broadphase
  // then costs nothing per static geom (measured: 32 -> 12 us per step on FSG).
  os << "  <contact>\n";
  if (road == nullptr) {
    for (const char* wheel : CarNames::kWheel) {
      os << "    <pair geom1=\"" << wheel << "\" geom2=\"ground\" condim=\"1\"/>\n";
    }
  }
  os << "    <pair geom1=\"chassis_shell\" geom2=\"ground\" condim=\"3\"/>\n";
  obstacles.insert(obstacles.end(), frame_names.begin(), frame_names.end());
  for (const auto& name : obstacles) {
    os << "    <pair geom1=\"chassis_shell\" geom2=\"" << name << "\" condim=\"3\"/>\n";
  }
  os << "  </contact>\n";
  os << "  <actuator>\n";
  for (const char* t : {"fl", "fr"}) {
    os << "    <position name=\"steer_" << t << "\" joint=\"steer_" << t << "\" kp=\""
       << car.steer_kp << "\" ctrlrange=\"-0.7 0.7\"/>\n";
  }
  os << "  </actuator>\n  <sensor>\n"
     << "    <accelerometer name=\"" << CarNames::kAccelerometer << "\" site=\""
     << CarNames::kImuSite << "\"/>\n"
     << "  </sensor>\n</mujoco>\n";
  return os.str();
}

void write_road_heights(mjModel* m, const Road& road) {
  if (!road.has_grid()) return;
  const int id = mj_name2id(m, mjOBJ_HFIELD, CarNames::kRoadHfield);
  const HeightGrid& g = road.grid();
  if (id < 0 || m->hfield_nrow[id] != g.rows || m->hfield_ncol[id] != g.cols) {
    throw MujocoError("write_road_heights: the model has no height field 'road' of " +
                      std::to_string(g.rows) + " x " + std::to_string(g.cols));
  }
  std::copy(g.data.begin(), g.data.end(), m->hfield_data + m->hfield_adr[id]);
}

}  // namespace limo::sim::world
