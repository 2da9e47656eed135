#include "limo/recovery.hpp"

#include <algorithm>
#include <vector>

namespace limo {

double DivergenceMonitor::baseline() const {
  if (healthy_.empty()) return 0.0;
  std::vector<double> v(healthy_.begin(), healthy_.end());
  const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

bool DivergenceMonitor::suspect(const LocalizerResult& r) const {
  // A baseline needs a few healthy updates first; a handful of matches says too little.
  if (!r.updated || r.matches < params_.min_matches) return false;
  if (healthy_.size() < 5) return false;
  return r.residual_rms > params_.residual_floor &&
         r.residual_rms > params_.residual_factor * baseline();
}

DivergenceMonitor::Verdict DivergenceMonitor::observe(double t, double dt, bool saturated,
                                                      const LocalizerResult& result,
                                                      double velocity_std) {
  Verdict v;
  if (!params_.enabled) return v;
  const bool bad = params_.suspect_updates > 0 && suspect(result);
  suspect_run_ = bad ? suspect_run_ + 1 : (result.updated ? 0 : suspect_run_);
  if (bad) healthy_run_ = 0;
  const bool diverged = params_.suspect_updates > 0 && suspect_run_ >= params_.suspect_updates;
  if (saturated || diverged) {
    if (!disturbed_) {
      disturbed_ = true;
      v.onset = true;
      // The onset is where the first sign was: the first suspect slice of the run.
      onset_ = saturated ? t - dt : t - dt * double(std::max(1, suspect_run_));
      ++counters_.events;
      counters_.saturation_events += saturated;
      if (counters_.first_onset_t < 0.0) counters_.first_onset_t = onset_;
    }
    v.reset = true;
    ++counters_.resets;
    healthy_run_ = 0;
    if (diverged) suspect_run_ = 0;  // the next reset only after as many suspect updates again
  } else if (result.updated && !bad) {
    if (disturbed_) {
      // Settled: the registrations have re-estimated the velocity, update after update.
      healthy_run_ = velocity_std <= params_.settle_vel_std ? healthy_run_ + 1 : 0;
      if (healthy_run_ >= params_.settle_updates) {
        disturbed_ = false;
        ++counters_.recovered;
        counters_.last_recovered_t = t;
      }
    } else if (params_.suspect_updates > 0) {  // the residual test's baseline
      healthy_.push_back(result.residual_rms);
      while (int(healthy_.size()) > params_.baseline_updates) healthy_.pop_front();
    }
  }
  v.disturbed = disturbed_ || v.reset;
  if (v.disturbed) {
    ++counters_.disturbed_slices;
    counters_.disturbed_s += dt;
  }
  return v;
}

void reset_for_recovery(State& x, Covariance& P, const RecoveryParams& params,
                        const Eigen::Vector3d& bias_gyr, const Eigen::Vector3d& bias_acc,
                        const Eigen::Matrix<double, 6, 6>& P_bias) {
  // Rotation, position, velocity and both biases are blocks 0..14 of the error state.
  constexpr int kReset = kBiasAcc + 3;
  static_assert(kRot == 0 && kPos == 3 && kVel == 6 && kBiasGyr == 9 && kBiasAcc == 12);
  const Eigen::Matrix<double, kReset, 1> diag = P.diagonal().head<kReset>();
  P.topRows<kReset>().setZero();
  P.leftCols<kReset>().setZero();
  for (int i = 0; i < 3; ++i) {
    P(kRot + i, kRot + i) = diag[kRot + i] + params.rot_std * params.rot_std;
    P(kPos + i, kPos + i) = diag[kPos + i] + params.pos_std * params.pos_std;
    P(kVel + i, kVel + i) = std::max(diag[kVel + i], params.vel_std * params.vel_std);
  }
  P.block<6, 6>(kBiasGyr, kBiasGyr) = P_bias;
  x.bias_gyr = bias_gyr;
  x.bias_acc = bias_acc;
}

}  // namespace limo
