name: operational_pd_gravity
description: "Report 5.3: PD control with gravity compensation in the operational space"
duration: 3.0
controller:
  controller: operational_pd_gravity
  x_desired: [0.45, -0.30, 0.20]
