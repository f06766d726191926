name: force_inner_velocity
description: "Report 5.6.2: force control with an inner velocity loop"
duration: 3.0
simulator:
  wall: {enabled: true, point: [0.0, -0.45, 0.15], normal: [0.0, 1.0, 0.0], stiffness: 2000.0, damping: 20.0}
controller:
  controller: force_inner_velocity
  x_desired: [0.42, -0.45, 0.17]
  f_desired: [0.0, 10.0, 0.0]
