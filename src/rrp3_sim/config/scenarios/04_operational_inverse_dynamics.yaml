name: operational_inverse_dynamics
description: "Report 5.4: inverse dynamics control in the operational space, reachable target (quintic)"
duration: 3.0
controller:
  controller: operational_inverse_dynamics
  x_desired: [0.50, -0.25, 0.28]
  trajectory_duration: 1.5
