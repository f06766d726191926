name: panda_joint_pd_gravity
description: "Other arms, Franka Emika Panda (7 joints, urdf/panda.urdf): PD control with gravity compensation in joint space"
duration: 3.0
robot:
  description_file: package://rrp3_description/urdf/panda.urdf
  tip_link: panda_link8
simulator:
  initial_positions: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]   # Franka's ready pose
  safe_damping: [5.0, 5.0, 5.0, 5.0, 1.0, 1.0, 0.2]
controller:
  controller: joint_pd_gravity
  q_desired: [0.4, -0.4, 0.3, -1.9, 0.3, 1.9, 0.5]
  trajectory_duration: 1.5
  kp: [200.0, 200.0, 150.0, 150.0, 20.0, 20.0, 5.0]   # N m/rad (w_n 10-30 rad/s on the ready pose's B)
  kd: [20.0, 30.0, 20.0, 20.0, 2.0, 2.0, 0.5]         # N m s/rad
