# Issue #20: an autocross-like course with cones and ground only. A generated closed layout,
# tighter and more varied than base/lap.yaml's (6 harmonics, 45 % radius variation, the
# rules' 9 m minimum radius, 3 m width: FS rules D4 / DE4 autocross dimensions), one lap.
# Criteria: lap_nominal's error and map criteria.
name: autocross_cones_only
description: "one lap of a generated autocross-like layout, cones and ground only"
seed: 1
known_failure: >-
  cones and ground only, as lap_cones_only: max err 1.19 m, registration p95 0.032 m, rel 0.60 %
  (seeds 2 / 3: max err 1.89 / 2.45 m, registration 0.080 / 0.143 m, rel 0.78 / 1.41 %)
surroundings: {enabled: false}
duration: 60.0
track:
  source: trackdrive
  laps: 1
  trackdrive: {mean_radius: 35.0, radius_variation: 0.45, harmonics: 6, track_width: 3.0,
               cone_spacing: 4.0, min_radius: 9.0, seed: 11}
driver:
  max_speed: 14.0
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.registration_p95_m, max: 0.03}
  - {metric: track_limits.crossings_gt, max: 0}   # the car never leaves the track
