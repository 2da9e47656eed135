// A spinning LiDAR whose every ray is cast from the sensor pose at its own firing time.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "limo/sim/sensors/embree_scene.hpp"
#include "limo/sim/sensors/lidar_model.hpp"
#include "limo/sim/sensors/moving_bodies.hpp"
#include "limo/sim/sensors/pose_motion.hpp"
#include "limo/types.hpp"

namespace limo::sim::sensors {

/// Per-point side information, parallel to the points `SpinningLidar::scan` appends
/// (what a driver publishes besides x, y, z: sweep number, column, time from sweep start).
struct PointTag {
  std::int64_t sweep = 0;     ///< revolution index (sweep k starts at phase + k / rate)
  std::uint32_t column = 0;   ///< firing sequence inside the sweep, 0..columns-1
  float time_in_sweep = 0.f;  ///< s, firing time minus the sweep's start time
  std::uint32_t surface = 0;  ///< index into EmbreeScene::surfaces() of what was hit (the
                              ///<    strongest part of the return's footprint)
  bool mixed = false;  ///< the return merges footprint parts on more than one surface (mixed pixel)
  bool moving = false;  ///< what was hit is a moving body (`surface` indexes after the static ones)
};

/// The sensor's real imperfections beyond Gaussian range noise and dropout, switched on here and
/// parametrised by the LidarModel's datasheet facts (divergence, detection range at a stated
/// reflectivity, echo separation). All off = the ideal single-ray sensor of before, byte for byte.
struct LidarEffects {
  /// Rays per beam spread over the divergence footprint (an ellipse of the model's full angles,
  /// in equal-area cells): 1 = a single ray (off), 7, 19 or 37 (centre + hexagonal rings).
  int footprint_rays = 1;
  /// Drop returns whose received power (sum over the footprint of reflectivity cos(i) / r^2 per
  /// ray share) is below the datasheet's: detection_reflectivity / detection_range^2.
  bool detection_threshold = false;
  /// Pulse stretching: the echo is the emitted pulse convolved with the footprint's range
  /// distribution, so its width is sqrt(w_p^2 + s^2) (s the power-weighted range spread inside the
  /// chosen echo, r a tan(i) / 4 on a plane; Wagner et al. 2006, ISPRS J. 60(2), eq. 2-4), and a
  /// time-of-flight detector's jitter grows with the echo's width at a given pulse energy
  /// (Baltsavias 1999, ISPRS J. 54(2-3), sigma_R ~ width / sqrt(SNR)): the range noise becomes
  /// range_noise_sigma * sqrt(1 + s^2 / w_p^2). The pulse's range width w_p (1-sigma) is the
  /// model's echo_separation (its range resolution, the pulse's FWHM in range) / 2.355.
  bool footprint_range_noise = false;
  /// rad, 1-sigma of the head's phase error, drawn per revolution and interpolated linearly in
  /// between (the motor's rotation-rate jitter; the encoder reports the true angle). 0 = off.
  double spin_phase_jitter = 0.0;
  /// Cast the footprint rays only where the footprint can straddle a depth edge: every pixel's
  /// central ray is cast; a pixel whose four neighbours (the nearest columns and beams at least
  /// half the divergence away on either side: the next ones for every datasheet sensor) hit the
  /// same surface within `footprint_plane_tolerance` of its hit's plane (or all miss with it) gets
  /// its footprint rays intersected with that plane analytically; the others cast them all. false:
  /// every pixel casts its whole footprint.
  bool footprint_adaptive = true;
  /// m, distance of a neighbour's hit from the pixel's tangent plane beyond which the footprint is
  /// cast (a surface bending by this much over the pixel spacing bends (w / s)^2 as much over a
  /// footprint of half-width w < s).
  double footprint_plane_tolerance = 0.01;
  bool active() const {
    return footprint_rays > 1 || detection_threshold || footprint_range_noise ||
           spin_phase_jitter > 0;
  }
  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct SpinningLidarConfig {
  std::uint64_t seed = 1;             ///< noise / dropout seed (per column streams derive from it)
  double intensity_range_ref = 10.0;  ///< m, range at which a surface of reflectivity 1 seen
                                      ///<    head-on reads 255 (intensity falls as 1/r^2 beyond)
  int parallel_min_columns = 256;     ///< columns in one scan call from which TBB casts columns in
                                      ///<    parallel (0 = never); 1 ms calls hold ~20 columns
  LidarEffects effects;               ///< footprint, detection threshold, spin jitter (off)
};

/// The footprint pattern: `n` points in the unit disc, centres of equal-area cells (a centre disc
/// and rings of 6, 12, 18 points), n in {1, 7, 19, 37}; throws std::invalid_argument otherwise.
std::vector<Eigen::Vector2d> footprint_pattern(int n);

/// Generates the rays of `model` whose firing times fall in (t_a, t_b], casts each from the
/// LiDAR pose interpolated on SE(3) (slerp + lerp) between the poses at t_a and t_b, and appends
/// one limo::Point per return, in firing-time order. Deterministic for a given seed: the noise
/// of a ray depends only on (seed, global column index, beam), never on how the calls are cut
/// or on threads (calls spanning >= parallel_min_columns columns run them in parallel with TBB
/// and join them in order). The point is range * (beam direction) in the LiDAR frame at its firing
/// time.
class SpinningLidar {
 public:
  SpinningLidar(const EmbreeScene& scene, LidarModel model, SpinningLidarConfig config = {});

