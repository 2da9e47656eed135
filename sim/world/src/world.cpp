#include "limo/sim/world/world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace limo::sim::world {

namespace {

int require_id(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw MujocoError("world model has no element named '" + name + "'");
  return id;
}

Eigen::Matrix3d rotation(const mjtNum* xmat) {
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = xmat[3 * r + c];
  return R;
}

Eigen::Vector3d vec3(const mjtNum* v) {
  return {v[0], v[1], v[2]};
}

Eigen::Isometry3d site_pose_in_body(const mjModel* m, int site) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const mjtNum* q = m->site_quat + 4 * site;
  T.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
  T.translation() = vec3(m->site_pos + 3 * site);
  return T;
}

constexpr const char* kTag[4] = {"fl", "fr", "rl", "rr"};

}  // namespace

World::World(Track track, const WorldOptions& options) : World(std::move(track), options, {}) {}

World::World(Track track, const WorldOptions& options, std::optional<Road> road)
    : track_(std::move(track)), options_(options) {
  install_mujoco_handlers();
  options_.car.validate();
  if (!(options_.scene.timestep > 0.0 && options_.scene.timestep <= 0.01)) {
    throw std::invalid_argument("SceneOptions.timestep must be in (0, 0.01] s");
  }
  if (!(options_.scene.ground.mu_default >= 0.0)) {
    throw std::invalid_argument("GroundFriction.mu_default must be >= 0");
  }
  for (const auto& p : options_.scene.ground.patches) {
    if (p.polygon.size() < 3 || !(p.mu >= 0.0)) {
      throw std::invalid_argument("FrictionPatch: needs >= 3 vertices and mu >= 0");
    }
  }
  const bool road_model = options_.scene.road.modelled();
  if (road && !road_model) {
    throw std::invalid_argument("World: a given road needs SceneOptions.road.road_class != none");
  }
  if (road) {
    road_ = std::move(*road);
  } else if (road_model) {
    road_ = Road(options_.scene.road, track_);
  }
  mjcf_ = build_world_mjcf(track_, options_.car, options_.scene, road_model ? &road_ : nullptr);
  model_ = load_model_from_string(mjcf_);
  write_road_heights(model_.get(), road_);
  data_ = make_data(model_.get());
  const mjModel* m = model_.get();

  chassis_body_ = require_id(m, mjOBJ_BODY, CarNames::kChassis);
  imu_site_ = require_id(m, mjOBJ_SITE, CarNames::kImuSite);
  lidar_site_ = require_id(m, mjOBJ_SITE, CarNames::kLidarSite);
  acc_adr_ = m->sensor_adr[require_id(m, mjOBJ_SENSOR, CarNames::kAccelerometer)];
  ground_geom_ = require_id(m, mjOBJ_GEOM, "ground");
  for (int i = 0; i < 4; ++i) {
    const std::string tag = kTag[i];
    wheel_body_[i] = require_id(m, mjOBJ_BODY, CarNames::kWheel[i]);
    wheel_geom_[i] = require_id(m, mjOBJ_GEOM, CarNames::kWheel[i]);
    wheel_dof_[i] = m->jnt_dofadr[require_id(m, mjOBJ_JOINT, "spin_" + tag)];
    upright_body_[i] = require_id(m, mjOBJ_BODY, (i < 2 ? "upright_" : "susp_") + tag);
    susp_qpos_[i] = m->jnt_qposadr[require_id(m, mjOBJ_JOINT, "susp_" + tag)];
    spin_qpos_[i] = m->jnt_qposadr[require_id(m, mjOBJ_JOINT, "spin_" + tag)];
    wheel_spin_mass_[i] = m->body_mass[wheel_body_[i]];
  }
  for (int i = 0; i < 2; ++i) {
    steer_act_[i] = require_id(m, mjOBJ_ACTUATOR, std::string("steer_") + kTag[i]);
    steer_qpos_[i] = m->jnt_qposadr[require_id(m, mjOBJ_JOINT, std::string("steer_") + kTag[i])];
  }
  for (std::size_t i = 0; i < track_.cones.size(); ++i) {
    const auto& c = track_.cones[i];
    const std::string name =
        std::string("cone_") + cone_type_name(c.type) + "_" + std::to_string(i);
    cone_geoms_.push_back({require_id(m, mjOBJ_GEOM, name), c.type});
  }
  actors_ = ActorPaths(options_.scene.actors, track_, &road_);
  actor_mocap_ = actor_mocap_ids(m, actors_);
  // Start with the static loads so that the first step already has tire forces.
  const CarParams& car = options_.car;
  fz_prev_ = {car.static_load_front(), car.static_load_front(), car.static_load_rear(),
              car.static_load_rear()};
  // Road model: the tyre's free radius puts its centre at wheel_radius under its static load.
  for (int i = 0; i < 4; ++i) {
    tyre_free_radius_[i] = car.wheel_radius + fz_prev_[i] / car.tyre_vertical_stiffness;
  }
  mj_forward(m, data_.get());
  record_ground_truth(data_->time);
}

