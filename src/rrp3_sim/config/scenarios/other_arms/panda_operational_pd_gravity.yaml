name: panda_operational_pd_gravity
description: "Other arms, Panda: PD control with gravity compensation in the operational space (a 3-D point; the null space holds the rest pose)"
duration: 3.0
robot:
  description_file: package://rrp3_description/urdf/panda.urdf
  tip_link: panda_link8
simulator:
  initial_positions: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  safe_damping: [5.0, 5.0, 5.0, 5.0, 1.0, 1.0, 0.2]
controller:
  controller: operational_pd_gravity
  q_rest: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]   # null-space posture: the start, Franka's ready pose
  x_desired: [0.45, 0.15, 0.45]
  trajectory_duration: 1.5
  kp: [800.0, 800.0, 800.0]   # N/m
  kd: [80.0, 80.0, 80.0]      # N s/m
