# Variant of base/lap.yaml: VLP-16 (16 beams).
base: base/lap.yaml
name: vlp16
description: "VLP-16 (16 beams)"
known_failure: "VLP-16 (16 beams) starves the update of ground/cone matches: rel 5.71 % > 1 %, max err 2.15 m, map p95 0.63 m"
sensors: {lidar: {model: VLP-16}}
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.p95_to_surface_m, max: 0.03}
