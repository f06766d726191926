"""The suite's ROS interface names and conventions, defined once.

Every node, test, launch file and the recorder take topic names and frame
names from here. Nothing in this module imports rclpy.

Conventions (README, "Interfaces"):

Topic names are relative, as ros2_control's are: a node started in a
namespace (``--ros-args -r __ns:=/arm1``) publishes and subscribes under it
(``/arm1/joint_states``, ...). With no namespace they resolve to the names
below.

* ``/joint_states`` (sensor_msgs/JointState): position [rad | m], velocity
  [rad/s | m/s], effort [N m | N] = the effort the plant actually applied
  (after saturation) over the step that ended at the stamp.
* ``/effort_controller/commands`` (std_msgs/Float64MultiArray): one effort per
  joint, in joint order, as ros2_control's forward_command_controller with the
  effort interface takes them.
* ``/ft_sensor/wrench`` (geometry_msgs/WrenchStamped): the wrench that the
  environment exerts ON the end-effector, at the end-effector point, expressed
  in the base frame (``frame_id: base_link``), as a wrist F/T sensor reports it.
  Pushing into a wall whose outward normal is -x reads force.x < 0.
* ``/ee_pose`` (geometry_msgs/PoseStamped): the end-effector frame in base_link.
* ``/clock`` (rosgraph_msgs/Clock): the simulation's time; relative too
  (``/arm1/clock``), see CLOCK_REMAP.
"""
from __future__ import annotations

from typing import Optional

JOINT_STATES = 'joint_states'
EFFORT_COMMANDS = 'effort_controller/commands'
WRENCH = 'ft_sensor/wrench'
EE_POSE = 'ee_pose'
#: Relative like the others: each simulator publishes the clock of its
#: namespace, and the suite's nodes follow that one (CLOCK_REMAP).
CLOCK = 'clock'
#: The controller node's state topic, relative to the node (``~/state``).
CONTROLLER_STATE = '~/state'
#: Optional reference topics of the controller node.
JOINT_REFERENCE = '~/reference'
POSITION_REFERENCE = '~/position_reference'
FORCE_REFERENCE = '~/wrench_reference'

SIMULATOR_NODE = 'simulator'
CONTROLLER_NODE = 'controller'
RECORDER_NODE = 'recorder'
#: ~/state of the controller node under its default name, relative to the
#: namespace (``/controller/state`` with none).
CONTROLLER_STATE_TOPIC = f'{CONTROLLER_NODE}/state'

#: The type of each of the suite's topics, by relative name.
SUITE_TYPES = {
    JOINT_STATES: 'sensor_msgs/msg/JointState',
    WRENCH: 'geometry_msgs/msg/WrenchStamped',
    EFFORT_COMMANDS: 'std_msgs/msg/Float64MultiArray',
    CONTROLLER_STATE_TOPIC: 'rrp3_msgs/msg/ControllerState',
    CLOCK: 'rosgraph_msgs/msg/Clock',
    EE_POSE: 'geometry_msgs/msg/PoseStamped',
}

#: rclpy's TimeSource subscribes to the absolute ``/clock``. The suite's nodes
#: are created with this local remap rule (rrp3_ros.naming.suite_node), which
#: rcl expands in the node's namespace: a node in ``/arm1`` with use_sim_time
#: follows ``/arm1/clock``, the clock of the simulator beside it; with no
#: namespace it is ``/clock`` as before (README, "Interfaces").
CLOCK_RULE = ('/clock', CLOCK)
CLOCK_REMAP = ('--ros-args', '-r', ':='.join(CLOCK_RULE))


def qualify(name: str, namespace: str = '/', node: str = '') -> str:
    """``name`` fully qualified as rcl resolves it for a node named ``node``
    in ``namespace`` (no remapping): an absolute name stays, a relative one
    is put under the namespace, ``~`` is the node's own name. Pure; a node
    has ``node.resolve_topic_name`` for the same with its remap rules."""
    if not isinstance(name, str) or not name:
        raise ValueError(f'topic name {name!r}: expected a non-empty string')
    if not isinstance(namespace, str) or not namespace.startswith('/'):
        raise ValueError(f'namespace {namespace!r}: expected an absolute namespace such as /arm1')
    ns = namespace.rstrip('/')
    if name.startswith('/'):
        return name
    if name == '~' or name.startswith('~/'):
        if not node:
            raise ValueError(f'topic name {name}: a private name needs the node\'s name')
        return f'{ns}/{node}{name[1:]}'
    return f'{ns}/{name}'


def suite_topics(namespace: str = '/') -> dict:
    """The suite's topics fully qualified in ``namespace``, with their types:
    what a recorder started in that namespace records by default."""
    return {qualify(t, namespace): typename for t, typename in SUITE_TYPES.items()}


#: The suite's topics with no namespace (``/joint_states``, ...): the names in
#: the bags of the experiment runner and of the fast mode.
SUITE_TOPICS = suite_topics('/')

BASE_FRAME = 'base_link'
EE_FRAME = 'ee_link'

# ---------------------------------------------------------------------------
# Lockstep tag. A controller may tag its Float64MultiArray answer with the
# stamp of the JointState it answers, in layout.dim[0].label. forward_command_
# controller ignores the layout, so a tagged command is still a valid
# ros2_control command. Tagged answers are matched to their state exactly;
# untagged answers are taken in order (README, "Lockstep protocol").
# ---------------------------------------------------------------------------
TAG_PREFIX = 'stamp='


def stamp_to_ns(sec: int, nanosec: int) -> int:
    """A builtin_interfaces/Time as integer nanoseconds."""
    return int(sec) * 1_000_000_000 + int(nanosec)


def ns_to_stamp(ns: int) -> tuple[int, int]:
    """Integer nanoseconds as (sec, nanosec)."""
    return int(ns) // 1_000_000_000, int(ns) % 1_000_000_000


def make_tag(stamp_ns: int) -> str:
    """The label that ties a command to the JointState stamped ``stamp_ns``."""
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)     # ns_to_stamp, inlined (once per step)
    return f'{TAG_PREFIX}{sec}.{nsec:09d}'


def parse_tag(label: str) -> Optional[int]:
    """The stamp (ns) a label names, or None for a label that is no tag."""
    if not label.startswith(TAG_PREFIX):
        return None
    body = label[len(TAG_PREFIX):]
    sec, dot, nsec = body.partition('.')
    if not dot or not sec.isdigit() or not nsec.isdigit() or len(nsec) != 9:
        return None
    return stamp_to_ns(int(sec), int(nsec))

#: History depth of the suite's publishers (reliable, keep-last). A reliable
#: subscriber that falls behind by up to this many messages (10 s at 1 kHz),
#: such as the recorder on a busy machine, still receives every message.
PUBLISHER_DEPTH = 10000
#: The QoS every publisher of the simulator and the controller offers (the
#: one source: the nodes build their publishers from it, the fast mode's bag
#: lists it as the recorder finds it on the graph).
PUBLISHER_QOS = {'history': 'keep_last', 'depth': PUBLISHER_DEPTH, 'reliability': 'reliable',
                 'durability': 'volatile'}
#: History depth of the control path's subscriptions (the simulator's
#: commands, the controller's joint states and wrenches): reliable, keep-last
#: 1, so a late loop acts on the latest value and never on a queue of old
#: ones (ros2_control's realtime buffers hold one value too). A reliable
#: depth-1 reader matches any reliable publisher, whatever its depth.
CONTROL_DEPTH = 1
