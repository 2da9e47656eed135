# Variant of base/lap.yaml: IMU reduced to 50 Hz by averaging.
base: base/lap.yaml
name: imu_50hz
description: "IMU reduced to 50 Hz by averaging"
known_failure: "map p95 0.18 m > 0.03 m (rel 0.29 %, max err 0.16 m meet their targets): see lap_nominal"
faults: {imu_rate: 50.0}
criteria:
  - {metric: error.seed_relative_pct, max: 1.5}
  - {metric: error.max_pos_err_m, max: 0.4}
  - {metric: map.p95_to_surface_m, max: 0.03}
