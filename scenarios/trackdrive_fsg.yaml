# Trackdrive on the FSG layout (AMZ FSSIM track file), two laps.
name: trackdrive_fsg
description: "FSG trackdrive (FSSIM track file), two laps, HDL-32E"
seed: 1
duration: 150.0
track:
  source: file
  file: ../scenes/tracks/fssim_FSG.yaml
  laps: 2
driver:
  max_speed: 16.0
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: error.max_yaw_err_deg, max: 1.0}
  - {metric: map.p95_to_surface_m, max: 0.03}
  - {metric: track_limits.lateral_err_p95_m, max: 0.1}
