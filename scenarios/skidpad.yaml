# FS skidpad (rules D6, generated layout): two laps right, two laps left, at the grip limit.
name: skidpad
description: "FS skidpad: 2 laps per circle at the lateral-grip limit"
seed: 1
# FS venues have barriers, tyre walls and buildings around the cones; the core needs them
# (on cones and ground alone it diverges: see lap_cones_only.yaml).
surroundings: {enabled: true}
duration: 60.0
track:
  source: skidpad
driver:
  max_speed: 15.0
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: error.max_yaw_err_deg, max: 1.0}
  - {metric: map.registration_p95_m, max: 0.03}
