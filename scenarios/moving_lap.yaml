# Variant of base/lap.yaml: the nominal lap with moving actors (issue #21, seed §5.1.2).
# Another FS car comes from 45 m behind and overtakes on the left at 14 m/s (the car's own top
# speed here), 1.6 m beside the centreline the car follows: the layout is 5 m wide (base: 3.5 m,
# the FS minimum being 3 m) so that both cars fit between the cones (car width ~1.4 m). Three
# marshals walk back and forth outside the cones at 1.4 m/s (the comfortable walking speed of
# adults, 1.3-1.5 m/s: Bohannon 1997, Age and Ageing 26(1), 15-19).
base: base/lap.yaml
name: moving_lap
description: "nominal lap with a car overtaking and three marshals walking; dynamic points detected"
track:
  trackdrive: {track_width: 5.0}
actors:
  - {kind: car, s: -45.0, lateral: 1.6, speed: 14.0}
  - {kind: marshal, s: 40.0, lateral: 4.0, speed: 1.4, span: 4.0}
  - {kind: marshal, s: 95.0, lateral: -4.0, speed: 1.4, span: 5.0, start_time: 3.0}
  - {kind: marshal, s: 150.0, lateral: 3.8, speed: 1.4, span: 3.0, start_time: 6.0}
core:
  dynamic: {mode: detect}
known_failure: >-
  The detector keeps 98 % of the moving returns out of the map (1.7 % reach it) and the fused
  map meets its criterion, but the overtaking car leaves 12 false cones along its close passes:
  of its returns within 8 m that reach the map (the fused map's range), the median lies 8 cm
  above the road (its front wing at 6-14 cm and the lower half of its tyres), within the
  free-space test's margin of the ground, where the beam below a point meets the road just past
  it. moving_lap_oracle (the simulator's labels) passes every criterion, so the mask and the
  pipeline are not the cause (docs/map-product.md, "Moving objects").
criteria:
  # lap_nominal's error criteria: the actors must not cost accuracy.
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: map.registration_p95_m, max: 0.03}
  - {metric: track_limits.crossings_gt, max: 0}   # the car never leaves the track
  - {metric: track_limits.crossings_false, max: 0}
  # Moving objects kept out of the map (seed §5.1.2): at most 5 % of their returns mapped, and
  # the map as a product held to lap_nominal's criteria (issue #21).
  - {metric: dynamic.moving_mapped_fraction, max: 0.05}
  - {metric: cones.pos_err_p95_m, max: 0.02}
  - {metric: cones.recall, min: 0.98}
  - {metric: cones.false_cones, max: 0}
  - {metric: cones.colour_accuracy, min: 0.95}
  - {metric: map.fused_p95_to_surface_m, max: 0.02}
