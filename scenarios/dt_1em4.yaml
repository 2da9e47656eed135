# Δt = 1e-4 s slices (after the start-up schedule): ~60 points per update at 10 kHz. Short run.
name: dt_1em4
description: "Δt = 1e-4 s (10 kHz updates), short acceleration run"
seed: 1
# FS venues have barriers, tyre walls and buildings around the cones; the core needs them
# (on cones and ground alone it diverges: see lap_cones_only.yaml).
surroundings: {enabled: true}
duration: 5.0
track:
  source: acceleration
driver:
  max_speed: 40.0
sensors:
  lidar: {model: HDL-32E}
core: {odometry: {final_dt: 0.0001}}
criteria:
  - {metric: error.seed_relative_pct, max: 1.5}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.registration_p95_m, max: 0.03}
