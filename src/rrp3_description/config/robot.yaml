# The RRP3 arm: the single source of truth for its parameters.
#
# Every other file of the project (the model library, the URDF, the simulator,
# the controllers, the benchmarks) reads this file; none repeats its numbers.
# Units are SI (REP 103): metres, radians, kilograms, kg m^2, N, N m.
#
# Angles may be written as numbers (radians) or as simple multiples of pi:
# "pi", "-pi/2", "3*pi/4".
#
# DH convention: standard (Siciliano et al., sec. 2.8.2),
#   A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha).
# For a revolute joint theta = q + theta (the row's theta is an offset); for a
# prismatic joint d = q + d (the row's d is an offset).
name: rrp3
base_frame: base_link          # REP 105/144 name of the fixed base frame
ee_frame: ee_link              # the end-effector (n-s-a) frame

gravity: [0.0, 0.0, -9.81]     # m/s^2, in the base frame (z up)

# The rest pose [rad, m, rad]: the simulator's default initial state.
home: [0.0, -0.15, 0.0]
# The damping of the simulator's safe hold tau = g(q) - D q' (gravity_hold) when
# commands are stale [N m s/rad, N s/m, N m s/rad]; an arm without one gets
# B_ii(home) / 0.2 s (rrp3_description.Robot.hold_damping).
hold_damping: [2.0, 20.0, 0.5]

# base_link -> frame 0: the base column of height l_b.
base_dh: {a: 0.0, alpha: 0.0, d: 0.15, theta: 0.0}

joints:
  - name: joint1
    type: revolute               # about z0 (vertical)
    dh: {a: 0.4, alpha: pi/2, d: 0.0, theta: 0.0}
    limits: {lower: -pi, upper: pi, velocity: 10.0, effort: 60.0}
    link:
      name: link1
      mass: 2.0
      com: [-0.2, 0.0, 0.0]      # m, in DH frame 1
      inertia: {ixx: 0.0004, iyy: 0.24, izz: 0.24, ixy: 0.0, ixz: 0.0, iyz: 0.0}  # about the CoM, frame-1 axes
    motor: {gear_ratio: 0.0, rotor_inertia: 0.0, rotor_mass: 0.0}
    friction: {viscous: 0.0, coulomb: 0.0}

  - name: joint2
    type: prismatic              # along z1 (horizontal)
    dh: {a: 0.0, alpha: -pi/2, d: 0.3, theta: pi/2}
    limits: {lower: -0.3, upper: 0.0, velocity: 2.0, effort: 100.0}
    link:
      name: link2
      mass: 2.0
      com: [0.0, 0.15, 0.0]      # m, in DH frame 2
      inertia: {ixx: 0.01515, iyy: 0.0601, izz: 0.0453, ixy: 0.0, ixz: 0.0, iyz: 0.0}
    motor: {gear_ratio: 0.0, rotor_inertia: 0.0, rotor_mass: 0.0}
    friction: {viscous: 0.0, coulomb: 0.0}

  - name: joint3
    type: revolute               # about z2
    dh: {a: 0.24, alpha: 0.0, d: 0.0, theta: -pi/2}
    limits: {lower: -pi, upper: pi, velocity: 10.0, effort: 30.0}
    link:
      name: link3
      mass: 2.0
      com: [-0.12, 0.0, 0.0]     # m, in DH frame 3
      inertia: {ixx: 0.0004, iyy: 0.0864, izz: 0.0864, ixy: 0.0, ixz: 0.0, iyz: 0.0}
    motor: {gear_ratio: 0.0, rotor_inertia: 0.0, rotor_mass: 0.0}
    friction: {viscous: 0.0, coulomb: 0.0}

# frame 3 -> end-effector: turns frame 3 into the n-s-a frame (approach = link 3).
ee_dh: {a: 0.0, alpha: pi/2, d: 0.0, theta: pi/2}
