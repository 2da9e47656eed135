# The aggressive run: >= 20 m/s and >= 500 deg/s (from ground truth) in one run.
base: base/spin.yaml
name: aggressive
description: "spin at > 500 deg/s while moving at ~20 m/s on a low-grip patch, HDL-32E"
known_failure: "registration p95 0.039 m > 0.03 m (0.030 / 0.045 m on seeds 2 / 3; rel 0.07 %, max err 0.09 m, max yaw err 0.02 deg meet theirs): the yaw error of the spin is gone since the simulated gyro reads on time (it was 0.2 deg, the map 0.097 m off); left is a drift of ~1.3 cm/s in world y through the 7 s spin (y 0.09 m off at the end), which moves the map sideways"
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: gt.peak_speed_mps, min: 20.0}
  - {metric: gt.peak_yaw_rate_dps, min: 500.0}
  - {metric: error.seed_relative_pct, max: 2.0}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: error.max_yaw_err_deg, max: 3.0}
  - {metric: map.registration_p95_m, max: 0.03}