  /// Append the returns of the rays fired in (t_a, t_b]; `tags` (optional) gets one PointTag
  /// per appended point. Pass the same double as t_b of one call and t_a of the next: then every
  /// ray is cast exactly once. `scene` must outlive the lidar.
  /// Throws std::invalid_argument if t_b < t_a or a time is not finite.
  void scan(const Eigen::Isometry3d& T_world_lidar_a, double t_a,
            const Eigen::Isometry3d& T_world_lidar_b, double t_b, std::vector<limo::Point>& out,
            std::vector<PointTag>* tags = nullptr) const;

  /// The moving bodies the rays meet too, posed by their own set_motion() before each scan()
  /// (null: none). Their returns carry Point::label = kLabelMoving. Must outlive the lidar.
  void set_moving_bodies(const MovingBodies* moving) { moving_ = moving; }
  /// The surface of a hit's geometry index: the static scene's, then the moving bodies'.
  const SurfaceInfo& surface_info(unsigned id) const;

  const LidarModel& model() const { return model_; }
  const SpinningLidarConfig& config() const { return config_; }

  /// Unit directions of the footprint rays of a beam along `d` (unit, any frame whose z is the
  /// spin axis): d tilted by the pattern point times half the divergence, horizontally (about z)
  /// and vertically (across).
  std::vector<Eigen::Vector3d> footprint_directions(const Eigen::Vector3d& d) const;
  /// rad, the head's phase error at global column g (spin_phase_jitter; 0 when off).
  double phase_error(std::int64_t global_column) const;

  /// Global column index (counted from `phase`) and its firing time.
  std::int64_t column_index(double t) const;
  double column_time(std::int64_t global_column) const;
  /// Sweep index of a time (uses the column grid, robust at boundaries) and its start time.
  std::int64_t sweep_index(double t) const;
  double sweep_start_time(std::int64_t sweep) const;

  /// Rays cast so far (for benchmarks).
  std::uint64_t rays_cast() const { return rays_cast_.load(); }

 private:
  struct Beam {
    std::uint16_t ring;
    double firing_offset;        ///< s
    Eigen::Vector3d direction0;  ///< unit direction in L when the head angle is 0
    /// The footprint's axes at head angle 0: across the scan (z x direction0, normalised) and
    /// direction0 x that; both turn with the head as direction0 does.
    Eigen::Vector3d across0, up0;
  };
  /// The motion over one scan call: poses at both ends, for per-ray interpolation.
  using Motion = PoseMotion;
  struct CentreTable;
  void cast_column(std::int64_t column, const Motion& motion, std::vector<limo::Point>& out,
                   std::vector<PointTag>* tags, const CentreTable* centres) const;
  /// The same with LidarEffects on: footprint rays, echo merging, strongest return, threshold.
  /// Central rays of every beam of a range of columns (adaptive footprint), indexed by ring.
  struct CentreHit {
    Eigen::Vector3f point = Eigen::Vector3f::Zero();   ///< world hit point
    Eigen::Vector3f normal = Eigen::Vector3f::Zero();  ///< unit geometric normal
    float range = -1.f;                                ///< m, < 0: no hit
    unsigned geom = ~0u;
  };
  struct CentreTable {
    std::int64_t g0 = 0, g1 = -1;  ///< columns held
    std::size_t beams = 0;
    std::vector<CentreHit> hits;
    std::vector<Eigen::Isometry3d> poses;  ///< per column, per beam in firing order
    const CentreHit* at(std::int64_t g, int ring) const {
      if (g < g0 || g > g1 || ring < 0 || std::size_t(ring) >= beams) return nullptr;
      return &hits[std::size_t(g - g0) * beams + std::size_t(ring)];
    }
  };
  void cast_column_effects(std::int64_t column, const Motion& motion, std::vector<limo::Point>& out,
                           std::vector<PointTag>* tags, const CentreTable* centres) const;
  /// Fills one column of `table` (all beams, poses clamped to the call's interval).
  void cast_centres(std::int64_t column, const Motion& motion, CentreTable& table) const;
  /// The adaptive rule: can this pixel's footprint straddle a depth edge?
  bool needs_footprint(const CentreTable& table, std::int64_t column, int ring) const;
  /// Column's head cos/sin with the spin phase error.
  Eigen::Vector2d head_cos_sin(std::int64_t column) const;
  /// Footprint ray k of a beam along unit `d` (LiDAR frame), with h, v its scan and cross axes.
  Eigen::Vector3d footprint_direction(const Eigen::Vector3d& d, const Eigen::Vector3d& h,
                                      const Eigen::Vector3d& v, std::size_t k) const;

  const EmbreeScene& scene_;
  const MovingBodies* moving_ = nullptr;
  LidarModel model_;
  SpinningLidarConfig config_;
  std::vector<Beam> firing_order_;             ///< beams sorted by firing offset (then ring)
  std::vector<Eigen::Vector2d> head_cos_sin_;  ///< per column: cos, sin of the signed head angle
  std::vector<Eigen::Vector2d> pattern_;       ///< footprint pattern, scaled to half-angles (rad)
  std::vector<Eigen::Vector2d> pattern_tan_;   ///< tan of pattern_'s angles
  std::vector<double> pattern_inv_norm_;       ///< 1 / |(1, tan x, tan y)|: normalises a ray
  std::vector<int> ring_below_, ring_above_;   ///< per ring: the neighbour down / up (-1: none)
  std::int64_t neighbour_columns_ = 1;         ///< column offset of the horizontal neighbours
  mutable std::atomic<std::uint64_t> rays_cast_{0};
};

}  // namespace limo::sim::sensors