void World::set_command(const CarCommand& command) {
  if (!std::isfinite(command.steer) || !std::isfinite(command.throttle) ||
      !std::isfinite(command.brake) || !command.external_torque_body.allFinite()) {
    throw std::invalid_argument("World::set_command: non-finite command");
  }
  command_ = command;
}

double World::time() const {
  return data_->time;
}
double World::timestep() const {
  return model_->opt.timestep;
}

void World::step() {
  const double t = data_->time;
  mj_step1(model_.get(), data_.get());  // kinematics, contacts, velocities at t
  apply_forces();                       // steering, drive/brake, tires, aero, scripted torque
  mj_step2(model_.get(), data_.get());  // constraint solve, sensors at t, integrate to t + dt
  pose_actor_bodies(data_.get(), actor_mocap_, actors_, data_->time);  // actors at t + dt
  record_contacts();
  record_ground_truth(t);
  check_health();
}

void World::step_until(double t) {
  const double dt = timestep();
  while (data_->time + 0.5 * dt < t) step();
}

void World::apply_forces() {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const CarParams& car = options_.car;
  mju_zero(d->qfrc_applied, m->nv);

  // Steering: Ackermann angles for the bicycle steer angle.
  const double delta = std::clamp(command_.steer, -car.max_steer, car.max_steer);
  double steer_l = delta, steer_r = delta;
  if (std::abs(delta) > 1e-6) {
    const double radius = car.wheelbase / std::tan(delta);  // > 0 turning left
    steer_l = std::atan(car.wheelbase / (radius - car.track_front / 2));
    steer_r = std::atan(car.wheelbase / (radius + car.track_front / 2));
  }
  d->ctrl[steer_act_[0]] = steer_l;
  d->ctrl[steer_act_[1]] = steer_r;

  for (int i = 0; i < 4; ++i) {
    if (options_.scene.road.modelled()) {
      apply_road_tire_force(i);
    } else {
      apply_tire_force(i);
    }
  }
  if (car.drivetrain_vibration.enabled) apply_drivetrain_vibration();

  // Drive and brake torques on the wheel hinges (reaction on the chassis via the joint).
  const double throttle = std::clamp(command_.throttle, 0.0, 1.0);
  const double brake = std::clamp(command_.brake, 0.0, 1.0);
  const int n_driven = car.rear_wheel_drive_only ? 2 : 4;
  const double dt = m->opt.timestep;
  for (int i = 0; i < 4; ++i) {
    const double omega = d->qvel[wheel_dof_[i]];
    const bool driven = !car.rear_wheel_drive_only || i >= 2;
    // Traction control / ABS: scale torque down linearly between 1x and 2x the peak slip.
    const double kappa = wheels_[i].force.kappa;
    const double kp = (i < 2 ? car.tire_front : car.tire_rear).kappa_peak;
    // Traction control acts on the slip in the drive's direction (negative in reverse gear).
    const double drive_slip = command_.reverse ? -kappa : kappa;
    const double tc = car.traction_control ? std::clamp(2.0 - drive_slip / kp, 0.0, 1.0) : 1.0;
    const double abs = car.abs ? std::clamp(2.0 + kappa / kp, 0.0, 1.0) : 1.0;
    double torque = 0.0;
    if (driven && throttle > 0) {
      const double power_limited = car.max_power / (n_driven * std::max(std::abs(omega), 1.0));
      const double drive = tc * throttle * std::min(car.max_wheel_torque, power_limited);
      torque += command_.reverse ? -drive : drive;  // reverse gear: the same torque backwards
    }
    if (brake > 0) {
      const double share = i < 2 ? car.brake_bias_front : 1.0 - car.brake_bias_front;
      const double max_brake = abs * brake * car.max_brake_torque * 2.0 * share;
      // At most the torque that would halve the spin in one step: no sign chatter at lock.
      const double inertia = car.wheel_spin_inertia + car.drivetrain_inertia;
      const double stop = 0.5 * inertia * std::abs(omega) / dt;
      torque -= std::copysign(std::min(max_brake, stop), omega);
    }
    d->qfrc_applied[wheel_dof_[i]] += torque;
  }

  // Aerodynamic drag (at the CoG) and downforce (split on the axles), chassis body.
  const Eigen::Matrix3d R = rotation(d->xmat + 9 * chassis_body_);
  const Eigen::Vector3d origin = vec3(d->xpos + 3 * chassis_body_);
  mjtNum vel6[6];
  mj_objectVelocity(m, d, mjOBJ_BODY, chassis_body_, vel6, 0);
  Eigen::Vector3d v(vel6[3], vel6[4], 0.0);
  const double q_dyn = 0.5 * car.air_density * v.squaredNorm();
  Eigen::Vector3d torque0 = Eigen::Vector3d::Zero();
  if (v.norm() > 1e-3) {
    Eigen::Vector3d drag = -car.drag_area * q_dyn * v.normalized();
    Eigen::Vector3d cog = origin + R * Eigen::Vector3d(car.cog_to_rear, 0, car.cog_height);
    mj_applyFT(m, d, drag.data(), torque0.data(), cog.data(), chassis_body_, d->qfrc_applied);
    const double down = car.downforce_area * q_dyn;
    const double front_share = car.cog_to_rear / car.wheelbase;
    for (int axle = 0; axle < 2; ++axle) {
      Eigen::Vector3d f = -(axle == 0 ? front_share : 1.0 - front_share) * down * R.col(2);
      Eigen::Vector3d p = origin + R * Eigen::Vector3d(axle == 0 ? car.wheelbase : 0.0, 0, 0.3);
      mj_applyFT(m, d, f.data(), torque0.data(), p.data(), chassis_body_, d->qfrc_applied);
    }
  }
  // Scripted external torque (e.g. a yaw impulse), given in the chassis frame.
  if (command_.external_torque_body.squaredNorm() > 0) {
    Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    Eigen::Vector3d tw = R * command_.external_torque_body;
    Eigen::Vector3d cog = origin + R * Eigen::Vector3d(car.cog_to_rear, 0, car.cog_height);
    mj_applyFT(m, d, zero.data(), tw.data(), cog.data(), chassis_body_, d->qfrc_applied);
  }
}

