# The aggressive run: >= 20 m/s and >= 500 deg/s (from ground truth) in one run.
base: base/spin.yaml
name: aggressive
description: "spin at > 500 deg/s while moving at ~20 m/s on a low-grip patch, HDL-32E"
# Passes since the map keeps each voxel's first point (core.mapper.voxel_keep: first): with the
# ikd-Tree paper's nearest-the-centre rule the map drifted ~1.3 cm/s sideways through the spin
# (registration p95 0.039 / 0.030 / 0.045 m on seeds 1-3); now 0.026 / 0.022 / 0.025 m, max err
# 0.036 / 0.038 / 0.032 m (docs/core-parameters.md).
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: gt.peak_speed_mps, min: 20.0}
  - {metric: gt.peak_yaw_rate_dps, min: 500.0}
  - {metric: error.seed_relative_pct, max: 2.0}
  - {metric: error.max_pos_err_m, max: 0.5}
  - {metric: error.max_yaw_err_deg, max: 3.0}
  - {metric: map.registration_p95_m, max: 0.03}
