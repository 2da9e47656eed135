# A short demonstration of the aggressive manoeuvre (VLP-16, well under a minute of wall time):
#   limo run scenarios/demo.yaml && limo report results/demo
base: base/spin.yaml
name: demo
description: "demo: spin at > 500 deg/s at ~20 m/s, VLP-16"
duration: 11.0
sensors:
  lidar: {model: VLP-16}
criteria:
  - {metric: gt.peak_speed_mps, min: 20.0}
  - {metric: gt.peak_yaw_rate_dps, min: 500.0}
  - {metric: error.seed_relative_pct, max: 2.0}
  - {metric: error.max_pos_err_m, max: 0.5}
