// Trajectory files: TUM (`t x y z qx qy qz qw`) and KITTI poses (3x4 row-major per line).
#pragma once

#include <iosfwd>
#include <stdexcept>
#include <string>

#include "limo/sim/metrics/trajectory.hpp"

namespace limo::sim::metrics {

/// A malformed trajectory file. what() reads "FILE:LINE: reason" (LINE omitted if not known).
class TrajectoryFileError : public std::runtime_error {
 public:
  TrajectoryFileError(const std::string& file, std::size_t line, const std::string& reason);
  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }  ///< 1-based, 0 if the error is not on one line
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  std::size_t line_;
  std::string reason_;
};

struct TrajectoryReadOptions {
  double unit_tolerance = 5e-3;  ///< max |‖q‖ - 1| (TUM) or max |RᵀR - I| entry (KITTI) accepted;
                                 ///< smaller deviations are normalised away
};

/// TUM format: one pose per line `t x y z qx qy qz qw`, `#` comments and blank lines ignored.
/// `name` is used in error messages.
Trajectory read_tum(std::istream& in, const std::string& name,
                    const TrajectoryReadOptions& options = {});
Trajectory read_tum(const std::string& path, const TrajectoryReadOptions& options = {});

/// KITTI poses: 12 numbers per line, the first 3 rows of T_world_body row-major.
/// Stamps from a times file (one number per line, KITTI `times.txt`) ...
Trajectory read_kitti(const std::string& poses_path, const std::string& times_path,
                      const TrajectoryReadOptions& options = {});
/// ... or at a fixed rate: t_i = t0 + i / rate_hz.
Trajectory read_kitti(const std::string& poses_path, double rate_hz, double t0 = 0.0,
                      const TrajectoryReadOptions& options = {});
Trajectory read_kitti(std::istream& poses, const std::string& name, std::vector<double> stamps,
                      const TrajectoryReadOptions& options = {});

/// Writers: fixed precision (9 decimals), so equal trajectories give equal bytes.
void write_tum(std::ostream& out, const Trajectory& traj);
void write_tum(const std::string& path, const Trajectory& traj);
void write_kitti(std::ostream& out, const Trajectory& traj);
void write_kitti(const std::string& path, const Trajectory& traj);
/// KITTI `times.txt`: one stamp per line.
void write_kitti_times(const std::string& path, const Trajectory& traj);

}  // namespace limo::sim::metrics
