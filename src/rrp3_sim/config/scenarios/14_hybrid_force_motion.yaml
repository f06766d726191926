name: hybrid_force_motion
description: "Beyond the report, Siciliano 9.7: hybrid force/motion control, 10 N on the wall while moving along it"
duration: 3.5
simulator:
  initial_positions: [0.0, -0.09, 0.0]   # the end-effector on the wall's plane
  wall: {enabled: true, point: [0.0, -0.45, 0.15], normal: [0.0, 1.0, 0.0], stiffness: 2000.0, damping: 20.0}
controller:
  controller: hybrid_force_motion
  f_desired: [0.0, 10.0, 0.0]            # constraint normal: its direction (+y)
  x_desired: [0.35, -0.45, 0.22]         # tracked in the wall's plane (x, z)
  trajectory_duration: 2.0
