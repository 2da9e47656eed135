# Issue #20: the FS skidpad with cones and ground only (an open tarmac, no barriers or
# buildings), as a dynamic area often is. Criteria: skidpad's.
base: skidpad.yaml
name: skidpad_cones_only
description: "FS skidpad, cones and ground only (no surroundings)"
known_failure: >-
  max err 0.59 m > 0.3, max yaw err 1.07 deg > 1 (seeds 2 / 3: 1.88 / 0.90 m, 2.98 / 1.83 deg;
  registration p95 0.011-0.019 m meets its target): a ring of cones looks the same turned about
  its centre, so yaw and the position along the circle have next to no constraint but the IMU's,
  and they drift over the 2 + 2 laps
surroundings: {enabled: false}
