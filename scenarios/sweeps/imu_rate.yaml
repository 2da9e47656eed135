# Thesis §6.1.1: IMU downsampling. The 400 Hz IMU averaged down to 200 .. 12.5 Hz (box filter,
# what an IMU's decimation does) between the sensor and the core, on the calm lap.
name: imu_rate
description: "IMU decimated to 400 .. 12.5 Hz (averaging), 20 s of the lap"
thesis: "the IMU can be downsampled down to 50 Hz and still work in racing conditions"
scenario: ../base/lap.yaml
duration: 20.0
seed_count: 3
parameters:
  - {key: faults.imu_rate, name: imu_rate_hz, values: [400, 200, 100, 50, 25, 12.5], nominal: 400,
     log_axis: true}
fail_when:
  metrics:
    - {metric: error.seed_relative_pct, max: 2.0}
    - {metric: error.max_pos_err_m, max: 0.5}
  diverged: true
plot_metrics: [error.seed_relative_pct, error.max_pos_err_m, error.max_yaw_err_deg,
               inputs.imu_samples, timing.update_ms_p50]
