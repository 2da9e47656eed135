# Thesis §6.1.2: size of the partitions. Constant slice length Δt = 1e-4 .. 0.2 s (no start-up
# schedule), on the aggressive spin run. Small Δt: frequent corrections from few points; large: stable
# associations but big prediction-correction gaps in fast motion.
name: partition_dt_aggressive
description: "constant partition Δt 1e-4 .. 0.2 s on the aggressive spin run"
thesis: "big partitions (field of view) work worse in racing (local minima); small ones give more frequent corrections"
scenario: ../aggressive.yaml

set: ["core.odometry.dt_schedule=[]"]
seed_count: 3
parameters:
  - {key: core.odometry.final_dt, name: partition_dt_s,
     values: [0.0001, 0.0003, 0.001, 0.003, 0.01, 0.02, 0.05, 0.1, 0.2], nominal: 0.02,
     log_axis: true}
fail_when:
  metrics:
    - {metric: error.seed_relative_pct, max: 2.0}
    - {metric: error.max_pos_err_m, max: 0.5}
    - {metric: error.max_yaw_err_deg, max: 3.0}
  diverged: true
plot_metrics: [error.seed_relative_pct, error.max_pos_err_m, error.max_yaw_err_deg,
               timing.update_ms_p50, timing.state_rate_hz]
