# Trackdrive on the FSG layout (AMZ FSSIM track file), two laps.
name: trackdrive_fsg
description: "FSG trackdrive (FSSIM track file), two laps, HDL-32E"
known_failure: "registration p95 0.039 m > 0.03 m (rel 0.06 %, max err 0.04 m meet their targets; 0.024 / 0.025 m on seeds 2 / 3): the height error cycles between 0 and 4 cm with each lap, as a slightly tilted map makes it; the fused map (p95 0.039 m > 0.02) and the cone map (p95 0.021 m > 0.02) are built on the same poses and carry it (seeds 2 / 3: fused 0.023 / 0.024 m, cones 0.020 / 0.022 m; recall 0.99, no false cones, colours all right on every seed)"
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
