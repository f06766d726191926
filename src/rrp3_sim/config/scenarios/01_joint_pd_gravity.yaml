name: joint_pd_gravity
description: "Report 5.1: PD control with gravity compensation in joint space"
duration: 3.0
simulator:
  initial_positions: [0.0, -0.15, 0.0]
controller:
  controller: joint_pd_gravity
  q_desired: [0.8, -0.05, 0.6]
