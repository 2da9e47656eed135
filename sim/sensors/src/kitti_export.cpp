#include "limo/sim/sensors/kitti_export.hpp"

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <stdexcept>
#include <string>

namespace limo::sim::sensors {

namespace {

std::ofstream open_or_throw(const std::filesystem::path& path,
                            std::ios::openmode mode = std::ios::out) {
  std::ofstream f(path, mode);
  if (!f) throw std::runtime_error("cannot write '" + path.string() + "'");
  f << std::setprecision(9) << std::fixed;
  return f;
}

void write_3x4(std::ostream& out, const Eigen::Isometry3d& T) {
  out << std::scientific << std::setprecision(9);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out << T.matrix()(r, c) << (r == 2 && c == 3 ? "\n" : " ");
  out << std::fixed;
}

std::string scan_name(std::size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu.bin", index);
  return buf;
}

}  // namespace

SweepAssembler::SweepAssembler(double sweep_period, double phase)
    : period_(sweep_period), phase_(phase) {
  if (!(std::isfinite(sweep_period) && sweep_period > 0))
    throw std::invalid_argument("SweepAssembler: sweep_period must be > 0 s");
  if (!std::isfinite(phase)) throw std::invalid_argument("SweepAssembler: phase not finite");
}

std::int64_t SweepAssembler::sweep_of(double t) const {
  return std::int64_t(std::floor((t - phase_) / period_ + 1e-9));
}

std::vector<Sweep> SweepAssembler::push(std::span<const limo::Point> points) {
  std::vector<Sweep> done;
  for (const limo::Point& p : points) {
    if (!std::isfinite(p.t))
      throw std::invalid_argument("SweepAssembler: point with non-finite time");
    if (p.t < last_t_)
      throw std::invalid_argument("SweepAssembler: time goes backwards (" + std::to_string(p.t) +
                                  " < " + std::to_string(last_t_) + ")");
    last_t_ = p.t;
    const std::int64_t k = sweep_of(p.t);
    if (open_ && open_->index != k) {
      done.push_back(std::move(*open_));
      open_.reset();
    }
    if (!open_) {
      open_.emplace();
      open_->index = k;
      open_->t_start = phase_ + double(k) * period_;
      open_->t_end = open_->t_start + period_;
    }
    open_->points.push_back(p);
  }
  return done;
}

std::optional<Sweep> SweepAssembler::flush() {
  std::optional<Sweep> s = std::move(open_);
  open_.reset();
  return s;
}

KittiWriter::KittiWriter(const std::filesystem::path& out_dir) : dir_(out_dir) {
  std::error_code ec;
  for (const char* sub : {"velodyne", "velodyne_t"}) {
    std::filesystem::create_directories(dir_ / sub, ec);
    if (ec)
      throw std::runtime_error("cannot create '" + (dir_ / sub).string() + "': " + ec.message());
  }
  imu_ = open_or_throw(dir_ / "imu.csv");
  imu_ << "t,ax,ay,az,gx,gy,gz\n";
  gt_ = open_or_throw(dir_ / "gt.tum");
  poses_ = open_or_throw(dir_ / "poses.txt");
  times_ = open_or_throw(dir_ / "times.txt");
}

KittiWriter::~KittiWriter() = default;

void KittiWriter::write_calib(const Eigen::Isometry3d& T_imu_lidar, const LidarModel& model) {
  std::ofstream f = open_or_throw(dir_ / "calib.txt");
  f << "# T_imu_lidar: pose of the LiDAR in the IMU frame, 3x4 row-major\n";
  f << "T_imu_lidar: ";
  write_3x4(f, T_imu_lidar);
  f << "lidar_model: " << model.name << "\n";
  f << "beams: " << model.beams() << "\n";
  f << "columns: " << model.columns << "\n";
  f << "rotation_rate_hz: " << model.rotation_rate << "\n";
  f << "vertical_angles_rad:";
  for (double a : model.vertical_angle) f << " " << a;
  f << "\n";
  if (!f) throw std::runtime_error("cannot write '" + (dir_ / "calib.txt").string() + "'");
}

void KittiWriter::write_sweep(const Sweep& sweep, const Eigen::Isometry3d& T_world_lidar_start) {
  std::vector<float> xyzi, xyzt;
  xyzi.reserve(4 * sweep.points.size());
  xyzt.reserve(4 * sweep.points.size());
  for (const limo::Point& p : sweep.points) {
    xyzi.insert(xyzi.end(), {p.x, p.y, p.z, p.intensity / 255.f});
    xyzt.insert(xyzt.end(), {p.x, p.y, p.z, float(p.t - sweep.t_start)});
  }
  const std::string name = scan_name(scans_);
  for (auto [sub, data] : {std::pair{"velodyne", &xyzi}, std::pair{"velodyne_t", &xyzt}}) {
    const auto path = dir_ / sub / name;
    std::ofstream f = open_or_throw(path, std::ios::out | std::ios::binary);
    f.write(reinterpret_cast<const char*>(data->data()),
            std::streamsize(data->size() * sizeof(float)));
    if (!f) throw std::runtime_error("cannot write '" + path.string() + "'");
  }
  if (!T_world_lidar0_) T_world_lidar0_ = T_world_lidar_start;
  write_3x4(poses_, T_world_lidar0_->inverse() * T_world_lidar_start);
  times_ << sweep.t_start << "\n";
  if (!poses_ || !times_)
    throw std::runtime_error("cannot write poses.txt/times.txt in '" + dir_.string() + "'");
  ++scans_;
}

void KittiWriter::write_imu(const limo::ImuSample& s) {
  imu_ << s.t << ',' << s.acc.x() << ',' << s.acc.y() << ',' << s.acc.z() << ',' << s.gyr.x() << ','
       << s.gyr.y() << ',' << s.gyr.z() << '\n';
  if (!imu_) throw std::runtime_error("cannot write '" + (dir_ / "imu.csv").string() + "'");
}

void KittiWriter::write_ground_truth(double t, const Eigen::Isometry3d& T_world_imu) {
  const Eigen::Quaterniond q(T_world_imu.linear());
  const Eigen::Vector3d p = T_world_imu.translation();
  gt_ << t << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x() << ' ' << q.y() << ' '
      << q.z() << ' ' << q.w() << '\n';
  if (!gt_) throw std::runtime_error("cannot write '" + (dir_ / "gt.tum").string() + "'");
}

}  // namespace limo::sim::sensors
