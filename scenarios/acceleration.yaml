# FS acceleration event (rules D5): 75 m flat out from a standing start, then braking.
name: acceleration
description: "FS acceleration: 75 m at full throttle to > 20 m/s, then braking to a stop"
seed: 1
# FS venues have barriers, tyre walls and buildings around the cones; the core needs them
# (on cones and ground alone it diverges: see lap_cones_only.yaml).
surroundings: {enabled: true}
duration: 16.0
track:
  source: acceleration
  acceleration: {length: 75.0, braking_length: 100.0}
driver:
  max_speed: 40.0
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: gt.peak_speed_mps, min: 20.0}
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: error.max_yaw_err_deg, max: 1.0}
  - {metric: map.registration_p95_m, max: 0.03}
