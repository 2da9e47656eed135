# Variant of base/lap.yaml: VLP-16 (16 beams).
base: base/lap.yaml
name: vlp16
description: "VLP-16 (16 beams)"
known_failure: "map p95 0.17 m > 0.03 m (rel 0.33 %, max err 0.17 m meet their targets): see lap_nominal"
sensors: {lidar: {model: VLP-16}}
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.p95_to_surface_m, max: 0.03}
