name: adaptive_payload
description: "Beyond the report, Siciliano 8.5.4: Slotine-Li adaptive control on the same wrong model (unknown 1 kg payload)"
duration: 4.0
simulator:
  payload_mass: 1.0
controller:
  controller: adaptive
  q_desired: [0.8, -0.05, 0.6]
  trajectory_duration: 2.0
