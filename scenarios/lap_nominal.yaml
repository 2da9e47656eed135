# Variant of base/lap.yaml: nominal lap (the variants' reference).
base: base/lap.yaml
name: lap_nominal
description: "nominal lap (the variants' reference)"
known_failure: "registration p95 0.033 m > 0.03 m (rel 0.04 %, max err 0.03 m meet 1 % / 0.3 m): a pitch error of about 0.05 deg, taken in at the launch (the car squats 0.47 deg in 0.1 s against a map of standstill rings), tilts the map: near ground returns sit 2-3 cm off across the lap. The raw map p95 is 0.038 m; with true poses it would be 0.031 m (the HDL-32E's 2 cm range noise)"
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.registration_p95_m, max: 0.03}
