# Endurance, shortened for the ctest suite (issue #19): six laps of the FSG trackdrive layout
# (1.9 km). The full Formula Student endurance distance (~22 km) is endurance.yaml, a benchmark
# run outside the suite. Memory must not grow with the distance once the first lap has built
# the map (timing.rss_net_growth_mb_per_km: the slope of the resident set after lap 1, 1 Hz
# samples, the rss_mb column of timeseries.csv) and the error must stay bounded.
name: endurance_short
description: "endurance, shortened: 6 laps of the FSG layout (1.9 km), HDL-32E"
seed: 1
surroundings: {enabled: true}
duration: 400.0
track:
  source: file
  file: ../scenes/tracks/fssim_FSG.yaml
  laps: 6
driver:
  max_speed: 16.0
sensors:
  lidar: {model: HDL-32E}
criteria:
  - {metric: error.seed_relative_pct, max: 1.0}
  - {metric: error.max_pos_err_m, max: 0.3}
  - {metric: error.max_yaw_err_deg, max: 1.0}
  - {metric: track_limits.crossings_gt, max: 0}   # the car never leaves the track
  - {metric: timing.peak_rss_mb, max: 300.0}
  # After lap 1: the heap in use net of the harness' own trajectory record (which the scoring
  # needs whole, ~7 MB/km by design; timing.rss_growth_mb_per_km is the resident set's slope).
  - {metric: timing.rss_net_growth_mb_per_km, max: 1.0}
