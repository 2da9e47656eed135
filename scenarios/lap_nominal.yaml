# Variant of base/lap.yaml: nominal lap (the variants' reference).
base: base/lap.yaml
name: lap_nominal
description: "nominal lap (the variants' reference)"
known_failure: "map p95 0.19 m > 0.03 m (rel 0.41 %, max err 0.10 m meet 1 % / 0.3 m): the map carries the trajectory's slow z drift (5-15 cm over the lap) and 0.1-0.3 deg roll/pitch errors, which persist with noise-free sensors: the LiDAR sits 0.25 m above the ground and sees it as widely spaced rings"
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.p95_to_surface_m, max: 0.03}
