# FS skidpad (rules D6, generated layout): two laps right, two laps left, at the grip limit.
name: skidpad
description: "FS skidpad: 2 laps per circle at the lateral-grip limit"
seed: 1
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
  - {metric: map.p95_to_surface_m, max: 0.03}
