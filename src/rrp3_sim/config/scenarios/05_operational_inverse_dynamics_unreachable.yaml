name: operational_inverse_dynamics_unreachable
description: "Report 5.4: inverse dynamics in the operational space, target above the workspace (bounded, steady error)"
duration: 4.0
controller:
  controller: operational_inverse_dynamics
  x_desired: [0.40, -0.25, 0.50]
