// The MuJoCo world: a cone track, the car with its tire model, stepped at the physics rate,
// with ground truth at every step.
//
// Geometry contract for scene consumers (e.g. the Embree LiDAR scene): see scene.hpp.
// In short: static scene = geoms of body 0 (plane/box/cylinder/mesh) in groups 0 and 1;
// car geoms are in group 2; cones are mesh geoms named `cone_<type>_<index>`
// (also available as World::cone_geoms()).
//
// Physics notes (MuJoCo 2.2.2, measured): wheel-ground contacts use condim = 1 (normal
// force only); all tire forces come from our tire model (tire_model.hpp) applied through
// qfrc_applied at the contact patch. Each step: mj_step1 → tire/drive/brake/aero forces
// from the current kinematics (normal loads from the previous step's contact solution) →
// mj_step2. Ground truth is taken after mj_step2, consistent at time `t` of the step start:
// MuJoCo's Euler is semi-implicit (v(t+dt) = v(t) + a dt, then q(t+dt) = q(t) + v(t+dt) dt), so
// the pose moves at v(t) over [t-dt, t] and at v(t+dt) over [t, t+dt]; the rates reported at t
// (velocity, angular velocity, the gyro) are the mean of the two, the central difference of the
// poses. MuJoCo's own gyro sensor reads v(t), the rate of the step before: half a step late.
//
// On a modelled road (SceneOptions.road, road.hpp) the wheels have no MuJoCo contact: each
// tyre is a sphere of free radius wheel_radius + its static deflection, and its normal force is
// a radial spring-damper (CarParams.tyre_vertical_stiffness / _damping) on its penetration of
// the road surface, along the normal from the closest road point to the wheel centre; the tire
// forces act in the road's tangent plane at that point. MuJoCo 2.2.2's own sphere-height-field
// contact was measured first and not used (docs/realism-results.md): up to 10 contacts per
// sphere, contact lost in 17 % of the steps on a flat height field, ~0.14 ms a sphere per
// step; and its soft contact is no tyre spring (it prescribes the wheel's acceleration).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "limo/sim/world/car_params.hpp"
#include "limo/sim/world/mujoco_util.hpp"
#include "limo/sim/world/scene.hpp"
#include "limo/sim/world/tire_model.hpp"
#include "limo/sim/world/track.hpp"

namespace limo::sim::world {

/// Driver inputs, held until changed.
struct CarCommand {
  double steer = 0.0;     ///< rad, bicycle-model steer angle (> 0 = left), clamped to max_steer
  double throttle = 0.0;  ///< -, 0..1 share of the available drive torque
  double brake = 0.0;     ///< -, 0..1 share of max brake torque
  bool reverse = false;   ///< the drive torque turns the wheels backwards (reverse gear)
  Eigen::Vector3d external_torque_body = Eigen::Vector3d::Zero();  ///< N m, extra torque on
                                                                   ///< the chassis, body frame
                                                                   ///< (scripted yaw impulses)
};

/// Ground truth at one physics step. Frames: W world (z up), B = IMU site, L = LiDAR site.
struct GroundTruthSample {
  double t = 0.0;                                                   ///< s, simulated time
  Eigen::Isometry3d T_world_imu = Eigen::Isometry3d::Identity();    ///< pose of B in W
  Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();  ///< pose of L in W
  Eigen::Vector3d v_world_imu = Eigen::Vector3d::Zero();  ///< m/s, velocity of the IMU site, W
  Eigen::Vector3d w_imu = Eigen::Vector3d::Zero();        ///< rad/s, angular velocity, B frame
  Eigen::Vector3d a_world_imu = Eigen::Vector3d::Zero();  ///< m/s^2, acceleration of the IMU
                                                          ///< site in W (gravity not included)
  Eigen::Vector3d specific_force_imu = Eigen::Vector3d::Zero();  ///< m/s^2, B frame, MuJoCo
                                                                 ///< accelerometer (a - g)
  Eigen::Vector3d gyro_imu = Eigen::Vector3d::Zero();  ///< rad/s, B frame, ideal gyro (= w_imu)
  double speed = 0.0;     ///< m/s, |horizontal velocity| of the chassis
  double yaw_rate = 0.0;  ///< rad/s, world z component of the chassis angular velocity
  double roll = 0.0;      ///< rad, chassis roll (z-y-x Euler)
  double pitch = 0.0;     ///< rad, chassis pitch
  double yaw = 0.0;       ///< rad, chassis yaw
};

/// Per-wheel diagnostics of the last step.
struct WheelState {
  bool in_contact = false;
  double fz = 0.0;                                     ///< N, normal load
  double mu = 0.0;                                     ///< -, surface friction under the wheel
  TireForce force;                                     ///< tire forces and slips
  double omega = 0.0;                                  ///< rad/s, spin rate
  double steer = 0.0;                                  ///< rad, actual road-wheel steer angle
  double suspension = 0.0;                             ///< m, suspension travel (> 0 = bump)
  Eigen::Vector2d patch_xy = Eigen::Vector2d::Zero();  ///< m, contact patch position
  double road_height = 0.0;  ///< m, world z of the contact patch (0 on the ideal plane)
};

/// Planar state of the car in the track frame (for the driver).
struct CarState2d {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();    ///< m, rear axle centre, world
  double yaw = 0.0;                                ///< rad
  Eigen::Vector2d v_xy = Eigen::Vector2d::Zero();  ///< m/s, world velocity of the rear axle centre
  double speed = 0.0;                              ///< m/s
  double yaw_rate = 0.0;                           ///< rad/s
  double t = 0.0;                                  ///< s
};

struct WorldOptions {
  CarParams car;       ///< the car
  SceneOptions scene;  ///< ground friction, surroundings, physics timestep
};

class World {
 public:
  /// Validates the options (CarParams::validate, timestep > 0, friction >= 0) and compiles
  /// the MJCF; throws std::invalid_argument / MujocoError with the reason.
  World(Track track, const WorldOptions& options = {});
  /// Same on a given road (a measured surface, a test shape) instead of the one generated from
  /// options.scene.road, which must be modelled (throws std::invalid_argument otherwise).
  World(Track track, const WorldOptions& options, std::optional<Road> road);
  World(const World&) = delete;  // the actors' paths refer to road_
  World& operator=(const World&) = delete;

