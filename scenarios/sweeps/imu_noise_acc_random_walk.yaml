# Thesis §6.1.3: the core's assumed IMU acc_random_walk (core.imu.acc_random_walk) mis-set x0.01 .. x100 of the
# simulated IMU's true value (sensors.imu.noise.accelerometer_random_walk = 0.003); the other three assumed
# values at their true ones. 15 s of the lap.
name: imu_noise_acc_random_walk
description: "core.imu.acc_random_walk = factor x the true 0.003 (others true), 15 s of the lap"
thesis: "bias variance under its true value: slightly worse map, no drift; over: oversized biases, eventually fails"
scenario: ../base/lap.yaml
duration: 15.0
set: ["core.imu.acc_noise_density=0.002", "core.imu.acc_random_walk=0.003", "core.imu.gyr_noise_density=0.00017", "core.imu.gyr_random_walk=2e-05"]
seed_count: 3
parameters:
  - {key: core.imu.acc_random_walk, name: acc_random_walk_factor, scale: 0.003,
     values: [0.01, 0.03, 0.1, 0.3, 1, 3, 10, 30, 100], nominal: 1, log_axis: true}
fail_when:
  metrics:
    - {metric: error.seed_relative_pct, max: 2.0}
    - {metric: error.max_pos_err_m, max: 0.5}
    - {metric: error.max_yaw_err_deg, max: 3.0}
  diverged: true
plot_metrics: [error.seed_relative_pct, error.max_pos_err_m, error.max_yaw_err_deg,
               map.p95_to_surface_m, error.rpe_1s_rot_deg]
