# Variant of base/lap.yaml: the core's LiDAR-IMU extrinsic prior is off by 5 deg and 10 cm;
# online extrinsic estimation must find the true mount.
base: base/lap.yaml
name: extrinsics_off
description: "extrinsic prior off by 5 deg / 10 cm, estimated online"
known_failure: "the first map is built with the 5 deg error (the extrinsics are unobservable at standstill) and stays tilted: rel 3.04 %, max err 3.28 m, extrinsics end 1.06 deg / 0.14 m off (the vertical lever arm is unobservable on planar motion)"
extrinsic_error: {rotation_deg: 5.0, translation: 0.10}
# A calibration run: plain least squares (the robust kernel discounts the large residuals
# that carry the calibration).
core: {localizer: {estimate_extrinsics: true, robust_scale: 0.0}}
criteria:
  - {metric: error.seed_relative_pct, max: 1.5}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: extrinsics.final_rot_err_deg, max: 1.0}
  - {metric: extrinsics.final_trans_err_m, max: 0.05}
  - {metric: map.registration_p95_m, max: 0.05}
  - {metric: track_limits.crossings_gt, max: 0}   # the car never leaves the track
