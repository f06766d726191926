"""The viewer node: a live Foxglove view of a running suite (foxglove-sdk's WebSocket server).

Serves ws://host:port (protocol foxglove.sdk.v1) for the Foxglove app, web or
desktop, and any client of the protocol:

* every suite topic as a ``cdr`` channel with its ``ros2msg`` schema (the
  definition with its dependencies, as rosbag2 writes it), the received CDR
  bytes forwarded as they are, logged at the message's sim time;
* ``/robot_description`` (std_msgs/msg/String): the URDF of the simulated
  robot (``robot_description_file``), sent again to each client that
  subscribes;
* ``/tf`` (foxglove.FrameTransforms): one transform per URDF joint, from
  ``/joint_states`` through the model's forward kinematics, and ``/viewer/arm``
  (foxglove.SceneUpdate): the arm drawn as a line through its frames;
* the Time capability: sim time from ``/clock``;
* the Parameters capability: the parameters of ``parameter_nodes`` through
  their parameter services (as ``ros2 param`` does); a set goes through the
  node's own validation and a refusal comes back as a status message;
* ClientPublish on the controller's reference topics (CDR); malformed CDR is
  refused with a status message.

The ROS subscriptions exist only while a client is subscribed (no client,
no cost), and they are best effort: the suite's reliable publishers never
wait for the viewer. The server drops the oldest messages for a client that
does not keep up (foxglove-sdk's per-client backlog), so nothing here blocks.
A port in use is an error at start (exit status 2).
"""
from __future__ import annotations

import queue
import sys
import threading
import time
from typing import Optional

from rrp3_ros import interfaces as itf
from rrp3_ros import settings as st
from rrp3_ros.lifecycle import final_log, install_stop_signals, stop_requested
from rrp3_ros.messages import message_class
from rrp3_ros.naming import resolved, suite_node, suite_topics_of
from rrp3_ros.parameters import ValidatedParameters, print_help_if_asked
from rrp3_ros.spin import drain
from rrp3_ros.validation import ParameterValueError

from ..bag import SUITE_TOPICS, message_definition, stamp_reader, typestore
from ..frames import UrdfFrames
from ..settings import viewer_cross_check, viewer_schema

NODE = 'viewer'
ROBOT_DESCRIPTION = '/robot_description'
TRANSFORMS = '/tf'
ARM = '/viewer/arm'
#: The topics a client may publish on (ClientPublish), with their types.
REFERENCE_TOPICS = {
    f'/{itf.CONTROLLER_NODE}/{itf.JOINT_REFERENCE[2:]}': 'trajectory_msgs/msg/JointTrajectoryPoint',
    f'/{itf.CONTROLLER_NODE}/{itf.POSITION_REFERENCE[2:]}': 'geometry_msgs/msg/PointStamped',
    f'/{itf.CONTROLLER_NODE}/{itf.FORCE_REFERENCE[2:]}': 'geometry_msgs/msg/WrenchStamped',
}
#: A parameter request waits this long at most for a node's answer (wall s),
#: asking again every PARAM_RETRY_S (a first request can go unanswered while
#: the service's response writer is still unmatched).
PARAM_TIMEOUT_S = 10.0
PARAM_RETRY_S = 2.0
#: A node whose parameter services are not on the graph within this long
#: (wall s) is said to be not running (a node just started gets this long).
SERVICES_WAIT_S = 2.0
#: Sim time goes to the clients at most this often (wall s).
TIME_PERIOD_S = 0.01
#: The main loop takes what arrived at most this often (wall s): each wake-up
#: of rclpy's executor costs ~0.5 ms of CPU whatever it brings, and each
#: subscription's callback takes everything pending on its topic at once (a
#: batch of ~20 messages of a 1 kHz topic, within the subscriptions' depth).
BATCH_S = 0.02
#: Said once the server listens (tests and the experiment runner read it).
LISTENING_LOG = 'viewer: serving ws://'

# --- parameters: ROS <-> Foxglove ------------------------------------------------------------

