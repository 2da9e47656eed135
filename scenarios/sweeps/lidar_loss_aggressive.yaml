# Thesis §6.1.1: LIDAR loss during the aggressive manoeuvre. No LIDAR data for 0.1 .. 3 s
# starting at the yaw-torque pulse of the spin run (t = 6.8 s: > 20 m/s, > 500 deg/s).
name: lidar_loss_aggressive
description: "LIDAR lost for 0.1 .. 3 s from the start of the > 500 deg/s spin"
thesis: "losing LIDAR data for a short period (< 1 s) is recovered"
scenario: ../aggressive.yaml
seed_count: 3
parameters:
  - {key: faults.lidar_loss, name: lidar_loss_s, window_from: 6.8,
     values: [0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 3.0], log_axis: true}
fail_when:
  metrics:
    - {metric: error.max_pos_err_m, max: 1.0}
    - {metric: error.max_yaw_err_deg, max: 5.0}
    - {metric: error.seed_relative_pct, max: 3.0}
  diverged: true
plot_metrics: [error.max_pos_err_m, error.max_yaw_err_deg, error.seed_relative_pct,
               error.final_pos_err_m, inputs.lidar_lost_s]