  /// One physics step with the current command.
  void step();
  /// Steps until time t (>= now).
  void step_until(double t);

  /// Throws std::invalid_argument on non-finite values.
  void set_command(const CarCommand& command);
  const CarCommand& command() const { return command_; }

  double time() const;
  double timestep() const;
  const GroundTruthSample& ground_truth() const { return gt_; }  ///< of the last step
  CarState2d car_state() const;
  const std::array<WheelState, 4>& wheels() const { return wheels_; }

  const Track& track() const { return track_; }
  const WorldOptions& options() const { return options_; }
  /// The road (the plane z = 0 unless options().scene.road is modelled).
  const Road& road() const { return road_; }
  const std::string& mjcf() const { return mjcf_; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }

  /// Geom id and type of every cone (index = Track::cones index).
  struct ConeGeom {
    int geom_id = -1;
    ConeType type = ConeType::kBlue;
  };
  const std::vector<ConeGeom>& cone_geoms() const { return cone_geoms_; }
  /// The moving actors' scripted paths (options().scene.actors); their mocap bodies follow them.
  const ActorPaths& actors() const { return actors_; }

  /// Mounts as transforms of the chassis frame (T_chassis_imu, T_chassis_lidar) and
  /// the IMU-to-LiDAR extrinsic T_imu_lidar (exact, from the model).
  Eigen::Isometry3d T_imu_lidar() const;

 private:
  void apply_forces();
  void apply_tire_force(int wheel);
  void apply_road_tire_force(int wheel);
  /// The wheel's joint state (spin, suspension, steer) into wheels_[wheel], which it returns.
  WheelState& read_wheel_joints(int wheel);
  /// The tire model's force in the contact plane spanned by fwd and lat (unit) at the wheel's
  /// normal load and friction (wheels_[wheel].force, .mu); returns the hub's forward speed.
  double tire_force_in_plane(int wheel, const Eigen::Vector3d& fwd, const Eigen::Vector3d& lat,
                             const Eigen::Vector3d& v_hub);
  void apply_drivetrain_vibration();
  void record_contacts();
  void record_ground_truth(double t);
  void check_health() const;

  Track track_;
  WorldOptions options_;
  Road road_;
  std::string mjcf_;
  ModelPtr model_;
  DataPtr data_;
  CarCommand command_;
  GroundTruthSample gt_;
  std::array<WheelState, 4> wheels_{};
  std::vector<ConeGeom> cone_geoms_;
  ActorPaths actors_;
  std::vector<int> actor_mocap_;  ///< mocap index of each actor's body

  // Ids resolved once.
  int chassis_body_ = -1, imu_site_ = -1, lidar_site_ = -1;
  int acc_adr_ = -1;
  std::vector<mjtNum> jac_lin_, jac_ang_;  ///< 3 x nv site Jacobians (ground-truth rates)
  std::array<int, 4> wheel_body_{}, wheel_geom_{}, wheel_dof_{}, upright_body_{}, susp_qpos_{};
  std::array<int, 2> steer_act_{};
  std::array<int, 2> steer_qpos_{};
  int ground_geom_ = -1;
  std::array<double, 4> fz_prev_{};  ///< N, normal load per wheel from the last solve
  std::array<int, 4> spin_qpos_{};
  std::array<double, 4> tyre_free_radius_{};  ///< m, road model: unloaded tyre radius
  std::array<double, 4> wheel_spin_mass_{};   ///< kg, the wheel bodies (their unbalance)
};

}  // namespace limo::sim::world
