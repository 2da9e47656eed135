# The aggressive run: >= 20 m/s and >= 500 deg/s (from ground truth) in one run.
base: base/spin.yaml
name: aggressive
description: "spin at > 500 deg/s while moving at ~20 m/s on a low-grip patch, HDL-32E"
known_failure: "through the 588 deg/s spin at 21 m/s: max err 0.502 m > 0.5 m (z drift before and in the spin) and map p95 0.47 m > 0.03 m (rel 0.37 % meets its 2 %)"
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: gt.peak_speed_mps, min: 20.0}
  - {metric: gt.peak_yaw_rate_dps, min: 500.0}
  - {metric: error.seed_relative_pct, max: 2.0}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: error.max_yaw_err_deg, max: 3.0}
  - {metric: map.p95_to_surface_m, max: 0.03}
