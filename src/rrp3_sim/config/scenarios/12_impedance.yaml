name: impedance
description: "Beyond the report, Siciliano 9.3: active impedance control with force measurement, against the elastic wall"
duration: 3.0
simulator:
  wall: {enabled: true, point: [0.0, -0.45, 0.15], normal: [0.0, 1.0, 0.0], stiffness: 3000.0, damping: 20.0}
controller:
  controller: impedance
  x_desired: [0.42, -0.47, 0.17]
  trajectory_duration: 1.0
