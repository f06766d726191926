name: planar2r_compliance_passive
description: "Other arms, planar 2R: passive compliance against an elastic wall at x = 1.3 m"
duration: 8.0
robot:
  description_file: package://rrp3_description/config/planar2r.yaml
simulator:
  initial_positions: [-0.7853981633974483, 2.356194490192345]    # the tip at (0.71, 0, 0.29) m
  safe_damping: [200.0, 100.0]
  wall: {enabled: true, point: [1.3, 0.0, 0.0], normal: [-1.0, 0.0, 0.0], stiffness: 5000.0, damping: 50.0}
controller:
  controller: compliance
  compliance_mode: passive
  task_axes: xz
  x_desired: [1.4, 0.0, 0.3]   # 0.1 m behind the wall
  trajectory_duration: 2.0
  kp: [2000.0, 2000.0]     # N/m, per task axis (x, z)
  kd: [1500.0, 1500.0]     # N s/m
