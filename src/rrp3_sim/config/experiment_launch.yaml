# Default params_file of experiment.launch.py: only what differs from each
# node's own defaults (config/simulator.yaml, rrp3_controllers'
# config/controller.yaml, config/recorder.yaml). Write your own with the same
# sections, or /** for parameters common to all.
#
# expected_subscribers (README, "Lockstep protocol"): the run starts only once
# the controller and the recorder (record:=true, which records every topic)
# are matched, so the bag holds it from t = 0. With record:=false, pass a
# params_file without the recorder in these counts (or the nodes wait, saying
# for which topics).
simulator:
  ros__parameters:
    mode: realtime
    expected_subscribers: ["/joint_states=2", "/ft_sensor/wrench=1", "/ee_pose=1", "/clock=2"]
controller:
  ros__parameters:
    expected_subscribers: ["/effort_controller/commands=2", "/controller/state=1"]