WheelState& World::read_wheel_joints(int i) {
  const mjData* d = data_.get();
  WheelState& w = wheels_[i];
  w.omega = d->qvel[wheel_dof_[i]];
  w.suspension = d->qpos[susp_qpos_[i]];
  w.steer = i < 2 ? d->qpos[steer_qpos_[i]] : 0.0;
  return w;
}

double World::tire_force_in_plane(int i, const Eigen::Vector3d& fwd, const Eigen::Vector3d& lat,
                                  const Eigen::Vector3d& v_hub) {
  const CarParams& car = options_.car;
  WheelState& w = wheels_[i];
  w.mu = options_.scene.ground.mu_at(w.patch_xy);
  TireKinematics k;
  k.vx = v_hub.dot(fwd);
  k.vy = v_hub.dot(lat);
  k.omega_r = w.omega * car.wheel_radius;
  w.force = compute_tire_force(k, w.fz, w.mu, i < 2 ? car.tire_front : car.tire_rear);
  return k.vx;
}

void World::apply_tire_force(int i) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const CarParams& car = options_.car;
  WheelState& w = read_wheel_joints(i);

  // Contact with the ground in this step's collision result?
  int contact = -1;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    if ((con.geom1 == wheel_geom_[i] && con.geom2 == ground_geom_) ||
        (con.geom2 == wheel_geom_[i] && con.geom1 == ground_geom_)) {
      contact = c;
      break;
    }
  }
  w.in_contact = contact >= 0;
  if (!w.in_contact) {
    w.fz = 0.0;
    w.force = {};
    return;
  }
  // Wheel heading in the ground plane from the upright (carrier) frame.
  const Eigen::Matrix3d R_up = rotation(d->xmat + 9 * upright_body_[i]);
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d fwd = R_up.col(1).cross(n);
  if (fwd.norm() < 1e-6) return;  // wheel lying flat
  fwd.normalize();
  const Eigen::Vector3d lat = n.cross(fwd);
  mjtNum vel6[6];
  mj_objectVelocity(m, d, mjOBJ_BODY, wheel_body_[i], vel6, 0);
  const Eigen::Vector3d v_hub(vel6[3], vel6[4], vel6[5]);
  const Eigen::Vector3d centre = vec3(d->xpos + 3 * wheel_body_[i]);
  Eigen::Vector3d patch(centre.x(), centre.y(), d->contact[contact].pos[2]);
  w.patch_xy = patch.head<2>();
  w.road_height = patch.z();

  w.fz = std::max(0.0, fz_prev_[i]);
  const double vx = tire_force_in_plane(i, fwd, lat, v_hub);
  const double rolling = -car.rolling_resistance * w.fz * std::tanh(vx / 0.5);
  Eigen::Vector3d f = (w.force.fx + rolling) * fwd + w.force.fy * lat;
  Eigen::Vector3d torque0 = Eigen::Vector3d::Zero();
  mj_applyFT(m, d, f.data(), torque0.data(), patch.data(), wheel_body_[i], d->qfrc_applied);
}

