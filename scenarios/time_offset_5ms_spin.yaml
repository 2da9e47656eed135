# The aggressive run (>= 20 m/s and >= 500 deg/s) with the LiDAR's clock 5 ms late against the
# IMU's, the LiDAR-IMU time offset estimated online from a zero prior. Trusting the stamps
# instead: 3.5 % incremental error, 3.9 m max error (at 588 deg/s, 5 ms is 2.9 deg of heading).
base: base/spin.yaml
name: time_offset_5ms_spin
description: "aggressive spin with the LiDAR clock 5 ms late, time offset estimated online"
# Passes on seeds 1 and 2 since the map keeps each voxel's first point (core.mapper.voxel_keep):
# registration p95 0.012 / 0.010 m (it was 0.045 / 0.027 m); seed 3 still fails it, 0.052 m, from
# a height drift through the spin (docs/core-parameters.md). The offset ends 0.03 ms off.
sensors:
  lidar: {model: HDL-32E}
faults: {lidar_time_offset: 0.005}
core: {localizer: {estimate_time_offset: true}}
criteria:
  - {metric: gt.peak_speed_mps, min: 20.0}
  - {metric: gt.peak_yaw_rate_dps, min: 500.0}
  - {metric: error.seed_relative_pct, max: 2.0}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: error.max_yaw_err_deg, max: 3.0}
  - {metric: map.registration_p95_m, max: 0.03}
  # The simulator's gyro reads half a physics step (0.5 ms) late: the floor of this figure.
  - {metric: extrinsics.final_time_offset_err_s, max: 0.001}
