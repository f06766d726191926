# Default params_file of experiment.launch.py: only what differs from each
# node's own defaults (config/simulator.yaml, rrp3_controllers'
# config/controller.yaml, config/recorder.yaml). Write your own with the same
# sections, or /** for parameters common to all.
simulator:
  ros__parameters:
    mode: realtime
