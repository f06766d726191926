name: joint_inverse_dynamics
description: "Report 5.2: inverse dynamics control in joint space, tracking a quintic"
duration: 3.0
simulator:
  initial_positions: [0.0, -0.15, 0.0]
controller:
  controller: joint_inverse_dynamics
  q_desired: [0.8, -0.05, 0.6]
  trajectory_duration: 2.0
