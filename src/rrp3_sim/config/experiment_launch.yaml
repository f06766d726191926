# Default params_file of experiment.launch.py: only what differs from each
# node's own defaults (config/simulator_parameters.yaml, rrp3_controllers'
# config/controller_parameters.yaml, config/recorder_parameters.yaml). Write your own with the same
# sections, or /** for parameters common to all.
#
# expected_subscribers (README, "Lockstep protocol") are not set here: the
# launch sets them on the simulator and the controller from what it starts
# (the controller, the simulator, and the recorder with record:=true, which
# records every topic), so the bag holds the run from t = 0 and record:=false
# does not wait for a recorder.
#
# A section /**/NAME applies to the node NAME in any namespace (namespace:=/arm1
# runs /arm1/simulator); a section NAME applies to /NAME only.
/**/simulator:
  ros__parameters:
    mode: realtime
