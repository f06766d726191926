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

import math
import sys
import time
from typing import Optional

import numpy as np

from rrp3_ros import interfaces as itf
from rrp3_ros import settings as st
from rrp3_ros import validation as v
from rrp3_ros.gate import SubscriberGate
from rrp3_ros.lifecycle import final_log, run_node
from rrp3_ros.naming import suite_node
from rrp3_ros.parameters import ValidatedParameters, given_value, print_help_if_asked
from rrp3_ros.publishing import flush_publishers, hot_publisher_events, publisher_qos
from rrp3_ros.spin import spin_until_shutdown
from rrp3_ros.validation import ParameterValueError

from . import settings as cs
from .core import Answer, ControllerCore
from .laws import JOINT, LAWS, TASK
from .trajectory import Constant

TOPICS = f"""topics (relative: under the node's namespace, README "Interfaces"):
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


class ControllerNode:
    """Owns the rclpy node and the law."""

    def __init__(self) -> None:
        from rclpy.parameter import Parameter
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from geometry_msgs.msg import PointStamped, WrenchStamped
        from rrp3_msgs.msg import ControllerState
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, MultiArrayDimension
        from trajectory_msgs.msg import JointTrajectoryPoint

        self.node = suite_node(itf.CONTROLLER_NODE, parameter_overrides=[
            Parameter('use_sim_time', Parameter.Type.BOOL, True)])
        self.log = self.node.get_logger()
        self.robot = None             # the model the controller believes (first _build)

        # Which law? Read `controller` first: the other parameters and their
        # defaults depend on it (rrp3_controllers.settings.law_schema).
        entry = cs.schema().params['controller']
        name = st.typed('controller', entry.type, given_value(self.node, entry))
        self.law_cls = LAWS.get(name)
        schema = cs.law_schema(name)          # ParameterValueError for an unknown law
        self.params = ValidatedParameters(self.node, schema, self._build, self._apply)
        self.n = len(self.robot.joint_names)
        self.rejected = 0
        self._last_log: dict[str, float] = {}
        # What the node computes per joint state lives in the core (shared
        # with the fast in-process run): messages in, calls, messages out.
        self.core = ControllerCore(self.robot, self.params.settings, self._throttled, self._reject)
        self._warn_target(self.params.settings)

        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # The control path keeps the latest measurement only (README, "Interfaces").
        latest = QoSProfile(depth=itf.CONTROL_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        out_qos = publisher_qos()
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
        # Both are the control path: served on their own wait set (ControlSpin).
        self.control_subscriptions = []
        if self.law_cls.needs_force:
            self.control_subscriptions.append(self.node.create_subscription(
                WrenchStamped, itf.WRENCH, self._on_wrench, latest))
        self.control_subscriptions.append(self.node.create_subscription(
            JointState, itf.JOINT_STATES, self._on_joint_state, latest))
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
        self.log.info(f'controller: {name}, ' + ', '.join(
            f'{k} = {np.asarray(self.params.values[k]).tolist()}' for k in self.law_cls.parameters))

    # -- parameters ------------------------------------------------------
    def _build(self, p: dict) -> dict:
        settings = cs.build_settings(p, self.robot)     # the model is read-only: loaded once
        self.robot = settings['robot']
        return settings

    def _apply(self, settings: dict) -> None:
        self.core.apply(settings)          # integrators carry over, a move to the new target
        self._warn_target(settings)

    @property
    def law(self):
        return self.core.law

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
        self.core.set_reference(lambda t, q=q, qd=qd, qdd=qdd: (q, qd, qdd))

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
        self.core.set_reference(Constant(x))

    def _on_wrench_reference(self, msg) -> None:
        f = self._task_vector('wrench reference', msg, msg.wrench.force)
        if f is None:
            return
        if getattr(self.law, 'set_force_desired', None) is None:
            self._reject('wrench reference', f'{self.law.name} takes no force reference')
            return
        self.law.set_force_desired(f)

    # -- measurements ----------------------------------------------------
    def _on_wrench(self, msg) -> None:
        f, stamp = msg.wrench.force, msg.header.stamp
        self._send(self.core.wrench(stamp.sec, stamp.nanosec, (f.x, f.y, f.z)))

    def _on_joint_state(self, msg) -> None:
        if not self.gate.ready():
            return                      # the start guarantee: not before our listeners match
        stamp = msg.header.stamp
        self._send(self.core.joint_state(stamp.sec, stamp.nanosec, msg.name, msg.position,
                                         msg.velocity))

    def _send(self, a: Optional[Answer]) -> None:
        """Publish the command and the state of an answer (the core's contents)."""
        if a is None:
            return
        cmd, dim = self._cmd, self._cmd_dim
        dim.label = a.tag
        dim.size = dim.stride = self.n
        cmd.data = a.effort
        self.pub_cmd.publish(cmd)
        st = self._state_msg
        st.header.stamp.sec, st.header.stamp.nanosec = a.sec, a.nanosec
        st.header.frame_id = a.frame_id
        st.controller = a.controller
        st.space = a.space
        st.reference = a.reference
        st.measurement = a.measurement
        st.error = a.error
        st.effort = a.effort
        st.force_valid = a.force_desired is not None
        if st.force_valid:
            fd, fm = a.force_desired, a.force_measured
            st.force_desired.x, st.force_desired.y, st.force_desired.z = fd
            st.force_measured.x, st.force_measured.y, st.force_measured.z = fm
        else:
            st.force_desired.x = st.force_desired.y = st.force_desired.z = 0.0
            st.force_measured.x = st.force_measured.y = st.force_measured.z = 0.0
        st.parameter_estimate = a.parameter_estimate
        self.pub_state.publish(st)

    def flush(self, timeout_s: float) -> None:
        """Wait (timeout_s at most) until every reliable subscriber acknowledged
        the commands and states published so far."""
        flush_publishers((self.pub_cmd, self.pub_state), timeout_s)

    def close(self) -> None:
        c = self.core
        err = ('' if c.last_error is None else
               f', last error max |e| = {max(map(abs, c.last_error)):.3e}')
        final_log(self.node.get_name(), f'controller: answered {c.answered} joint states, '
                  f'rejected {self.rejected} messages{err}')

    def destroy_node(self) -> None:
        self.node.destroy_node()


def _help() -> str:
    full = cs.schema()
    own = full.subset(cs.node_parameters(full))
    lines = [st.help_text('controller', __doc__.split('\n\n')[0].strip(), own, TOPICS)]
    lines.append('laws and their parameters (defaults: config/controller_parameters.yaml; '
                 '`controller --print-params LAW` prints a params file of them):')
    for name, law in LAWS.items():
        doc = (law.__doc__ or '').strip().split('\n')[0]
        sch = cs.law_schema(name)
        lines.append(f'  {name} [{law.space} space{", force" if law.needs_force else ""}]: {doc}')
        for p in law.parameters:
            lines.extend(st.param_lines(sch.params[p], sch.params[p].default, indent='      '))
    return '\n'.join(lines) + '\n'


def _params_file(law: Optional[str]) -> str:
    sch = cs.law_schema(law or cs.schema().defaults()['controller'])
    return st.params_file(sch.defaults(), header=(
        f'# The controller\'s defaults for {sch.params["controller"].default} (from '
        'controller_parameters.yaml): a params file to copy and edit.\n'))


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    print_help_if_asked(argv, _help, _params_file)

    return run_node(ControllerNode, lambda c: spin_until_shutdown(
        c.node, control=c.control_subscriptions), args)


if __name__ == '__main__':
    sys.exit(main())