def to_foxglove(name: str, value_msg):
    """A ROS ParameterValue message as a foxglove.Parameter named name (None if unset)."""
    import foxglove
    from rclpy.parameter import parameter_value_to_python
    from rcl_interfaces.msg import ParameterType as PT
    t = value_msg.type
    if t == PT.PARAMETER_NOT_SET:
        return None
    value = parameter_value_to_python(value_msg)
    if t == PT.PARAMETER_DOUBLE:
        return foxglove.Parameter(name, value=float(value), type=foxglove.ParameterType.Float64)
    if t == PT.PARAMETER_DOUBLE_ARRAY:
        return foxglove.Parameter(name, value=[float(x) for x in value],
                                  type=foxglove.ParameterType.Float64Array)
    if t == PT.PARAMETER_BYTE_ARRAY:
        return foxglove.Parameter(name, value=bytes(value), type=foxglove.ParameterType.ByteArray)
    if t in (PT.PARAMETER_BOOL_ARRAY, PT.PARAMETER_INTEGER_ARRAY, PT.PARAMETER_STRING_ARRAY):
        value = list(value)
    return foxglove.Parameter(name, value=value)


def to_ros(name: str, value, declared: Optional[int]):
    """A value a client sent as an rclpy Parameter; declared: the ROS type the node
    declared (an integer for a double, as `ros2 param set` sends one, becomes
    that double). ValueError naming what is wrong for a value no ROS type holds."""
    from rclpy.parameter import Parameter
    from rcl_interfaces.msg import ParameterType as PT
    T = Parameter.Type
    if value is None:
        raise ValueError('no value')
    if isinstance(value, (list, tuple)):
        value = list(value)
        if not value:
            kinds = {PT.PARAMETER_BOOL_ARRAY: T.BOOL_ARRAY, PT.PARAMETER_INTEGER_ARRAY: T.INTEGER_ARRAY,
                     PT.PARAMETER_DOUBLE_ARRAY: T.DOUBLE_ARRAY, PT.PARAMETER_STRING_ARRAY: T.STRING_ARRAY}
            if declared not in kinds:
                raise ValueError('an empty array of unknown type')
            return Parameter(name, kinds[declared], [])
        if declared == PT.PARAMETER_DOUBLE_ARRAY and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
            return Parameter(name, T.DOUBLE_ARRAY, [float(x) for x in value])
        for kind, ptype in ((bool, T.BOOL_ARRAY), (int, T.INTEGER_ARRAY), (float, T.DOUBLE_ARRAY),
                            (str, T.STRING_ARRAY)):
            if all(type(x) is kind for x in value):
                return Parameter(name, ptype, value)
        if all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
            return Parameter(name, T.DOUBLE_ARRAY, [float(x) for x in value])
        raise ValueError(f'an array of mixed types {value!r}')
    if isinstance(value, bytes):
        return Parameter(name, T.BYTE_ARRAY, list(value))
    if isinstance(value, dict):
        raise ValueError('a dictionary (ROS 2 parameters have none)')
    if declared == PT.PARAMETER_DOUBLE and isinstance(value, int) and not isinstance(value, bool):
        return Parameter(name, T.DOUBLE, float(value))
    return Parameter(name, value=value)


def split_name(full: str) -> tuple[str, str]:
    """'/controller.kp' -> ('controller', 'kp'); ValueError otherwise."""
    if not full.startswith('/') or '.' not in full:
        raise ValueError(f'{full!r} is not a parameter name of the form /NODE.PARAM')
    node, _, param = full[1:].partition('.')
    if not node or not param:
        raise ValueError(f'{full!r} is not a parameter name of the form /NODE.PARAM')
    return node, param


