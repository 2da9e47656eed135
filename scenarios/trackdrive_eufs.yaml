# One lap of the EUFS small track (EUFS CSV track file).
name: trackdrive_eufs
description: "EUFS small track (CSV track file), one lap, HDL-32E"
seed: 1
# FS venues have barriers, tyre walls and buildings around the cones; the core needs them
# (on cones and ground alone it diverges: see lap_cones_only.yaml).
surroundings: {enabled: true}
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
  - {metric: map.registration_p95_m, max: 0.03}
  - {metric: track_limits.crossings_gt, max: 0}   # the car never leaves the track
  # The map as a product (issue #21): the cone map within ~2 cm of the cones (thesis §7.2.1,
  # soft requirement B.1), every cone found, none invented, their colours read; the fused map
  # under the HDL-32E's 2 cm range noise; no false track-limit crossings.
  - {metric: cones.pos_err_p95_m, max: 0.02}
  - {metric: cones.recall, min: 0.98}
  - {metric: cones.false_cones, max: 0}
  - {metric: cones.colour_accuracy, min: 0.95}
  - {metric: map.fused_p95_to_surface_m, max: 0.02}
  - {metric: track_limits.crossings_false, max: 0}
