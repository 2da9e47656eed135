# The aggressive run: >= 20 m/s and >= 500 deg/s (from ground truth) in one run.
base: base/spin.yaml
name: aggressive
description: "spin at > 500 deg/s while moving at ~20 m/s on a low-grip patch, HDL-32E"
known_failure: "registration p95 0.13 m > 0.03 m (rel 0.16 %, max err 0.29 m, max yaw err meet theirs): a 0.07 deg pitch error taken in at the launch, and z drifts 0.13 m by the end of the spin"
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: gt.peak_speed_mps, min: 20.0}
  - {metric: gt.peak_yaw_rate_dps, min: 500.0}
  - {metric: error.seed_relative_pct, max: 2.0}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: error.max_yaw_err_deg, max: 3.0}
  - {metric: map.registration_p95_m, max: 0.03}
