# Variant of base/lap.yaml: LiDAR stream downsampled x64 (every 64th point).
base: base/lap.yaml
name: lidar_downsample_x64
description: "LiDAR stream downsampled x64 (every 64th point)"
known_failure: "x64 downsampling leaves too few matches per 20 ms slice (many updates skipped, the map starves): rel 5.6 %, max err 13.9 m (chaotic: 3.2 / 6.4 m on seeds 2 / 3)"
faults: {lidar_keep_every: 64}
criteria:
  - {metric: error.seed_relative_pct, max: 2.0}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: map.registration_p95_m, max: 0.03}
  - {metric: track_limits.crossings_gt, max: 0}   # the car never leaves the track
