# Variant of base/lap.yaml with nothing but cones and the ground plane around the track (no
# barriers or buildings): in-plane motion is then constrained by small cones only. Kept with
# the nominal criteria to show where the core stands on such a scene.
base: base/lap.yaml
name: lap_cones_only
description: "nominal lap, cones and ground only (no surroundings)"
known_failure: "cones and ground only: x/y/yaw have few constraints (ground rings, ~1 point per cone after the slice voxel): rel 1.4 %, max err 2.2 m (chaotic: 7.1 / 5.1 m on seeds 2 / 3)"
surroundings: {enabled: false}
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.registration_p95_m, max: 0.03}
  - {metric: track_limits.crossings_gt, max: 0}   # the car never leaves the track
