# The aggressive run (>= 20 m/s and >= 500 deg/s) with the LiDAR's clock 5 ms late against the
# IMU's, the LiDAR-IMU time offset estimated online from a zero prior. Trusting the stamps
# instead: 3.5 % incremental error, 3.9 m max error (at 588 deg/s, 5 ms is 2.9 deg of heading).
base: base/spin.yaml
name: time_offset_5ms_spin
description: "aggressive spin with the LiDAR clock 5 ms late, time offset estimated online"
known_failure: "registration p95 0.045 m > 0.03 m, as aggressive (0.039 m there; 0.027 / 0.064 m on seeds 2 / 3; rel 0.08 %, max err 0.10 m meet theirs): the y drift through the 588 deg/s spin moves the map sideways; the offset itself ends 0.05 ms off"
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
