name: admittance
description: "Beyond the report, Siciliano 9.4: admittance control (impedance filter + inner motion loop, as ros2_control's admittance_controller), against the elastic wall"
duration: 3.0
simulator:
  wall: {enabled: true, point: [0.0, -0.45, 0.15], normal: [0.0, 1.0, 0.0], stiffness: 1500.0, damping: 20.0}
controller:
  controller: admittance
  x_desired: [0.42, -0.47, 0.17]
  trajectory_duration: 1.0
