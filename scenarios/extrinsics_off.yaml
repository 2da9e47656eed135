# Variant of base/lap.yaml: the core's LiDAR-IMU extrinsic prior is off by 5 deg and 10 cm;
# online extrinsic estimation must find the true mount.
base: base/lap.yaml
name: extrinsics_off
description: "extrinsic prior off by 5 deg / 10 cm, estimated online"
known_failure: "online extrinsics started 5 deg / 10 cm off end 0.15 m off in translation (target 5 cm; the vertical lever arm is unobservable on planar motion); the pose drifts with them: rel 2.74 %, max err 3.13 m"
extrinsic_error: {rotation_deg: 5.0, translation: 0.10}
core: {localizer: {estimate_extrinsics: true}}
criteria:
  - {metric: error.seed_relative_pct, max: 1.5}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: extrinsics.final_rot_err_deg, max: 1.0}
  - {metric: extrinsics.final_trans_err_m, max: 0.05}
  - {metric: map.p95_to_surface_m, max: 0.05}
