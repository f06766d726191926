name: panda_compliance_passive
description: "Other arms, Panda: passive compliance pressing on an elastic table at z = 0.3 m"
duration: 3.0
robot:
  description_file: package://rrp3_description/urdf/panda.urdf
  tip_link: panda_link8
simulator:
  initial_positions: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  safe_damping: [5.0, 5.0, 5.0, 5.0, 1.0, 1.0, 0.2]
  wall: {enabled: true, point: [0.0, 0.0, 0.3], normal: [0.0, 0.0, 1.0], stiffness: 5000.0, damping: 50.0}
controller:
  controller: compliance
  q_rest: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]   # null-space posture: the start, Franka's ready pose
  compliance_mode: passive
  x_desired: [0.45, 0.0, 0.28]   # 0.02 m below the table
  trajectory_duration: 1.5
  kp: [800.0, 800.0, 800.0]   # N/m
  kd: [80.0, 80.0, 80.0]      # N s/m