void World::apply_road_tire_force(int i) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const CarParams& car = options_.car;
  WheelState& w = read_wheel_joints(i);

  // The tyre against the road: closest road point to the wheel centre.
  const Eigen::Vector3d centre = vec3(d->xpos + 3 * wheel_body_[i]);
  const RoadContact c = road_.contact(centre, tyre_free_radius_[i]);
  w.in_contact = c.touching;
  if (!w.in_contact) {
    w.fz = 0.0;
    w.force = {};
    return;
  }
  mjtNum vel6[6];
  mj_objectVelocity(m, d, mjOBJ_BODY, wheel_body_[i], vel6, 0);
  const Eigen::Vector3d v_hub(vel6[3], vel6[4], vel6[5]);
  // Radial spring-damper on the penetration; it pushes, never pulls.
  w.fz = tyre_normal_force(c, v_hub, car.tyre_vertical_stiffness, car.tyre_vertical_damping);
  w.patch_xy = c.point.head<2>();
  w.road_height = c.point.z();
  // Wheel heading in the road's tangent plane from the upright (carrier) frame.
  const Eigen::Matrix3d R_up = rotation(d->xmat + 9 * upright_body_[i]);
  const Eigen::Vector3d& n = c.normal;
  Eigen::Vector3d fwd = R_up.col(1).cross(n);
  Eigen::Vector3d f = w.fz * n;
  w.force = {};
  if (fwd.norm() > 1e-6) {
    fwd.normalize();
    const Eigen::Vector3d lat = n.cross(fwd);
    const double vx = tire_force_in_plane(i, fwd, lat, v_hub);
    f += w.force.fx * fwd + w.force.fy * lat;
    // Rolling resistance retards the car, not the wheel's spin: at the hub. (At the patch, as
    // apply_tire_force has it, its torque spins the wheel up until the slip's traction cancels
    // it, and the car then rolls without resistance.)
    Eigen::Vector3d rolling = -car.rolling_resistance * w.fz * std::tanh(vx / 0.5) * fwd;
    Eigen::Vector3d hub = centre, zero = Eigen::Vector3d::Zero();
    mj_applyFT(m, d, rolling.data(), zero.data(), hub.data(), wheel_body_[i], d->qfrc_applied);
  }
  Eigen::Vector3d point = c.point;
  Eigen::Vector3d torque0 = Eigen::Vector3d::Zero();
  mj_applyFT(m, d, f.data(), torque0.data(), point.data(), wheel_body_[i], d->qfrc_applied);
}

