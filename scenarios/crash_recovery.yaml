# Issue #20: a crash, and back. On the FS acceleration straight (barriers 4 m outside the
# cones), a steering input at 45 m sends the car into the left barrier at ~19 m/s; the
# accelerometer saturates (16 g full scale) for ~25 ms. The car ends nose against the
# barrier; the driver backs out (reverse gear, 1.5 s, wheels turned) and drives on to the
# end of the straight. Criteria on the way back: within 2 s of the impact the position error
# stays under 0.5 m, and the map stays as good as the acceleration run's.
name: crash_recovery
known_failure: >-
  the core survives the crash (seed 1: max err 13.3 m with core.recovery.enabled false, 0.47 m
  with it; under 0.5 m from 2 s after the impact, 0.17 m at most) but not on every seed (2 / 3:
  0.69 / 0.50 m after 2 s, 0.64 / 0.51 m without recovery), and the map keeps what the minutes
  around the impact did to it: registration p95 0.12-0.35 m > 0.03 m, rel 1.3-1.7 % > 1 %
description: "hit a barrier at ~19 m/s (IMU saturating), back out and drive on"
seed: 1
surroundings: {enabled: true, margin: 4.0}
duration: 20.0
stop_when_done: false
track:
  source: acceleration
  acceleration: {length: 75.0, braking_length: 100.0}
driver:
  max_speed: 40.0
manoeuvres:
  - {trigger: distance, at: 45.0, kind: steer, value: 0.15, duration: 0.8}
  - {trigger: time, at: 7.5, kind: reverse, value: 0.3, duration: 1.5}
  - {trigger: time, at: 7.5, kind: steer, value: -0.3, duration: 1.5}
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: impact.count, min: 1}
  - {metric: impact.speed_before_mps, min: 15.0}
  - {metric: inputs.imu_saturated_steps, min: 1}
  - {metric: impact.max_pos_err_after_2s_m, max: 0.5}
  - {metric: impact.recovery_time_s, max: 2.0}
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: map.registration_p95_m, max: 0.03}
