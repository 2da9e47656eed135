# Variant of base/lap.yaml: nominal lap (the variants' reference).
base: base/lap.yaml
name: lap_nominal
description: "nominal lap (the variants' reference)"
known_failure: "map p95 ~0.13 m > 0.03 m (trajectory meets 1 % / 0.3 m): map points carry small roll/pitch errors on far ground and single-return range noise, no per-voxel averaging yet"
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.p95_to_surface_m, max: 0.03}
