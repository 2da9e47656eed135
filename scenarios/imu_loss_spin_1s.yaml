# Issue #20: 1 s without IMU data from inside the spin, at > 500 deg/s and ~20 m/s (the spin
# runs from 6.9 to 12.1 s above 500 deg/s on seed 1; the loss starts at 7.0 s, while the
# yaw torque pulse (6.8-7.05 s) still speeds the spin up). The thesis claims recovery from short
# IMU loss only without aggressive motion (§6.1.1); the §6.1 sweep loses the spin from 0.5 s.
# Criteria: aggressive's, with the IMU gone for 1 s of it.
base: aggressive.yaml
name: imu_loss_spin_1s
description: "IMU lost for 1 s from inside the > 500 deg/s spin, HDL-32E"
known_failure: >-
  registration p95 0.046 m > 0.03 m (0.081 / 0.019 m on seeds 2 / 3; rel 0.18 %, max err 0.07 m,
  max yaw err meet theirs): the last IMU sample held through the 1 s misses the rest of the
  spin-up and the decay, and the slices deskewed with it put the map off; the LiDAR bridge
  (core.imu.bridge_with_lidar) is worse in max error on every seed (0.20 / 1.15 / 0.39 m;
  registration p95 0.036 / 1.02 / 0.35 m), so it stays off (docs/core-parameters.md)
faults:
  imu_loss: [[7.0, 8.0]]
criteria:
  - {metric: gt.peak_speed_mps, min: 20.0}
  - {metric: gt.peak_yaw_rate_dps, min: 500.0}
  - {metric: inputs.imu_lost_s, min: 0.99}
  - {metric: error.seed_relative_pct, max: 2.0}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: error.max_yaw_err_deg, max: 3.0}
  - {metric: map.registration_p95_m, max: 0.03}
