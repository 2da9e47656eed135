# Diagnostic (not a thesis figure): the core with and without per-point LiDAR time (no time:
# every point stamped with its sweep's start, so no motion compensation), on the first 3.5 s of
# the acceleration run (straight line, 0 -> 14 m/s). If deskewing helps, `false` is better.
name: diag_deskew
description: "per-point time kept (false) or dropped (true), acceleration run, 3.5 s"
scenario: ../acceleration.yaml
duration: 3.5
seed_count: 3
parameters:
  - {key: faults.drop_point_time, choices: ["false", "true"]}
fail_when:
  metrics:
    - {metric: error.max_pos_err_m, max: 0.5}
    - {metric: error.max_yaw_err_deg, max: 3.0}
  diverged: true
plot_metrics: [error.max_pos_err_m, error.max_yaw_err_deg, error.seed_relative_pct, map.p95_to_surface_m]
