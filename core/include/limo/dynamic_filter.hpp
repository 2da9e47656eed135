// DynamicFilter: the points of a rotation processed before they are mapped (seed §5.1.2,
// "Processing before mapping" and "Masking the localization"). Points judged to lie on moving
// objects are kept out of the map, and the cells they fall in are masked: the Localizer does not
// use points in a masked cell.
//
// The detector needs no labels. It is a free-space test against the rotations before and after
// the point's own (a point is mapped one rotation after it was taken, so the next rotation has
// been seen by then): a point X is dynamic if, in either of them, the beams just below and above
// X's direction (the two rings whose elevations bracket X's, in the three azimuth cells around
// it) all went past X by more than a margin (or returned nothing: the beam left into the sky), i.e.
// that space was seen empty one rotation before, lag_rotations before (slow walkers), or one
// rotation after. The past rotation catches what moved into view (a car overtaking, a marshal
// stepping out), the next one what moved away (a car driving off ahead, which hides what is behind
// it in the past rotation, so only the future sees through where it was). A ring and azimuth table
// of the newest lag_rotations + 3 rotations' returns (world hit and time; the sensor's origin at
// that time from the pose history) holds what the test reads.
//
// Oracle mode uses Point::label (the simulator's ground truth) instead, to tell the detector's
// errors from the mask's. Memory is bounded: rings x azimuth_bins x (lag + 3) returns of 16 bytes
// (7.4 MB for 32 rings and the defaults), the
// pose history of a few rotations, and the mask's cells of the last mask_seconds.
#pragma once

#include <cstdint>
#include <deque>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Geometry>

#include "limo/params.hpp"
#include "limo/types.hpp"

namespace limo {

/// What the filter did (the label counts are scoring aids: in detect mode they change nothing).
struct DynamicCounters {
  std::uint64_t tested = 0;            ///< points offered to classify()
  std::uint64_t dynamic = 0;           ///< judged dynamic, kept out of the map
  std::uint64_t near_masked = 0;       ///< of those, only for lying next to a masked cell
  std::uint64_t labelled = 0;          ///< offered points with Point::label = kLabelMoving
  std::uint64_t labelled_dynamic = 0;  ///< of those, judged dynamic
  std::uint64_t masked = 0;            ///< points the Localizer did not get (masked cells)
};

class DynamicFilter {
 public:
  /// Throws std::invalid_argument naming the field (dynamic.*) when a value is out of range.
  DynamicFilter(const DynamicParams& params, double sweep_period);

  bool active() const { return params_.mode != DynamicParams::Mode::kOff; }

  /// A localized slice ending at t_end: its points as they came (`raw`, LiDAR frame at each
  /// point's time, times on the IMU clock) and where they are (`world`), and the LiDAR's world
  /// pose at t_end. The slices must come in time order.
  void observe(std::span<const Point> raw, std::span<const Eigen::Vector3d> world,
               const Eigen::Isometry3d& T_world_lidar, double t_end);

  /// The verdict on points about to be mapped (raw[i] at world[i]): true = dynamic. Marks the
  /// mask cells of the dynamic ones.
  std::vector<bool> classify(std::span<const Point> raw, std::span<const Eigen::Vector3d> world);

  /// Whether a world point at time t lies in a masked cell.
  bool masked(const Eigen::Vector3d& world, double t) const;
  /// Counts a point kept from the Localizer (the caller filters).
  void count_masked(std::size_t n) { counters_.masked += n; }

  const DynamicCounters& counters() const { return counters_; }
  const DynamicParams& params() const { return params_; }
  std::size_t mask_cells() const { return mask_.size(); }

 private:
  struct Return {
    Eigen::Vector3f hit = Eigen::Vector3f::Zero();  ///< m, world
    float t = -1e30f;                               ///< s, firing time minus t0_
  };

  Return* cell(int ring, int bin) {
    return &table_[(std::size_t(ring) * std::size_t(params_.azimuth_bins) + std::size_t(bin)) *
                   std::size_t(generations_)];
  }
  const Return* cell(int ring, int bin) const {
    return &table_[(std::size_t(ring) * std::size_t(params_.azimuth_bins) + std::size_t(bin)) *
                   std::size_t(generations_)];
  }
  int bin_of(double x, double y) const;
  /// The slot of (ring, bin) for a return at t: this revolution's if it has one (`same`), else
  /// the oldest.
  Return* slot(int ring, int bin, float t, bool& same);
  /// The history entry at or after t and the fraction of the way to it from the one before;
  /// false outside the history.
  bool bracket(double t, std::size_t& after, double& u) const;
  void grow_rings(int rings);
  /// The LiDAR's world pose at t interpolated in the history, or false outside it.
  bool pose_at(double t, Eigen::Isometry3d& T) const;
  /// Its position only (the beams' origins: no rotation needed).
  bool position_at(double t, Eigen::Vector3d& p) const;
  /// Was X seen empty by the rotation around t_ref?
  bool free_at(const Eigen::Vector3d& X, double t_ref) const;
  std::uint64_t key_of(const Eigen::Vector3d& p) const;
  /// A masked cell among p's and its 26 neighbours.
  bool masked_near(const Eigen::Vector3d& p, double t) const;
  static constexpr std::int64_t kCoarse = 4;  ///< coarse mask cells: 4 x 4 x 4 fine ones

  DynamicParams params_;
  double period_;
  int generations_;  // returns kept per cell: lag_rotations + 3
  double t0_ = 0.0;  // time base of Return::t (the first slice's end)
  bool have_t0_ = false;
  int rings_ = 0;
  std::vector<Return> table_;                   // rings x bins x generations
  std::vector<double> elevation_sum_;           // per ring, rad
  std::vector<std::uint64_t> elevation_count_;  // per ring
  std::vector<float> fired_;                    // per bin: the slice's firing time (-1e30: none)
  std::vector<int> order_;                      // rings by elevation (classify() refreshes it)
  std::vector<double> order_elevation_;         // their mean elevations, rad, ascending
  std::deque<std::pair<double, Eigen::Isometry3d>> poses_;  // slice ends, time order
  std::unordered_map<std::uint64_t, double> mask_;          // cell -> time of its last mark
  std::unordered_map<std::uint64_t, double> coarse_;        // the same, in coarse cells
  double last_purge_ = -1e300;
  DynamicCounters counters_;
};

}  // namespace limo
