name: force_inner_position_pi
description: "Report 5.6.1, eq. 34: force control with an inner position loop, C_F = K_F + K_I/s (zero steady error)"
duration: 3.0
simulator:
  wall: {enabled: true, point: [0.0, -0.45, 0.15], normal: [0.0, 1.0, 0.0], stiffness: 2000.0, damping: 20.0}
controller:
  controller: force_inner_position
  x_desired: [0.40, -0.45, 0.15]
  f_desired: [0.0, 10.0, 0.0]
