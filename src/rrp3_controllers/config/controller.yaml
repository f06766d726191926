# Defaults of the controller node (ros2 run rrp3_controllers controller). The
# node declares its parameters with exactly these values; this file is the one
# place they are written. The gains of each law (kp, kd, ...) have their
# defaults in law_defaults.yaml. Every parameter is documented in
# `controller --help` and the README.
/**:
  ros__parameters:
    controller: joint_pd_gravity          # the law; `controller --help` lists them (read-only)
    q_desired: [0.5, -0.1, 0.5]           # rad, m, rad: joint-space target
    trajectory_duration: 0.0              # s; > 0: quintic from the first measured state to the target
