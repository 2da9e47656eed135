# Issue #20: a crash, and back. On the FS acceleration straight (barriers 4 m outside the
# cones), a steering input at 45 m sends the car into the left barrier at ~19 m/s; the
# accelerometer saturates (16 g full scale) for ~25 ms. The car ends nose against the
# barrier; the driver backs out (reverse gear, 1.5 s, wheels turned) and drives on to the
# end of the straight. Criteria on the way back: within 2 s of the impact the position error
# stays under 0.5 m, and the map stays as good as the acceleration run's.
name: crash_recovery
known_failure: >-
  the core comes back from the crash on seeds 1-3 (position error under 0.5 m within 0.1 s of the
  impact's end and 0.04-0.05 m at most from 2 s after it; 0.64 / 23.9 / 31.6 m there with
  core.recovery.enabled false), but the run's figures miss the acceleration run's: registration
  p95 0.037 / 0.036 / 0.027 m > 0.03 m on seeds 1-3 and rel 0.89 / 1.05 / 1.16 % > 1 % (the
  0.55-0.65 m during the impact itself count in both)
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
