# Variant of moving_lap.yaml: the dynamic points judged by the simulator's labels instead of the
# detector (core.dynamic.mode: oracle), to separate the detector's errors from the mask's and the
# pipeline's: the same criteria must hold.
base: moving_lap.yaml
name: moving_lap_oracle
description: "moving_lap with the dynamic points taken from the simulator's labels (oracle)"
known_failure: ""
core:
  dynamic: {mode: oracle}
