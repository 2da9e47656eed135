# One lap of the EUFS small track (EUFS CSV track file).
name: trackdrive_eufs
description: "EUFS small track (CSV track file), one lap, HDL-32E"
seed: 1
duration: 90.0
track:
  source: file
  file: ../scenes/tracks/eufs_small_track.csv
  laps: 1
driver:
  max_speed: 14.0
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: error.max_yaw_err_deg, max: 1.0}
  - {metric: map.p95_to_surface_m, max: 0.03}