class Viewer:
    """The node, the server and the bridge between them (see the module's docstring)."""

    def __init__(self) -> None:
        import foxglove
        from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel
        from rclpy.parameter_client import AsyncParameterClient

        self.node = suite_node(NODE)
        self.log = self.node.get_logger()
        self.params = ValidatedParameters(self.node, viewer_schema(), viewer_cross_check)
        s = self.params.settings
        self.frames = UrdfFrames(s['robot'])
        self.frames_period_s = s['frames_period_s']
        self.lock = threading.Lock()
        self.todo: queue.SimpleQueue = queue.SimpleQueue()
        self.subscribers: dict[str, int] = {}          # channel topic -> subscribed clients
        self.ros_subs: dict = {}                       # ROS topic -> subscription
        self.counts = {'relayed': 0, 'refused': 0, 'published': 0}
        self.clock_ns = 0
        self.failed = 0
        self._time_sent_ns = -1
        self._time_sent_at = 0.0
        self._frames_at = 0.0
        self._joint_index = None

        # The suite's topics in the viewer's namespace (/arm1/joint_states, ...).
        self.suite = suite_topics_of(self.node)
        self.js_topic, self.clock_topic = (resolved(self.node, t) for t in (itf.JOINT_STATES, itf.CLOCK))
        self.channels = {}
        for topic, typename in self.suite.items():
            self.channels[topic] = foxglove.Channel(topic, message_encoding='cdr', schema=foxglove.Schema(
                name=typename, encoding='ros2msg', data=message_definition(typename)))
        self.channels[ROBOT_DESCRIPTION] = foxglove.Channel(
            ROBOT_DESCRIPTION, message_encoding='cdr', schema=foxglove.Schema(
                name='std_msgs/msg/String', encoding='ros2msg',
                data=message_definition('std_msgs/msg/String')))
        self.tf_channel = FrameTransformsChannel(TRANSFORMS)
        self.arm_channel = SceneUpdateChannel(ARM)
        from rclpy.serialization import serialize_message
        from std_msgs.msg import String
        self.urdf_cdr = serialize_message(String(data=self.frames.urdf))
        self.param_clients = {n: AsyncParameterClient(self.node, n) for n in s['nodes']}
        self.declared: dict[tuple[str, str], int] = {}
        self.client_channels: dict[tuple[int, int], tuple[str, type]] = {}
        self.publishers: dict = {}

        from foxglove.websocket import Capability
        try:
            self.server = foxglove.start_server(
                name='rrp3', host=s['host'], port=s['port'], server_listener=Listener(self),
                capabilities=[Capability.ClientPublish, Capability.Parameters, Capability.Time],
                supported_encodings=['cdr'])
        except RuntimeError as e:
            raise ParameterValueError(f'port: cannot serve on {s["host"]}:{s["port"]}: {e}') from None
        self.url = f'ws://{s["host"]}:{self.server.port}'
        self.log.info(f'{LISTENING_LOG}{s["host"]}:{self.server.port} (robot {s["robot"].params.name}, '
                      f'joints {", ".join(self.frames.joint_names)}; parameters of '
                      f'{", ".join("/" + n for n in s["nodes"]) or "no node"})')

    # --- status to the clients -----------------------------------------------------------------
    def refuse(self, text: str) -> None:
        import foxglove
        self.counts['refused'] += 1
        self.log.warning(text)
        self.server.publish_status(text, foxglove.StatusLevel.Error)

    # --- subscriptions (called from the main loop) --------------------------------------------
    def wanted_ros_topics(self) -> set:
        with self.lock:
            on = {t for t, n in self.subscribers.items() if n > 0}
        want = {t for t in on if t in self.suite}
        if on & {TRANSFORMS, ARM}:
            want.add(self.js_topic)
        if on:
            want.add(self.clock_topic)
        return want

    def update_subscriptions(self) -> None:
        """Follow the clients' subscriptions (the server's callbacks queue them)."""
        if self.todo.empty():
            return
        send_urdf = False
        while True:
            try:
                what = self.todo.get_nowait()
            except queue.Empty:
                break
            send_urdf |= what == ROBOT_DESCRIPTION
        want = self.wanted_ros_topics()
        for topic in list(self.ros_subs):
            if topic not in want:
                self.node.destroy_subscription(self.ros_subs.pop(topic))
        for topic in want - set(self.ros_subs):
            self.ros_subs[topic] = self._subscribe(topic)
        if send_urdf:
            # To every subscriber of /robot_description (the SDK targets sinks,
            # not clients): the one who just subscribed gets it, the others again.
            self.channels[ROBOT_DESCRIPTION].log(self.urdf_cdr, log_time=self.clock_ns)

    def _subscribe(self, topic: str):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        typename = self.suite[topic]
        cls = message_class(typename)
        channel = self.channels[topic]
        stamp_of = stamp_reader(typename)
        is_clock = topic == self.clock_topic
        is_states = topic == self.js_topic
        sub = None

        def handle(raw) -> None:
            own = stamp_of(raw)
            if is_clock and own is not None:
                self.clock_ns = own
                self._maybe_send_time()
            t = self.clock_ns if own is None else own
            channel.log(raw, log_time=t)
            self.counts['relayed'] += 1
            if is_states:
                self._maybe_send_frames(raw, t)

        def burst(raw) -> None:
            try:
                handle(raw)
                take = sub.handle.take_message
                while (got := take(cls, True)) is not None:
                    handle(got[0])
            except Exception as e:  # noqa: BLE001 - a bad message costs it, never the viewer
                self.failed += 1
                if self.failed == 1 or self.failed % 1000 == 0:
                    self.log.error(f'{topic}: message not relayed ({self.failed} so far): {e!r}')
        # Best effort: a reliable publisher never waits for (nor repairs) this reader.
        sub = self.node.create_subscription(cls, topic, burst, QoSProfile(
            depth=100, reliability=ReliabilityPolicy.BEST_EFFORT), raw=True)
        return sub

    def _maybe_send_time(self) -> None:
        now = time.monotonic()
        if self.clock_ns != self._time_sent_ns and now - self._time_sent_at >= TIME_PERIOD_S:
            self._time_sent_at = now
            self._time_sent_ns = self.clock_ns
            self.server.broadcast_time(self.clock_ns)

    def _maybe_send_frames(self, raw, t_ns: int) -> None:
        now = time.monotonic()
        if now - self._frames_at < self.frames_period_s:
            return
        with self.lock:
            wanted = self.subscribers.get(TRANSFORMS, 0) + self.subscribers.get(ARM, 0)
        if not wanted:
            return
        from rclpy.serialization import deserialize_message
        from sensor_msgs.msg import JointState
        self._frames_at = now
        msg = deserialize_message(raw, JointState)
        try:
            q = [msg.position[list(msg.name).index(n)] for n in self.frames.joint_names]
        except (ValueError, IndexError):
            return                      # not our joints: nothing to draw
        self.send_frames(q, t_ns)

    def send_frames(self, q, t_ns: int) -> None:
        import foxglove.messages as fm
        sec, nsec = itf.ns_to_stamp(t_ns)
        stamp = fm.Timestamp(sec, nsec)
        self.tf_channel.log(fm.FrameTransforms(transforms=[
            fm.FrameTransform(timestamp=stamp, parent_frame_id=tr.parent, child_frame_id=tr.child,
                              translation=fm.Vector3(x=tr.translation[0], y=tr.translation[1],
                                                     z=tr.translation[2]),
                              rotation=fm.Quaternion(x=tr.rotation[0], y=tr.rotation[1],
                                                     z=tr.rotation[2], w=tr.rotation[3]))
            for tr in self.frames.transforms(q)]), log_time=t_ns)
        skeleton = self.frames.skeleton(q)
        points = [fm.Point3(x=p[0], y=p[1], z=p[2]) for p in skeleton]
        self.arm_channel.log(fm.SceneUpdate(entities=[fm.SceneEntity(
            timestamp=stamp, frame_id=self.frames.base_frame, id='arm', frame_locked=False,
            lines=[fm.LinePrimitive(points=points, thickness=0.02,
                                    color=fm.Color(r=0.95, g=0.55, b=0.1, a=1.0))],
            spheres=[fm.SpherePrimitive(pose=fm.Pose(position=fm.Vector3(x=p[0], y=p[1], z=p[2]),
                                                     orientation=fm.Quaternion(x=0, y=0, z=0, w=1)),
                                        size=fm.Vector3(x=0.04, y=0.04, z=0.04),
                                        color=fm.Color(r=0.2, g=0.4, b=0.9, a=1.0))
                     for p in skeleton])]), log_time=t_ns)

    # --- parameters (called from the server's threads) ----------------------------------------
    def _wait(self, ask, what: str):
        """ask() -> a future; its result, asked again every PARAM_RETRY_S, or None."""
        end = time.monotonic() + PARAM_TIMEOUT_S
        futures = []
        while time.monotonic() < end:
            futures.append(ask())
            retry = min(end, time.monotonic() + PARAM_RETRY_S)
            while time.monotonic() < retry:
                done = next((f for f in futures if f.done()), None)
                if done is not None:
                    return done.result()
                time.sleep(0.005)
        self.refuse(f'{what}: no answer within {PARAM_TIMEOUT_S:g} s')
        return None

    def get_parameters(self, names: list[str]) -> list:
        wanted: dict[str, Optional[list[str]]] = {}
        if not names:
            wanted = {n: None for n in self.param_clients}
        for full in names:
            try:
                node, param = split_name(full)
            except ValueError as e:
                self.refuse(f'getParameters: {e}')
                continue
            if node not in self.param_clients:
                self.refuse(f'getParameters: {full}: the viewer serves the parameters of '
                            + ', '.join('/' + n for n in self.param_clients) + ' only')
                continue
            if wanted.get(node, []) is not None:
                wanted.setdefault(node, []).append(param)
        out = []
        for node, params in wanted.items():
            client = self.param_clients[node]
            if not client.wait_for_services(timeout_sec=SERVICES_WAIT_S):
                # Not on the graph: say so rather than wait PARAM_TIMEOUT_S.
                if params is not None:
                    self.refuse(f'getParameters: /{node} is not running (its parameter services '
                                'are not on the graph)')
                continue
            if params is None:
                listed = self._wait(lambda: client.list_parameters(), f'/{node}: list parameters')
                if listed is None:
                    continue
                params = sorted(listed.result.names)
            got = self._wait(lambda: client.get_parameters(params), f'/{node}: get parameters')
            if got is None:
                continue
            for name, value in zip(params, got.values):
                self.declared[(node, name)] = value.type
                p = to_foxglove(f'/{node}.{name}', value)
                if p is not None:
                    out.append(p)
        return out

    def set_parameters(self, parameters: list) -> list:
        by_node: dict[str, list] = {}
        for p in parameters:
            try:
                node, name = split_name(p.name)
                if node not in self.param_clients:
                    raise ValueError(f'{p.name}: the viewer serves the parameters of '
                                     + ', '.join('/' + n for n in self.param_clients) + ' only')
                by_node.setdefault(node, []).append(to_ros(name, p.get_value(),
                                                           self.declared.get((node, name))))
            except ValueError as e:
                self.refuse(f'setParameters: {p.name}: refused: {e}')
        asked = []
        for node, ros_params in by_node.items():
            client = self.param_clients[node]
            if not client.wait_for_services(timeout_sec=SERVICES_WAIT_S):
                self.refuse(f'setParameters: /{node} is not running (its parameter services are '
                            'not on the graph); nothing set')
                continue
            res = self._wait(lambda: client.set_parameters(ros_params), f'/{node}: set parameters')
            if res is None:
                continue
            for rp, r in zip(ros_params, res.results):
                if r.successful:
                    self.log.info(f'/{node}.{rp.name} set to {rp.value!r}')
                else:
                    self.refuse(f'/{node}.{rp.name}: refused by /{node}: {r.reason}')
            asked += [f'/{node}.{rp.name}' for rp in ros_params]
        # The values the nodes hold now (a refused one keeps its old value).
        return self.get_parameters(asked) if asked else []

    # --- client publish (called from the server's threads) ------------------------------------
    def advertise(self, client_id: int, channel) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        typename = REFERENCE_TOPICS.get(channel.topic)
        if typename is None:
            self.refuse(f'clientPublish: {channel.topic}: refused: a client may publish on '
                        + ', '.join(REFERENCE_TOPICS) + ' only')
            return
        if channel.encoding != 'cdr':
            self.refuse(f'clientPublish: {channel.topic}: refused: encoding {channel.encoding!r}; '
                        'the viewer takes cdr')
            return
        if channel.schema_name.replace('/msg/', '/') != typename.replace('/msg/', '/'):
            self.refuse(f'clientPublish: {channel.topic}: refused: schema {channel.schema_name!r}, '
                        f'the topic is {typename}')
            return
        cls = message_class(typename)
        with self.lock:
            if channel.topic not in self.publishers:
                self.publishers[channel.topic] = self.node.create_publisher(
                    cls, channel.topic, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
            self.client_channels[(client_id, channel.id)] = (channel.topic, cls)

    def unadvertise(self, client_id: int, channel_id: int) -> None:
        with self.lock:
            self.client_channels.pop((client_id, channel_id), None)

    def message_data(self, client_id: int, channel_id: int, data: bytes) -> None:
        from rclpy.serialization import deserialize_message
        with self.lock:
            known = self.client_channels.get((client_id, channel_id))
        if known is None:
            self.refuse(f'clientPublish: channel {channel_id} of client {client_id} was not '
                        'advertised, or was refused')
            return
        topic, cls = known
        try:
            msg = deserialize_message(bytes(data), cls)
        except Exception as e:  # noqa: BLE001 - rclpy raises its RMWError for bad CDR
            self.refuse(f'clientPublish: {topic}: malformed CDR for {cls.__module__.split(".")[0]}/'
                        f'msg/{cls.__name__} ({len(data)} bytes): {str(e).split(",")[0]}; not published')
            return
        self.publishers[topic].publish(msg)
        self.counts['published'] += 1

    def close(self) -> None:
        self.server.stop()
        final_log(NODE, f'viewer: stopped {self.url}: relayed {self.counts["relayed"]} messages, '
                  f'published {self.counts["published"]} from clients, refused {self.counts["refused"]} '
                  'requests')


class Listener:
    """foxglove-sdk's ServerListener: hands the server's events to the Viewer."""

    def __init__(self, viewer: Viewer) -> None:
        self.v = viewer

    def on_subscribe(self, client, channel) -> None:
        with self.v.lock:
            self.v.subscribers[channel.topic] = self.v.subscribers.get(channel.topic, 0) + 1
        self.v.todo.put(channel.topic)

    def on_unsubscribe(self, client, channel) -> None:
        with self.v.lock:
            self.v.subscribers[channel.topic] = max(0, self.v.subscribers.get(channel.topic, 0) - 1)
        self.v.todo.put(None)

    def on_client_advertise(self, client, channel) -> None:
        self.v.advertise(client.id, channel)

    def on_client_unadvertise(self, client, client_channel_id: int) -> None:
        self.v.unadvertise(client.id, client_channel_id)

    def on_message_data(self, client, client_channel_id: int, data: bytes) -> None:
        self.v.message_data(client.id, client_channel_id, data)

    def on_get_parameters(self, client, param_names, request_id=None):
        return self.v.get_parameters(list(param_names))

    def on_set_parameters(self, client, parameters, request_id=None):
        return self.v.set_parameters(list(parameters))


def _help() -> str:
    return st.help_text('viewer', __doc__.split('\n\n')[0].strip(), viewer_schema(),
                        'topics: subscribes (best effort, while a client is subscribed) to '
                     + ', '.join(SUITE_TOPICS) + '; publishes what clients send on '
                     + ', '.join(REFERENCE_TOPICS) + '\n')


def main(args=None) -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    argv = sys.argv if args is None else args
    print_help_if_asked(argv, _help, lambda _variant: st.defaults_file(viewer_schema()))
    install_stop_signals(args)
    viewer = None
    code = 0
    try:
        viewer = Viewer()
        ex = SingleThreadedExecutor()
        ex.add_node(viewer.node)
        while not stop_requested():
            viewer.update_subscriptions()
            ex.spin_once(timeout_sec=0.05)          # the first that is ready, then the others
            drain(ex)
            time.sleep(BATCH_S)
    except ParameterValueError as e:
        print(f'[ERROR] invalid parameter: {e}', file=sys.stderr, flush=True)
        code = 2
    finally:
        if viewer is not None and hasattr(viewer, 'server'):
            viewer.close()
        if viewer is not None:
            viewer.node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
