# Issue #20: the FS skidpad with cones and ground only (an open tarmac, no barriers or
# buildings), as a dynamic area often is. Criteria: skidpad's.
base: skidpad.yaml
name: skidpad_cones_only
description: "FS skidpad, cones and ground only (no surroundings)"
known_failure: >-
  max err 1.82 m > 0.3, max yaw err 4.97 deg > 1 (seeds 2 / 3: 1.43 / 2.01 m, 5.04 / 5.27 deg;
  rel 0.59-0.76 % and registration p95 0.010-0.022 m meet theirs): a ring of cones looks the
  same turned about its centre, so yaw and the position along the circle have next to no
  constraint but the IMU's, and they drift over the 2 + 2 laps
surroundings: {enabled: false}