void World::apply_drivetrain_vibration() {
  // Rotating unbalances (car_params.hpp, DrivetrainVibration): U omega^2 at the wheel centre,
  // fixed in the rotor. Residual unbalance U = m G / omega_max (ISO 21940-11 grade G).
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const CarParams& car = options_.car;
  const DrivetrainVibration& v = car.drivetrain_vibration;
  const double rotor_omega_max = v.rotor_max_rpm * 2.0 * std::numbers::pi / 60.0;
  const double rotor_u = v.rotor_mass * 1e-3 * v.rotor_balance_grade / rotor_omega_max;
  const double wheel_omega_max = v.wheel_max_speed / car.wheel_radius;
  Eigen::Vector3d torque0 = Eigen::Vector3d::Zero();
  for (int i = 0; i < 4; ++i) {
    const double omega = d->qvel[wheel_dof_[i]];
    const double angle = d->qpos[spin_qpos_[i]];
    const Eigen::Matrix3d R_up = rotation(d->xmat + 9 * upright_body_[i]);
    Eigen::Vector3d centre = vec3(d->xpos + 3 * wheel_body_[i]);
    // A vector turning about the wheel axis (y of the upright) by angle a, phase per corner.
    auto radial = [&](double a) {
      const double p = a + 0.5 * std::numbers::pi * i;
      return Eigen::Vector3d(R_up * Eigen::Vector3d(std::cos(p), 0.0, -std::sin(p)));
    };
    const double wheel_u = wheel_spin_mass_[i] * 1e-3 * v.wheel_balance_grade / wheel_omega_max;
    Eigen::Vector3d f = wheel_u * omega * omega * radial(angle);
    const bool driven = !car.rear_wheel_drive_only || i >= 2;
    if (driven) {
      const double rotor_omega = v.gear_ratio * omega;
      const double f1 = rotor_u * rotor_omega * rotor_omega;
      f += f1 * radial(v.gear_ratio * angle);
      for (const auto& [order, share] : v.rotor_harmonics) {
        f += share * f1 * radial(order * v.gear_ratio * angle);
      }
    }
    mj_applyFT(m, d, f.data(), torque0.data(), centre.data(), wheel_body_[i], d->qfrc_applied);
  }
}

void World::record_contacts() {
  if (options_.scene.road.modelled()) return;  // the tyre model set the loads itself
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  std::array<double, 4> fz{};
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    for (int i = 0; i < 4; ++i) {
      if (con.geom1 == wheel_geom_[i] || con.geom2 == wheel_geom_[i]) {
        mjtNum f6[6];
        mj_contactForce(m, d, c, f6);
        fz[i] += f6[0];
      }
    }
  }
  fz_prev_ = fz;
}

