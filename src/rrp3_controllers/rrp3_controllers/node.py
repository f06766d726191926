"""The controller node: one control law between /joint_states and the effort commands.

Thin wrapper: it turns messages into a Measurement, calls the law selected by
the `controller` parameter (joint-space, operational-space, compliance, force,
interaction and adaptive laws; rrp3_controllers.laws), and publishes its effort on
/effort_controller/commands (std_msgs/Float64MultiArray, the topic and type of
ros2_control's forward_command_controller with the effort interface) and its
state on ~/state (rrp3_msgs/ControllerState). It answers every JointState with
one command, tagged with that state's stamp (README, "Lockstep protocol"),
once its publishers have matched their expected subscribers. It subscribes
with depth 1: a late controller answers the latest state, never a queue of
old ones. A stamp earlier than the last one (a restarted simulator, a clock
jump back) restarts the reference and the law's integrators from the measured
state.

References: a joint-space law's target is q_desired (or ~/reference), a
task-space law's the end-effector position x_desired (or ~/position_reference,
geometry_msgs/PointStamped in base_link); trajectory_duration > 0 moves there
along a quintic in the law's space. Force laws also take f_desired (or
~/wrench_reference, geometry_msgs/WrenchStamped in base_link), the force the
environment exerts on the end-effector, like /ft_sensor/wrench. A rejected
reference is logged with its reason and changes nothing; an accepted
parameter change re-applies the parameters' target and f_desired (a law's
integrator carries over). An unreachable task-space target is accepted with a
warning that names it and the reason. Every law runs on the model the node
believes (robot_description_file, payload_mass), which may differ from the
plant's.
"""
from __future__ import annotations

import array
import math
import sys
import time
from collections import OrderedDict
from typing import Optional

import numpy as np

from rrp3_description import interfaces as itf
from rrp3_description.resources import load_parameter_defaults, share_file

from . import validation as v
from .laws import JOINT, LAWS, TASK, ControlLaw, Measurement
from .ros_params import (ParamSpec, SubscriberGate, ValidatedParameters, final_log,
                         flush_publishers, help_text, hot_publisher_events,
                         parse_expected_subscribers, print_help_if_asked, run_node,
                         spin_until_shutdown)
from .trajectory import Constant, point_to_point
from .validation import ParameterValueError

