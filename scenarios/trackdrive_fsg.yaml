# Trackdrive on the FSG layout (AMZ FSSIM track file), two laps.
name: trackdrive_fsg
description: "FSG trackdrive (FSSIM track file), two laps, HDL-32E"
# Passes since the map keeps each voxel's first point (core.mapper.voxel_keep: first):
# registration p95 0.009 / 0.012 / 0.014 m on seeds 1-3 (it was 0.039 / 0.024 / 0.025 m, a height
# error cycling with each lap); the cone map's p95 0.013-0.016 m and the fused map's 0.010-0.015 m
# now meet their 0.02 m.
seed: 1
# FS venues have barriers, tyre walls and buildings around the cones; the core needs them
# (on cones and ground alone it diverges: see lap_cones_only.yaml).
surroundings: {enabled: true}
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
  - {metric: map.registration_p95_m, max: 0.03}
  - {metric: track_limits.lateral_err_p95_m, max: 0.1}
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
