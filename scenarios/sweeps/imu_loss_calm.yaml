# Thesis §6.1.1: IMU loss. No IMU data for 0.1 .. 3 s from t = 10 s, the car driving the lap
# at ~10 m/s (calm driving). "Recovered" = the error stays bounded and the run goes on.
name: imu_loss_calm
description: "IMU lost for 0.1 .. 3 s from t = 10 s on the lap (calm driving)"
thesis: "losing IMU data for a short period (< 1 s) when there is no aggressive movement is recovered"
scenario: ../base/lap.yaml
duration: 20.0
seed_count: 3
parameters:
  - {key: faults.imu_loss, name: imu_loss_s, window_from: 10.0,
     values: [0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 3.0], log_axis: true}
fail_when:
  metrics:
    - {metric: error.max_pos_err_m, max: 1.0}
    - {metric: error.max_yaw_err_deg, max: 5.0}
    - {metric: error.seed_relative_pct, max: 3.0}
  diverged: true
plot_metrics: [error.max_pos_err_m, error.max_yaw_err_deg, error.seed_relative_pct,
               error.final_pos_err_m, inputs.imu_lost_s]