#: Parameters every law shares.
COMMON_SPECS = (
    ParamSpec('controller', 'The control law: ' + ', '.join(LAWS) + '.', read_only=True),
    ParamSpec('expected_subscribers', 'Before the first answer, wait until each listed publisher '
              'has matched this many subscribers: entries TOPIC=N, TOPIC one of '
              f'{itf.EFFORT_COMMANDS}, {itf.CONTROLLER_STATE_TOPIC} (e.g. '
              f'{itf.EFFORT_COMMANDS}=2 for a simulator and a recorder).', read_only=True),
    ParamSpec('trajectory_duration', 'Seconds of a quintic move from the first measured state '
              '(or the state at a change of target) to the target, in the law\'s space; '
              '0 = a step.'),
    ParamSpec('robot_description_file', 'The robot YAML the controller believes (its model); '
              'empty = the packaged robot.yaml. The simulator keeps its own.', read_only=True),
    ParamSpec('payload_mass', 'kg, >= 0: a point mass at the end-effector origin added to the '
              'last link of the controller\'s model.', read_only=True),
)
#: The parameter that holds the target, by the space of the law's reference.
TARGET = {JOINT: 'q_desired', TASK: 'x_desired'}
#: Parameters some laws read; a law declares only those in its `parameters`.
LAW_SPECS = {
    'q_desired': ParamSpec('q_desired', 'Joint-space target [rad, m, rad] (joint-space laws).'),
    'x_desired': ParamSpec('x_desired', 'End-effector position target [m, base_link] '
                           '(task-space laws). An unreachable one is accepted with a warning '
                           'naming the reason; the arm then stops at the workspace boundary.'),
    'kp': ParamSpec('kp', 'Proportional gains, per joint or per axis, >= 0.'),
    'kd': ParamSpec('kd', 'Derivative gains, per joint or per axis, >= 0.'),
    'kf': ParamSpec('kf', 'Force gains K_F per base-frame axis [m/N], >= 0.'),
    'ki': ParamSpec('ki', 'Integral force gains K_I per axis [m/(N s)], >= 0; > 0 makes '
                    'C_F a PI (zero steady force error), 0 a P.'),
    'md': ParamSpec('md', 'Desired mass M_d per base-frame axis [kg], > 0.'),
    'f_desired': ParamSpec('f_desired', 'Desired contact force [N, base_link], as '
                           f'{itf.WRENCH} reads it: the environment\'s force on the '
                           'end-effector (pushing into a wall of outward normal n with '
                           '10 N: 10 n).'),
    'compliance_mode': ParamSpec('compliance_mode', 'passive (error and gains in the base '
                                 'frame) or active (in the desired frame orientation_desired).'),
    'kp_inner': ParamSpec('kp_inner', 'Admittance: gains K_Pc of the inner motion loop per '
                          'base-frame axis [1/s^2], >= 0.'),
    'kd_inner': ParamSpec('kd_inner', 'Admittance: gains K_Dc of the inner motion loop per '
                          'base-frame axis [1/s], >= 0.'),
    'force_kp': ParamSpec('force_kp', 'Hybrid force/motion: force gain along the constraint '
                          'normal [m/(s^2 N)], >= 0.'),
    'force_kd': ParamSpec('force_kd', 'Hybrid force/motion: damping along the constraint '
                          'normal [1/s], >= 0.'),
    'constraint_normal': ParamSpec('constraint_normal', 'Hybrid force/motion: the '
                                   'force-controlled axis [base_link]; (0, 0, 0) = the direction '
                                   'of f_desired. Motion is controlled in the plane across it.'),
    'lambda': ParamSpec('lambda', 'Adaptive: Lambda per joint [1/s], >= 0 (sigma = '
                        'q~\' + Lambda q~).'),
    'adaptation_gain': ParamSpec('adaptation_gain', 'Adaptive: K_pi^-1, 10 values >= 0, one per '
                                 'kind of inertial parameter (m, m c_x, m c_y, m c_z, I_xx, I_xy, '
                                 'I_xz, I_yy, I_yz, I_zz about the link frame), for every link.'),
    'orientation_desired': ParamSpec('orientation_desired', 'R_d of active compliance: 9 '
                                     'numbers, row-major, a rotation matrix.'),
}

TOPICS = f"""topics:
  subscribes {itf.JOINT_STATES} (sensor_msgs/JointState), {itf.WRENCH} (force laws)
             {itf.JOINT_REFERENCE} (trajectory_msgs/JointTrajectoryPoint: a joint set-point,
                optional velocities and accelerations; joint-space laws)
             {itf.POSITION_REFERENCE} (geometry_msgs/PointStamped, frame {itf.BASE_FRAME}:
                an end-effector set-point [m]; task-space laws)
             {itf.FORCE_REFERENCE} (geometry_msgs/WrenchStamped, frame {itf.BASE_FRAME}:
                f_desired [N] from its force; the torque is ignored; force laws)
  publishes  {itf.EFFORT_COMMANDS} (std_msgs/Float64MultiArray)
             ~/state (rrp3_msgs/ControllerState)
"""


def law_defaults() -> dict:
    """The default gains of every law (config/law_defaults.yaml)."""
    import yaml
    with open(share_file('rrp3_controllers', 'config', 'law_defaults.yaml'), encoding='utf-8') as f:
        return yaml.safe_load(f)


def node_defaults(law_name: str) -> dict:
    """All defaults for a node running law_name (common + that law's gains)."""
    d = load_parameter_defaults('rrp3_controllers', 'controller.yaml')
    d.update(law_defaults().get(law_name, {}))
    return d


