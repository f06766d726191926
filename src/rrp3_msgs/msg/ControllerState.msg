# The state of an rrp3 controller, published on the controller's ~/state topic
# once for every effort command it sends.

# stamp: the stamp of the sensor_msgs/JointState this command answers.
# frame_id: the frame of the task-space vectors below (base_link), or empty
# for joint space.
std_msgs/Header header

# The control law, e.g. "joint_pd_gravity" or "force_inner_position".
string controller

# Which space reference, measurement and error live in.
uint8 SPACE_JOINT = 0   # joint positions: rad (revolute), m (prismatic)
uint8 SPACE_TASK = 1    # end-effector position: m, in header.frame_id
uint8 space

float64[] reference     # the desired value at header.stamp
float64[] measurement   # the measured value at header.stamp
float64[] error         # reference - measurement

# The joint efforts commanded (N m for revolute joints, N for prismatic), as
# sent on /effort_controller/commands.
float64[] effort

# Force schemes only (force_valid false otherwise). Both are the force that
# the environment exerts on the end-effector, in the base frame, in N: the
# convention of /ft_sensor/wrench.
bool force_valid
geometry_msgs/Vector3 force_desired
geometry_msgs/Vector3 force_measured

# Adaptive laws only (empty otherwise): the current estimate of the dynamic
# parameters, link by link (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy,
# I_yz, I_zz; kg, kg m, kg m^2, in the link's DH frame, inertia about its origin).
float64[] parameter_estimate
