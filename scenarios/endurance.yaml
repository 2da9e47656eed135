# Formula Student endurance (issue #19): 71 laps of the FSG trackdrive layout, 22.1 km, the
# Formula Student endurance distance (about 22 km). Not in the ctest suite
# (in_suite: false); endurance_short.yaml is its 6-lap ctest variant. Memory must stay flat
# after the first lap (timing.rss_net_growth_mb_per_km, the rss_mb column of timeseries.csv) and
# the error bounded.
name: endurance
known_failure: "measured on seed 1 (22.0 km, 2257 s, 593 s of wall time): the error stays under 0.13 m for 19 km, then grows from ~1930 s (19.5 km: updates with 0.15-0.2 m residuals on the map's older layers) to max err 10.7 m, max yaw err 5.1 deg (rel 0.27 %); memory: peak RSS 430 MB > 300, of it 152 MB the harness' trajectory record (~7 MB/km by design), and the heap net of it grows 3.6 MB/km (the map: 1.43 M points at the end, newly occupied 0.15 m voxels each lap)"
description: "Formula Student endurance: 71 laps of the FSG layout (22 km), HDL-32E"
in_suite: false   # ~10 min of wall time: a benchmark run (tests/scenarios/CMakeLists.txt)
seed: 1
surroundings: {enabled: true}
duration: 3000.0
track:
  source: file
  file: ../scenes/tracks/fssim_FSG.yaml
  laps: 71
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
