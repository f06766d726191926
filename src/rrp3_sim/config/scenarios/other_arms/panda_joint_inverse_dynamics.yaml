name: panda_joint_inverse_dynamics
description: "Other arms, Panda: inverse dynamics control in joint space, a set-point step (error dynamics e'' + K_D e' + K_P e = 0)"
duration: 3.0
robot:
  description_file: package://rrp3_description/urdf/panda.urdf
  tip_link: panda_link8
simulator:
  initial_positions: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  safe_damping: [5.0, 5.0, 5.0, 5.0, 1.0, 1.0, 0.2]
controller:
  controller: joint_inverse_dynamics
  q_desired: [0.2, -0.5853981633974483, 0.2, -2.156194490192345, 0.2, 1.7707963267948966, 0.9853981633974483]   # ready + 0.2 rad each
  kp: [100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 100.0]   # 1/s^2 (w_n = 10 rad/s)
  kd: [12.0, 12.0, 12.0, 12.0, 12.0, 12.0, 12.0]          # 1/s (zeta = 0.6: 9.5 % overshoot)
