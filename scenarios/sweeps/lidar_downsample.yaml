# Thesis §6.1.1: LiDAR downsampling. Every n-th point kept, n = 1 .. 256, on the calm lap.
name: lidar_downsample
description: "LiDAR stream downsampled x1 .. x256 (every n-th point kept), HDL-32E, 20 s of the lap"
thesis: "KITTI: LIMO-Velo first fails (in at least one run) at x64; Fast-LIO2 at x8"
scenario: ../base/lap.yaml
duration: 20.0
seed_count: 3
parameters:
  - {key: faults.lidar_keep_every, name: lidar_keep_every, values: [1, 2, 4, 8, 16, 32, 64, 128, 256],
     nominal: 1, log_axis: true}
fail_when:
  metrics:
    - {metric: error.seed_relative_pct, max: 2.0}
    - {metric: error.max_pos_err_m, max: 0.5}
  diverged: true
plot_metrics: [error.seed_relative_pct, error.max_pos_err_m, error.max_yaw_err_deg,
               inputs.lidar_points_used, map.p95_to_surface_m, timing.update_ms_p50]