void World::record_ground_truth(double t) {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  GroundTruthSample& g = gt_;
  g.t = t;
  const Eigen::Matrix3d R_imu = rotation(d->site_xmat + 9 * imu_site_);
  g.T_world_imu.linear() = R_imu;
  g.T_world_imu.translation() = vec3(d->site_xpos + 3 * imu_site_);
  g.T_world_lidar.linear() = rotation(d->site_xmat + 9 * lidar_site_);
  g.T_world_lidar.translation() = vec3(d->site_xpos + 3 * lidar_site_);
  // Rates centred on t (see world.hpp): mj_objectVelocity reads cvel, computed in mj_step1 from
  // the velocities at t; qvel already holds those at t + dt, mapped here by the site Jacobian at
  // the kinematics of t (the ones the integrator used to advance the pose).
  mjtNum vel6[6];
  mj_objectVelocity(m, d, mjOBJ_SITE, imu_site_, vel6, 0);
  jac_lin_.resize(3 * static_cast<std::size_t>(m->nv));
  jac_ang_.resize(3 * static_cast<std::size_t>(m->nv));
  mj_jacSite(m, d, jac_lin_.data(), jac_ang_.data(), imu_site_);
  Eigen::Vector3d v_next = Eigen::Vector3d::Zero(), w_next = Eigen::Vector3d::Zero();
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < m->nv; ++j) {
      v_next[r] += jac_lin_[r * m->nv + j] * d->qvel[j];
      w_next[r] += jac_ang_[r * m->nv + j] * d->qvel[j];
    }
  }
  g.v_world_imu = 0.5 * (vec3(vel6 + 3) + v_next);
  g.w_imu = R_imu.transpose() * (0.5 * (vec3(vel6) + w_next));
  // The accelerometer is already centred: qacc(t) = (v(t+dt) - v(t)) / dt is the second
  // difference of the poses. (Its velocity-product terms use v(t): O(|w| |dw/dt| dt r).)
  g.specific_force_imu = vec3(d->sensordata + acc_adr_);
  g.gyro_imu = g.w_imu;
  g.a_world_imu = R_imu * g.specific_force_imu + vec3(m->opt.gravity);
  mjtNum cvel[6];
  mj_objectVelocity(m, d, mjOBJ_BODY, chassis_body_, cvel, 0);
  g.speed = std::hypot(cvel[3], cvel[4]);
  g.yaw_rate = cvel[2];
  const Eigen::Matrix3d R = rotation(d->xmat + 9 * chassis_body_);
  g.yaw = std::atan2(R(1, 0), R(0, 0));
  g.pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  g.roll = std::atan2(R(2, 1), R(2, 2));
}

CarState2d World::car_state() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  CarState2d s;
  s.t = d->time;
  s.xy = Eigen::Vector2d(d->xpos[3 * chassis_body_], d->xpos[3 * chassis_body_ + 1]);
  const Eigen::Matrix3d R = rotation(d->xmat + 9 * chassis_body_);
  s.yaw = std::atan2(R(1, 0), R(0, 0));
  mjtNum vel6[6];
  mj_objectVelocity(m, d, mjOBJ_BODY, chassis_body_, vel6, 0);
  s.v_xy = Eigen::Vector2d(vel6[3], vel6[4]);
  s.speed = s.v_xy.norm();
  s.yaw_rate = vel6[2];
  return s;
}

Eigen::Isometry3d World::T_imu_lidar() const {
  // The IMU site may sit on its isolator body: chain its pose up to the chassis (at q = 0).
  const mjModel* m = model_.get();
  Eigen::Isometry3d T_chassis_imu = site_pose_in_body(m, imu_site_);
  for (int b = m->site_bodyid[imu_site_]; b != chassis_body_; b = m->body_parentid[b]) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const mjtNum* q = m->body_quat + 4 * b;
    T.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
    T.translation() = vec3(m->body_pos + 3 * b);
    T_chassis_imu = T * T_chassis_imu;
  }
  return T_chassis_imu.inverse() * site_pose_in_body(m, lidar_site_);
}

void World::check_health() const {
  const mjData* d = data_.get();
  for (int w : {mjWARN_BADQACC, mjWARN_BADQVEL, mjWARN_BADQPOS}) {
    if (d->warning[w].number > 0) {
      std::ostringstream os;
      os << "World: simulation became unstable at t = " << d->time << " s (MuJoCo warning " << w
         << ", info " << d->warning[w].lastinfo << ")";
      throw MujocoError(os.str());
    }
  }
}

}  // namespace limo::sim::world
