# The two-link planar arm of Siciliano, Sciavicco, Villani, Oriolo, "Robotics:
# Modelling, Planning and Control" (Springer 2009), in the layout of robot.yaml
# (see that file's header).
#
# Source: the model of sec. 7.3.2 ("Two-link planar arm", B, C, g in eq. 7.82
# and the equations after it) with the numbers of its simulations (sec. 7.3.2's
# example and sec. 8.7, "Comparison among various control schemes"):
#   a1 = a2 = 1 m (link lengths), l1 = l2 = 0.5 m (joint axis to centre of mass),
#   m_l1 = m_l2 = 50 kg, I_l1 = I_l2 = 10 kg m^2 (about the centre of mass,
#   about the axis normal to the plane), motors k_r1 = k_r2 = 100,
#   m_m1 = m_m2 = 5 kg, I_m1 = I_m2 = 0.01 kg m^2.
# The rotor of joint 2 sits on link 1 at joint 2 (frame 1's origin), as in the
# book (our motor model, README "Units, frames, conventions").
#
# The book draws the arm in its x0-y0 plane with gravity along -y0.  Here
# base_dh (alpha = pi/2) turns that plane into the base x-z plane: frame 0's
# x0 = base x, y0 = base z (up, REP 103), z0 = -base y (the joint axes), so
# q1 is link 1's angle up from the horizontal base x axis, q2 link 2's angle
# from link 1, and gravity (0, 0, -9.81) in base_link is the book's -g y0.
#
# Ours, not the book's (it gives none): the link tensors' in-plane components
# (ixx, iyy; they never enter the planar dynamics: every joint axis is normal
# to the plane), the joint ranges, velocity and effort limits and the rest
# pose.  Efforts are joint-side (tau = k_r tau_m): holding the stretched arm
# horizontal takes g1 = (m_l1 l1 + m_m2 a1 + m_l2 a1 + m_l2 l2) 9.81
# = 1030.05 N m at joint 1 and 245.25 N m at joint 2; the limits leave room
# for acceleration above that.
name: planar2r
base_frame: base_link
ee_frame: ee_link
gravity: [0.0, 0.0, -9.81]

# The rest pose: link 1 hanging 45 degrees below the horizontal, the elbow
# bent by 90 degrees (away from the stretched-arm singularity q2 = 0).
home: [-pi/4, pi/2]

base_dh: {a: 0.0, alpha: pi/2, d: 0.0, theta: 0.0}

joints:
  - name: joint1
    type: revolute
    dh: {a: 1.0, alpha: 0.0, d: 0.0, theta: 0.0}
    limits: {lower: -pi, upper: pi, velocity: 3.0, effort: 2500.0}
    link:
      name: link1
      mass: 50.0
      com: [-0.5, 0.0, 0.0]      # m, in DH frame 1 (l1 = 0.5 m from joint 1, a1 - l1 from joint 2)
      inertia: {ixx: 1.0, iyy: 10.0, izz: 10.0, ixy: 0.0, ixz: 0.0, iyz: 0.0}
    motor: {gear_ratio: 100.0, rotor_inertia: 0.01, rotor_mass: 5.0}
    friction: {viscous: 0.0, coulomb: 0.0}

  - name: joint2
    type: revolute
    dh: {a: 1.0, alpha: 0.0, d: 0.0, theta: 0.0}
    limits: {lower: -5*pi/6, upper: 5*pi/6, velocity: 3.0, effort: 1000.0}
    link:
      name: link2
      mass: 50.0
      com: [-0.5, 0.0, 0.0]      # m, in DH frame 2
      inertia: {ixx: 1.0, iyy: 10.0, izz: 10.0, ixy: 0.0, ixz: 0.0, iyz: 0.0}
    motor: {gear_ratio: 100.0, rotor_inertia: 0.01, rotor_mass: 5.0}
    friction: {viscous: 0.0, coulomb: 0.0}

# frame 2 -> end-effector: the tip of link 2, frame 2 as it is.
ee_dh: {a: 0.0, alpha: 0.0, d: 0.0, theta: 0.0}
