# The cluster test's sweep: 2 values x 2 seeds = 4 short runs of the calm lap.
name: tiny_cluster
description: "4 short runs (8 s of the lap), for the Slurm test"
scenario: ../../../scenarios/base/lap.yaml
# Long enough (a few seconds of wall time) for the test to catch task 0 running and crash it.
duration: 8.0
seed_count: 2
parameters:
  - {key: faults.lidar_keep_every, values: [1, 8], nominal: 1}
fail_when:
  metrics: [{metric: inputs.imu_samples, max: 700}]
  diverged: false
plot_metrics: [inputs.imu_samples, inputs.lidar_points_used]
