# Thesis §6.1.1: IMU downsampling during the aggressive run (> 20 m/s, > 500 deg/s spin).
name: imu_rate_aggressive
description: "IMU decimated to 400 .. 12.5 Hz (averaging) on the aggressive spin run"
thesis: "the IMU can be downsampled down to 50 Hz and still work in racing conditions"
scenario: ../aggressive.yaml
seed_count: 3
parameters:
  - {key: faults.imu_rate, name: imu_rate_hz, values: [400, 200, 100, 50, 25, 12.5], nominal: 400,
     log_axis: true}
fail_when:
  metrics:
    - {metric: error.seed_relative_pct, max: 2.0}
    - {metric: error.max_pos_err_m, max: 0.5}
    - {metric: error.max_yaw_err_deg, max: 3.0}
  diverged: true
plot_metrics: [error.seed_relative_pct, error.max_pos_err_m, error.max_yaw_err_deg,
               gt.peak_yaw_rate_dps]
