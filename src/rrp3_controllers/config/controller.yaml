# Defaults of the controller node (ros2 run rrp3_controllers controller). The
# node declares its parameters with exactly these values; this file is the one
# place they are written. The gains of each law (kp, kd, ...) have their
# defaults in law_defaults.yaml. Every parameter is documented in
# `controller --help` and the README. A node declares only the parameters its
# law reads (q_desired for joint-space laws, x_desired for task-space laws, ...).
/**:
  ros__parameters:
    controller: joint_pd_gravity          # the law; `controller --help` lists them (read-only)
    q_desired: [0.5, -0.1, 0.5]           # rad, m, rad: joint-space target
    x_desired: [0.4, -0.45, 0.15]         # m, base_link: end-effector target (reachable:
                                          #   q = (0, -0.09, 0); on the default wall's plane)
    # Before the first answer: wait until each listed publisher has matched this
    # many subscribers (TOPIC=N; [""] = none): the simulator's command
    # subscription, plus a recorder's (the runner sets them).
    expected_subscribers: ["/effort_controller/commands=1"]   # (read-only)
    trajectory_duration: 0.0              # s; > 0: quintic from the first measured state to the target
    f_desired: [0.0, 10.0, 0.0]           # N, base_link, force laws: the environment's force on
                                          #   the end-effector (10 N against the default wall,
                                          #   whose outward normal is +y)
    constraint_normal: [0.0, 0.0, 0.0]   # hybrid_force_motion: the force-controlled axis [base_link];
                                          #   (0, 0, 0) = the direction of f_desired
    robot_description_file: ""            # the robot YAML the controller believes; "" = the packaged
                                          #   robot.yaml (read-only)
    payload_mass: 0.0                     # kg, >= 0: a point mass at the end-effector origin added to
                                          #   the last link of that model (read-only)
    compliance_mode: passive              # compliance: passive | active
    orientation_desired: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]   # R_d, row-major (active compliance)
