# Monte-Carlo: joint inverse dynamics (report 5.2) against the adaptive law
# when the arm carries a payload the controller's model does not know: the
# simulator's payload_mass is drawn at random, the controller's stays at its
# nominal value (0 kg). The same 50 payloads for both laws.
# Needs the `adaptive` law and the `payload_mass` parameter (issue 10).
#   sweep payload_monte_carlo --out runs/sweep_payload
scenario: joint_inverse_dynamics
grid:
  controller.controller: [joint_inverse_dynamics, adaptive]
random:
  samples: 50
  seed: 1
  keys:
    simulator.payload_mass: {uniform: [0.0, 2.0]}      # kg
figures:
  - error.final_norm
  - error.rms_norm
