# Base of the sensor/fault/core variants: one lap of a generated ~190 m trackdrive layout
# (FS rules dimensions), HDL-32E, nominal IMU. Variants say `base: base/lap.yaml` and change
# one thing; their criteria are their own.
name: lap
description: "one lap of a generated trackdrive layout"
seed: 1
duration: 40.0
track:
  source: trackdrive
  laps: 1
  trackdrive: {mean_radius: 30.0, radius_variation: 0.25, harmonics: 4, track_width: 3.5,
               cone_spacing: 4.0, min_radius: 9.0, seed: 3}
driver:
  max_speed: 14.0
sensors:
  lidar: {model: HDL-32E}
