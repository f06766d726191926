name: parallel_force_position
description: "Report 5.6.3: parallel force/position control"
duration: 3.0
simulator:
  wall: {enabled: true, point: [0.0, -0.45, 0.15], normal: [0.0, 1.0, 0.0], stiffness: 3000.0, damping: 20.0}
controller:
  controller: parallel_force_position
  x_desired: [0.42, -0.47, 0.17]
  f_desired: [0.0, 10.0, 0.0]
