name: joint_inverse_dynamics_payload
description: "Beyond the report, Siciliano 8.5: inverse dynamics control on a wrong model (the arm carries a 1 kg payload the controller does not know)"
duration: 4.0
simulator:
  payload_mass: 1.0
controller:
  controller: joint_inverse_dynamics
  q_desired: [0.8, -0.05, 0.6]
  trajectory_duration: 2.0