class ControllerNode:
    """Owns the rclpy node and the law."""

    def __init__(self) -> None:
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from geometry_msgs.msg import PointStamped, WrenchStamped
        from rrp3_msgs.msg import ControllerState
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, MultiArrayDimension
        from trajectory_msgs.msg import JointTrajectoryPoint

        self.node = Node(itf.CONTROLLER_NODE, parameter_overrides=[
            Parameter('use_sim_time', Parameter.Type.BOOL, True)])
        self.log = self.node.get_logger()
        self.robot = None             # the model the controller believes (first _build)

        # Which law? Read `controller` first: the other defaults depend on it.
        common = load_parameter_defaults('rrp3_controllers', 'controller.yaml')
        name = self.node.declare_parameter('controller', common['controller']).value
        self.node.undeclare_parameter('controller')
        self.law_cls = LAWS.get(name)
        if self.law_cls is None:
            raise ParameterValueError(
                f'controller: unknown law {name!r}; valid: {", ".join(LAWS)}')
        self.target_name = TARGET[self.law_cls.space]
        specs = COMMON_SPECS + tuple(LAW_SPECS[p] for p in self.law_cls.parameters)
        self.law: Optional[ControlLaw] = None
        self.params = ValidatedParameters(self.node, node_defaults(name), specs,
                                          self._build, self._apply)
        self.law = self.params.settings['law']
        self.n = self.robot.n
        self._warn_target(self.params.settings)

        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # The control path keeps the latest measurement only (README, "Interfaces").
        latest = QoSProfile(depth=itf.CONTROL_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        out_qos = QoSProfile(depth=itf.PUBLISHER_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_cmd = self.node.create_publisher(Float64MultiArray, itf.EFFORT_COMMANDS, out_qos,
                                                  event_callbacks=hot_publisher_events())
        self.pub_state = self.node.create_publisher(ControllerState, itf.CONTROLLER_STATE, out_qos,
                                                    event_callbacks=hot_publisher_events())
        # Keyed by the names expected_subscribers takes (~/state as
        # /controller/state, whatever the node is renamed to).
        self.gate = SubscriberGate({itf.EFFORT_COMMANDS: self.pub_cmd,
                                    itf.CONTROLLER_STATE_TOPIC: self.pub_state},
                                   self.params.settings['expected_subscribers'], self.log)
        # The wrench subscription is created first: when a wrench and the
        # JointState of the same step are both waiting, the wrench is taken first.
        self.wrenches: OrderedDict[int, np.ndarray] = OrderedDict()
        self.synced = False           # wrench stamps equal joint-state stamps (simulation)
        self.pending = None           # a JointState waiting for the wrench of its stamp
        if self.law_cls.needs_force:
            self.node.create_subscription(WrenchStamped, itf.WRENCH, self._on_wrench, latest)
        self.node.create_subscription(JointState, itf.JOINT_STATES, self._on_joint_state, latest)
        self.node.create_subscription(JointTrajectoryPoint, itf.JOINT_REFERENCE,
                                      self._on_joint_reference, qos)
        self.node.create_subscription(PointStamped, itf.POSITION_REFERENCE,
                                      self._on_position_reference, qos)
        self.node.create_subscription(WrenchStamped, itf.FORCE_REFERENCE,
                                      self._on_wrench_reference, qos)
        # One message of each kind, filled and published per joint state
        # (publish() serialises at once, so reuse is safe; it saves building
        # the nested messages every step). float64[] fields take array('d') as is.
        self._cmd = Float64MultiArray()
        self._cmd_dim = MultiArrayDimension()
        self._cmd.layout.dim = [self._cmd_dim]
        self._state_msg = ControllerState()
        self.index: Optional[list[int]] = None     # joint order of incoming JointStates
        self.t_last_ns = -1               # stamp of the last joint state (a jump back restarts)
        self.wrench_last_ns = -1
        self.restart_trajectory = True
        self.rejected = 0
        self._last_log: dict[str, float] = {}
        self.answered = 0
        self.last_error = None            # of the last answer (the closing summary)
        self.log.info(f'controller: {name}, ' + ', '.join(
            f'{k} = {np.asarray(self.params.values[k]).tolist()}' for k in self.law_cls.parameters))

    # -- parameters ------------------------------------------------------
    def _build(self, p: dict) -> dict:
        if self.robot is None:        # read-only: loaded once
            self.robot = v.robot_model(p['robot_description_file'], p['payload_mass'])
        kwargs = {k: p[k] for k in self.law_cls.parameters}
        law = self.law_cls(self.robot, **kwargs)
        target = v.vector(self.target_name, p[self.target_name], self.robot.n)
        return {
            'law': law,
            'expected_subscribers': parse_expected_subscribers(
                'expected_subscribers', p['expected_subscribers'],
                (itf.EFFORT_COMMANDS, itf.CONTROLLER_STATE_TOPIC)),
            'target': target,
            'warning': law.check_target(target),
            'trajectory_duration': v.scalar('trajectory_duration', p['trajectory_duration'],
                                            minimum=0.0),
        }

    def _apply(self, settings: dict) -> None:
        old = self.law
        self.law = settings['law']
        if old is not None:
            self.law.set_reference(old.reference)
            self.law.take_state(old)       # integrators carry over a gain change
        self.restart_trajectory = True     # a new target: move there from where we are
        self._warn_target(settings)

    def _warn_target(self, settings: dict) -> None:
        if settings['warning']:
            self.log.warning(settings['warning'])

    # -- helpers ---------------------------------------------------------
    def _throttled(self, key: str, text: str, level: str = 'warning', period: float = 2.0) -> None:
        now = time.monotonic()
        if now - self._last_log.get(key, -math.inf) >= period:
            self._last_log[key] = now
            # One call site per severity: rclpy refuses a call site whose
            # severity changes between calls ("Logger severity cannot be changed").
            if level == 'info':
                self.log.info(text)
            elif level == 'error':
                self.log.error(text)
            else:
                self.log.warning(text)

    def _reject(self, what: str, why: str) -> None:
        self.rejected += 1
        self._throttled('reject-' + what, f'rejected {what} ({self.rejected} so far): {why}')

    def _joint_index(self, names) -> Optional[list[int]]:
        if not names:
            return list(range(self.n))
        try:
            return [list(names).index(j) for j in self.robot.joint_names]
        except ValueError:
            return None

    # -- references ------------------------------------------------------
    def _on_joint_reference(self, msg) -> None:
        try:
            q = v.vector('reference positions', msg.positions, self.n)
            qd = (v.vector('reference velocities', msg.velocities, self.n)
                  if len(msg.velocities) else np.zeros(self.n))
            qdd = (v.vector('reference accelerations', msg.accelerations, self.n)
                   if len(msg.accelerations) else np.zeros(self.n))
        except ParameterValueError as e:
            self._reject('reference', str(e))
            return
        if self.law.space != JOINT:
            self._reject('reference', f'{self.law.name} takes a task-space reference')
            return
        self.law.set_reference(lambda t, q=q, qd=qd, qdd=qdd: (q, qd, qdd))
        self.restart_trajectory = False

    def _task_vector(self, what: str, msg, vec) -> Optional[np.ndarray]:
        """The 3 numbers of a stamped task-space reference, or None (rejected)."""
        frame = msg.header.frame_id
        if frame not in ('', itf.BASE_FRAME):
            self._reject(what, f'frame_id {frame!r}: only {itf.BASE_FRAME!r} (or empty) is '
                         'accepted (no TF lookup)')
            return None
        try:
            return v.vector(what, (vec.x, vec.y, vec.z), 3)
        except ParameterValueError as e:
            self._reject(what, str(e))
            return None

    def _on_position_reference(self, msg) -> None:
        x = self._task_vector('position reference', msg, msg.point)
        if x is None:
            return
        if self.law.space != TASK:
            self._reject('position reference', f'{self.law.name} takes a joint-space reference '
                         f'on {itf.JOINT_REFERENCE}')
            return
        warning = self.law.check_target(x)
        if warning:
            self._throttled('unreachable', warning)
        self.law.set_reference(Constant(x))
        self.restart_trajectory = False

    def _on_wrench_reference(self, msg) -> None:
        f = self._task_vector('wrench reference', msg, msg.wrench.force)
        if f is None:
            return
        if getattr(self.law, 'set_force_desired', None) is None:
            self._reject('wrench reference', f'{self.law.name} takes no force reference')
            return
        self.law.set_force_desired(f)

    def _start_trajectory(self, t: float, q: np.ndarray) -> None:
        s = self.params.settings
        start = self.law.coordinates(q)
        self.law.set_reference(point_to_point(start, s['target'], t, s['trajectory_duration']))
        self.restart_trajectory = False

    # -- measurements ----------------------------------------------------
    def _on_wrench(self, msg) -> None:
        stamp = itf.stamp_to_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        if stamp < self.wrench_last_ns:
            self.wrenches.clear()         # time jumped back: the old run's wrenches are void
        self.wrench_last_ns = stamp
        f = msg.wrench.force
        force = np.array((f.x, f.y, f.z))
        if not np.all(np.isfinite(force)):
            self._reject('wrench', f'non-finite force {force.tolist()}')
            return
        self.wrenches[stamp] = force
        while len(self.wrenches) > 64:
            self.wrenches.popitem(last=False)
        if self.pending is not None:
            pending_stamp, msg_js = self.pending
            if pending_stamp == stamp:
                self.synced = True          # the simulator stamps both alike
            elif self.synced:
                return                      # not this state's wrench: wait for that one
            self.pending = None
            self._control(msg_js, force)

    def _force_for(self, stamp: int, msg) -> Optional[np.ndarray]:
        """The wrench of this step, or None when it must be waited for.

        In simulation the wrench and the JointState of a step carry the same
        stamp: the state waits for its own wrench (pending), which makes a
        lockstep run deterministic whatever order the two arrive in. A real
        sensor's stamps never equal the joint states': the latest wrench is used.
        """
        f = self.wrenches.get(stamp)
        if f is not None:
            self.synced = True
            return f
        if self.synced or not self.wrenches:
            if not self.wrenches:
                self._throttled('no-wrench', f'{self.law.name} waits for a force measurement on '
                                f'{itf.WRENCH}; no command is sent until one arrives', 'info')
            self.pending = (stamp, msg)     # answered when its (or a first) wrench arrives
            return None
        return next(reversed(self.wrenches.values()))

    def _on_joint_state(self, msg) -> None:
        if not self.gate.ready():
            return                      # the start guarantee: not before our listeners match
        stamp = itf.stamp_to_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        if stamp < self.t_last_ns:
            self._time_jumped_back(stamp)
        self.t_last_ns = stamp
        force = None
        if self.law_cls.needs_force:
            force = self._force_for(stamp, msg)
            if force is None:
                return
        self._control(msg, force)

    def _time_jumped_back(self, stamp: int) -> None:
        self.log.warning(f'time jumped back from t = {self.t_last_ns * 1e-9:.3f} s to '
                         f'{stamp * 1e-9:.3f} s (a restarted simulator?): restarting the '
                         'reference and the integrators from the measured state')
        self.law.reset()
        self.restart_trajectory = True
        self.pending = None

    def _control(self, msg, force) -> None:
        idx = self._joint_index(msg.name)
        if idx is None:
            self._reject('joint state', f'names {list(msg.name)} lack some of '
                         f'{list(self.robot.joint_names)}')
            return
        if len(msg.position) < max(idx) + 1 or len(msg.velocity) < max(idx) + 1:
            self._reject('joint state', f'needs position and velocity for {self.n} joints, got '
                         f'{len(msg.position)} positions, {len(msg.velocity)} velocities')
            return
        q = np.array([msg.position[i] for i in idx])
        qd = np.array([msg.velocity[i] for i in idx])
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            self._reject('joint state', f'non-finite q = {q.tolist()}, qd = {qd.tolist()}')
            return
        stamp = msg.header.stamp
        t = stamp.sec + stamp.nanosec * 1e-9
        if self.restart_trajectory:
            self._start_trajectory(t, q)
        out = self.law.compute(Measurement(t, q, qd, force))
        u = np.asarray(out.effort, dtype=float)
        if not np.all(np.isfinite(u)):
            self._throttled('nan', f'{self.law.name} produced a non-finite effort at t = {t:.4f} s '
                            f'(q = {q.tolist()}); not sent', 'error')
            return
        cmd, dim = self._cmd, self._cmd_dim
        dim.label = itf.make_tag(itf.stamp_to_ns(stamp.sec, stamp.nanosec))
        dim.size = dim.stride = self.n
        effort = array.array('d', u.tolist())
        cmd.data = effort
        self.pub_cmd.publish(cmd)
        self.answered += 1
        self.last_error = out.error
        st = self._state_msg
        st.header.stamp = stamp
        st.header.frame_id = '' if self.law.space == JOINT else itf.BASE_FRAME
        st.controller = self.law.name
        st.space = st.SPACE_JOINT if self.law.space == JOINT else st.SPACE_TASK
        st.reference = array.array('d', np.asarray(out.reference, dtype=float).tolist())
        st.measurement = array.array('d', np.asarray(out.measurement, dtype=float).tolist())
        st.error = array.array('d', np.asarray(out.error, dtype=float).tolist())
        st.effort = effort
        st.force_valid = out.force_desired is not None
        if st.force_valid:
            fd, fm = out.force_desired, out.force_measured
            st.force_desired.x, st.force_desired.y, st.force_desired.z = map(float, fd)
            st.force_measured.x, st.force_measured.y, st.force_measured.z = map(float, fm)
        else:
            st.force_desired.x = st.force_desired.y = st.force_desired.z = 0.0
            st.force_measured.x = st.force_measured.y = st.force_measured.z = 0.0
        pe = out.parameter_estimate
        st.parameter_estimate = array.array('d', () if pe is None else pe.tolist())
        self.pub_state.publish(st)

    def flush(self, timeout_s: float) -> None:
        """Wait (timeout_s at most) until every reliable subscriber acknowledged
        the commands and states published so far."""
        flush_publishers((self.pub_cmd, self.pub_state), timeout_s)

    def close(self) -> None:
        err = ('' if self.last_error is None else
               f', last error max |e| = {np.max(np.abs(self.last_error)):.3e}')
        final_log(self.node.get_name(), f'controller: answered {self.answered} joint states, '
                  f'rejected {self.rejected} messages{err}')

    def destroy_node(self) -> None:
        self.node.destroy_node()


def _help() -> str:
    lines = [help_text('controller', __doc__.split('\n\n')[0].strip(),
                       node_defaults('joint_pd_gravity'), COMMON_SPECS, TOPICS)]
    lines.append('laws and their parameters (defaults from controller.yaml and law_defaults.yaml):')
    for name, law in LAWS.items():
        doc = (law.__doc__ or '').strip().split('\n')[0]
        defaults = node_defaults(name)
        lines.append(f'  {name} [{law.space} space{", force" if law.needs_force else ""}]: {doc}')
        for p in law.parameters:
            lines.append(f'      {p} = {defaults.get(p)!r}  ({LAW_SPECS[p].description})')
    return '\n'.join(lines) + '\n'


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    print_help_if_asked(argv, _help)

    return run_node(ControllerNode, lambda c: spin_until_shutdown(c.node), args)


if __name__ == '__main__':
    sys.exit(main())
