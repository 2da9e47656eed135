# Thesis §6.1.3: the core's assumed IMU acc_noise_density (core.imu.acc_noise_density) mis-set x0.01 .. x100 of the
# simulated IMU's true value (sensors.imu.noise.accelerometer_noise_density = 0.002); the other three assumed
# values at their true ones. 15 s of the lap.
name: imu_noise_acc_noise_density
description: "core.imu.acc_noise_density = factor x the true 0.002 (others true), 15 s of the lap"
thesis: "noise variance under its true value: trusts the IMU too much and fails; over: no failure, over-sized covariance"
scenario: ../base/lap.yaml
duration: 15.0
set: ["core.imu.acc_noise_density=0.002", "core.imu.acc_random_walk=0.003", "core.imu.gyr_noise_density=0.00017", "core.imu.gyr_random_walk=2e-05"]
seed_count: 3
parameters:
  - {key: core.imu.acc_noise_density, name: acc_noise_density_factor, scale: 0.002,
     values: [0.01, 0.03, 0.1, 0.3, 1, 3, 10, 30, 100], nominal: 1, log_axis: true}
fail_when:
  metrics:
    - {metric: error.seed_relative_pct, max: 2.0}
    - {metric: error.max_pos_err_m, max: 0.5}
    - {metric: error.max_yaw_err_deg, max: 3.0}
  diverged: true
plot_metrics: [error.seed_relative_pct, error.max_pos_err_m, error.max_yaw_err_deg,
               map.p95_to_surface_m, error.rpe_1s_rot_deg]
