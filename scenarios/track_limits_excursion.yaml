# Variant of base/lap.yaml: the car leaves the track on purpose and comes back (a driver's
# mistake), so that the track-limit detection is scored against true crossings: every
# crossing of a wheel over a boundary line seen in the estimate too, none invented, the wheels'
# lateral position within centimetres (issue #21, thesis hard requirement A.1).
base: base/lap.yaml
name: track_limits_excursion
description: "lap with a steering excursion over the left track limit and back"
manoeuvres:
  # A steering pulse to the left (0.2 rad for 1 s at ~12 m/s), then the driver brings the car
  # back to the centreline: seed 1, 4 true crossing events (the footprint out over the left
  # line and back), 4 cones knocked over. (0.12 rad for 0.5 s and 0.3 rad for 0.6 s stayed in.)
  - {trigger: distance, at: 60.0, duration: 1.0, kind: steer, value: 0.2}
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.registration_p95_m, max: 0.03}
  - {metric: track_limits.crossings_gt, min: 2}         # the excursion happened
  - {metric: track_limits.crossings_missed, max: 0}     # every true crossing detected
  - {metric: track_limits.crossings_false, max: 0}      # none invented
  - {metric: track_limits.lateral_err_p95_m, max: 0.05}
