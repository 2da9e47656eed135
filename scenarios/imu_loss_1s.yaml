# Variant of base/lap.yaml: 1 s without IMU samples mid-lap.
base: base/lap.yaml
name: imu_loss_1s
description: "1 s without IMU samples mid-lap"
known_failure: "map p95 0.19 m > 0.03 m (rel 0.56 %, max err 0.12 m meet their targets): see lap_nominal"
faults: {imu_loss: [[8.0, 9.0]]}
criteria:
  - {metric: error.seed_relative_pct, max: 1.5}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: map.p95_to_surface_m, max: 0.03}
