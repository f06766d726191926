"""The simulator node: the plant behind ROS 2 topics.

Thin wrapper: messages, parameters and time are decided here; the dynamics are
rrp3_sim.plant. Publishes /joint_states, /ft_sensor/wrench, /ee_pose and
/clock; subscribes to /effort_controller/commands. Two modes:

* realtime: steps at `rate` against the wall clock and holds the latest valid
  command (zero-order hold). A late step first takes everything pending and
  applies only the newest command; a command answering a state older than
  `command_timeout` is stale and dropped. A watchdog with hysteresis applies
  the safe effort when the held command is older than `command_timeout`.
* lockstep: publishes the state of step k, waits for the command that answers
  it, then steps. Stepping starts only once a controller has answered; a
  controller that goes silent for `lockstep_timeout` wall seconds gets the
  safe effort until it answers again. See the README, "Lockstep protocol".
"""
from __future__ import annotations

import math
import sys
import time
from typing import Optional

import numpy as np

from rrp3_ros import interfaces as itf
from rrp3_ros import settings as st
from rrp3_ros.gate import SubscriberGate
from rrp3_ros.lifecycle import final_log, run_node, running
from rrp3_ros.naming import suite_node
from rrp3_ros.parameters import ValidatedParameters, print_help_if_asked
from rrp3_ros.publishing import flush_publishers, hot_publisher_events, publisher_qos
from rrp3_ros.spin import ControlSpin
from rrp3_ros.validation import ParameterValueError

from .. import outcome
from ..core import ANSWERING, REJECTED, SILENT, SimulatorCore, simulated_robot
from ..plant import PlantError
from ..settings import (PUBLISHED, SimSettings, for_robot, simulator_cross_check,  # noqa: F401
                        simulator_schema)

#: At the end of a run (end_time) the simulator waits this long at most for
#: its reliable subscribers to acknowledge what it published before its
#: writers go (a lagging recorder gets its tail; after a signal run_node
#: waits SIGNAL_FLUSH_S).
END_FLUSH_S = 10.0
#: The watchdog's warnings come at most this often (wall seconds); the
#: closing summary counts every episode.
WATCHDOG_LOG_S = 5.0
#: Realtime: a simulator that fell more than this many periods behind the
#: wall clock (descheduled on a busy machine) drops the lost time instead of
#: stepping it in a burst with one held command (sim time then runs slower
#: than the wall, as a simulator's real-time factor < 1; the closing line
#: gives the factor).
MAX_CATCH_UP_STEPS = 2

TOPICS = f"""topics (relative: under the node's namespace, README "Interfaces"):
  publishes  {itf.JOINT_STATES} (sensor_msgs/JointState)
             {itf.WRENCH} (geometry_msgs/WrenchStamped, the environment's wrench on the
                end-effector, base frame, frame_id {itf.BASE_FRAME})
             {itf.EE_POSE} (geometry_msgs/PoseStamped), {itf.CLOCK} (rosgraph_msgs/Clock)
  subscribes {itf.EFFORT_COMMANDS} (std_msgs/Float64MultiArray, one effort per joint)
"""


class SimulatorNode:
    """Owns the rclpy node, the plant and the stepping loop (run())."""

    def __init__(self) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
        from geometry_msgs.msg import PoseStamped, WrenchStamped
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        self.node = suite_node(itf.SIMULATOR_NODE)
        self.log = self.node.get_logger()
        self.robot0 = None            # the simulated robot (first _build; read-only parameters)
        self.params = ValidatedParameters(self.node, simulator_schema(), self._build,
                                          self._apply_runtime)
        s = self.params.settings
        robot = self.robot0
        # What the node computes per step lives in the core (shared with the
        # fast in-process run): the node turns its outputs into messages.
        try:
            self.core = SimulatorCore(robot, s)
        except PlantError as e:
            raise ParameterValueError(str(e)) from None
        self.plant = self.core.plant

        reliable = publisher_qos()
        self._JointState, self._Clock = JointState, Clock
        self.pubs = {topic: self.node.create_publisher(t, topic, reliable,
                                                       event_callbacks=hot_publisher_events())
                     for t, topic in zip((JointState, WrenchStamped, PoseStamped, Clock), PUBLISHED)}
        self.pub_js, self.pub_wrench, self.pub_pose, self.pub_clock = self.pubs.values()
        # The control path keeps the latest command only (README, "Interfaces").
        latest = QoSProfile(depth=itf.CONTROL_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                            history=HistoryPolicy.KEEP_LAST)
        self.sub_cmd = self.node.create_subscription(
            Float64MultiArray, itf.EFFORT_COMMANDS, self._on_command, latest)
        self.gate = SubscriberGate(self.pubs, s.expected_subscribers, self.log)

        # Reused messages: only the numbers change from step to step.
        self.msg_js = JointState()
        self.msg_js.name = list(robot.joint_names)
        self.msg_js.header.frame_id = ''
        self.msg_wrench = WrenchStamped()
        self.msg_wrench.header.frame_id = itf.BASE_FRAME
        self.msg_pose = PoseStamped()
        self.msg_pose.header.frame_id = itf.BASE_FRAME
        self.msg_clock = Clock()

        # What the node itself keeps: log throttling and the loop's timing
        # (the commands' bookkeeping is the core's).
        self._last_reject_log = -math.inf
        self.periods_ns: list[int] = []
        self.log.info(
            f'simulator: {robot.params.name} ({robot.n} joints: {", ".join(robot.joint_names)}), '
            f'{s.mode} at {1e9 / s.step_ns:g} Hz ({s.integrator}), '
            f'q0 = {s.q0.tolist()}, wall {"on: " + str(s.wall) if s.wall else "off"}')

    # -- parameters ------------------------------------------------------
    def _build(self, p: dict) -> SimSettings:
        """The settings of a whole parameter set, sized for the simulated robot
        (loaded once: its parameters are read-only); ParameterValueError."""
        s = simulator_cross_check(p)
        if self.robot0 is None:
            self.robot0 = simulated_robot(s)
        return for_robot(s, self.robot0)

    def _apply_runtime(self, s: SimSettings) -> None:
        self.core.apply(s)

    # -- commands --------------------------------------------------------
    def _on_command(self, msg) -> None:
        """The message into the core's accept/drop rules (core.SimulatorCore.offer)."""
        tag = itf.parse_tag(msg.layout.dim[0].label) if msg.layout.dim else None
        if self.core.offer(msg.data, tag) == REJECTED:
            now = time.monotonic()
            if now - self._last_reject_log > 1.0:
                self._last_reject_log = now
                self.log.warning(f'rejected command ({self.core.rejected} so far): '
                                 f'{self.core.rejection}; keeping the last valid command '
                                 'or the safe effort')

    # -- publishing ------------------------------------------------------
    def publish(self) -> None:
        o = self.core.published
        js = self.msg_js
        js.header.stamp.sec, js.header.stamp.nanosec = o.sec, o.nanosec
        js.position = o.position
        js.velocity = o.velocity
        js.effort = o.effort
        # The JointState first: a lockstep controller starts on it while the
        # simulator publishes the rest (a force law pairs it with the wrench
        # of the same stamp, which follows at once).
        self.pub_js.publish(js)
        w = self.msg_wrench
        w.header.stamp = js.header.stamp
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = o.force
        self.pub_wrench.publish(w)
        ps = self.msg_pose
        ps.header.stamp = js.header.stamp
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = o.ee_position
        q = ps.pose.orientation
        q.x, q.y, q.z, q.w = o.ee_orientation
        self.pub_pose.publish(ps)
        self.msg_clock.clock = js.header.stamp
        self.pub_clock.publish(self.msg_clock)

    # -- stepping --------------------------------------------------------
    def _step(self, u) -> None:
        why = self.core.step(u)
        if why is not None:
            self.log.error(f'integration diverged, stepping stopped at the last finite state '
                           f'(t = {self.plant.t:.6f} s; exit status {outcome.EXIT_DIVERGED}): {why}')

    @property
    def diverged(self) -> bool:
        return self.core.diverged is not None

    def run(self, executor) -> None:
        # The command subscription on its own wait set: the rest of the node
        # is served every ros_params.SERVICE_PERIOD_S (README, "Lockstep protocol").
        self.spin = ControlSpin(self.node, executor, [self.sub_cmd])
        if self.params.settings.mode == 'lockstep':
            self._run_lockstep(executor)
        else:
            self._run_realtime(executor)
        # The run ended (end_time, or a divergence: the last finite state is
        # the last published): a lagging recorder gets its tail.
        self.flush(END_FLUSH_S)

    def outcome(self) -> str:
        """How the run ended (rrp3_sim.outcome): OK at end_time, DIVERGED, or STOPPED."""
        if self.core.diverged is not None:
            return outcome.DIVERGED
        return outcome.OK if self.core.ended() else outcome.STOPPED

    def _ended(self) -> bool:
        if self.core.ended():
            self.log.info(f'reached end_time = {self.params.settings.end_time} s: stopping')
            return True
        return False

    def _wait_for_subscribers(self, executor, need_controller: bool) -> None:
        """The start guarantee: spin until every expected subscriber is matched
        (and, in lockstep, a command publisher is seen) before state 0."""
        while running() and not (self.gate.ready() and (
                not need_controller or self.node.count_publishers(itf.EFFORT_COMMANDS) >= 1)):
            executor.spin_once(timeout_sec=0.01)

    def _run_realtime(self, executor) -> None:
        self._wait_for_subscribers(executor, need_controller=False)
        period = self.params.settings.step_ns
        core = self.core
        logged_at, unlogged = -math.inf, False
        next_t = time.perf_counter_ns()
        last = None
        while running() and not self.diverged and not self._ended():
            start = time.perf_counter_ns()
            if last is not None:
                self.periods_ns.append(start - last)
            last = start
            self.publish()
            next_t += period
            self.spin.spin_once(0.0)   # late or not: the newest command (depth 1) wins
            while (remaining := next_t - time.perf_counter_ns()) > 0:
                self.spin.spin_once(remaining * 1e-9)
            u, new_episode = core.realtime_effort()     # the watchdog's decision
            if new_episode:
                unlogged = True
            if unlogged and (now := time.monotonic()) - logged_at >= WATCHDOG_LOG_S:
                s = self.params.settings
                self.log.warning(
                    f'no valid command on {itf.EFFORT_COMMANDS} newer than {s.command_timeout} s '
                    f'of sim time: applying the safe effort ({s.safe_effort}); '
                    f'{core.safe_episodes} such episode(s), {core.safe_steps} steps so far')
                logged_at, unlogged = now, False
            self._step(u)
            if next_t < time.perf_counter_ns() - MAX_CATCH_UP_STEPS * period:
                next_t = time.perf_counter_ns()   # behind: drop the lost time, no burst
        if not self.diverged and self.plant.k > 0:
            self.publish()             # the state after the last step, as in lockstep

    def _wait_answer(self, executor, timeout_s: float, republish_s: Optional[float]) -> bool:
        """Spin until the awaited answer arrives or timeout_s (wall) passes."""
        t0 = time.monotonic()
        deadline = t0 + timeout_s
        next_republish = t0 + republish_s if republish_s else math.inf
        while not self.core.answered and running():
            now = time.monotonic()
            if now >= deadline:
                return False
            if now >= next_republish:
                self.publish()        # the same state again: nobody may have heard it
                next_republish = now + republish_s
            self.spin.spin_once(min(deadline, next_republish) - now)
        return True

    def _run_lockstep(self, executor) -> None:
        log = self.log
        core = self.core
        # Start: publish state 0 until a controller has answered it.
        core.expect_answer()
        log.info(f'lockstep: waiting for a controller to answer {itf.JOINT_STATES} '
                 f'on {itf.EFFORT_COMMANDS}')
        self._wait_for_subscribers(executor, need_controller=True)
        self.publish()
        waited = 0.0
        while running() and not self._wait_answer(executor, 5.0, 0.25):
            waited += 5.0
            log.info(f'lockstep: still waiting for a controller ({waited:.0f} s)')
        log.info('lockstep: controller answered; stepping')
        pace_t = time.perf_counter_ns()
        while running() and not self.diverged and not self._ended():
            s = self.params.settings
            u, change = core.lockstep_effort()        # the answer, or the safe effort
            if change == ANSWERING:
                log.info('lockstep: the controller answers again; back to lockstep')
            elif change == SILENT:
                log.warning(
                    f'lockstep: no answer within lockstep_timeout = {s.lockstep_timeout} s; '
                    f'applying the safe effort ({s.safe_effort}) and stepping on at the '
                    'real-time rate until the controller answers')
            self._step(u)
            if self.diverged:
                break
            if s.real_time_factor > 0.0:
                pace_t += int(self.plant.step_ns / s.real_time_factor)
                while time.perf_counter_ns() < pace_t:
                    self.spin.spin_once((pace_t - time.perf_counter_ns()) * 1e-9)
            core.expect_answer()
            self.publish()
            self._wait_answer(executor, core.answer_timeout_s(), None)

    def flush(self, timeout_s: float) -> None:
        """Wait (timeout_s at most) until every reliable subscriber acknowledged
        what was published; run() calls it at the end of a run, run_node after
        a signal."""
        flush_publishers(self.pubs.values(), timeout_s)

    def close(self) -> None:
        s = self.params.settings
        c = self.core
        msg = (f'simulator: stopped at t = {self.plant.t:.3f} s after {self.plant.k} steps; '
               f'commands accepted {c.accepted}, rejected {c.rejected}, '
               f'stale/duplicate {c.stale}, steps without a fresh command '
               f'{c.steps_without_fresh}')
        if s.mode == 'realtime':
            msg += (f', steps on the safe effort {c.safe_steps} '
                    f'({c.safe_episodes} episode(s))')
        if s.mode == 'realtime' and self.periods_ns:
            per = np.array(self.periods_ns) * 1e-6
            msg += (f'; loop period p50 {np.percentile(per, 50):.3f} ms, '
                    f'p99 {np.percentile(per, 99):.3f} ms, real-time factor '
                    f'{len(per) * s.step_ns * 1e-6 / per.sum():.2f}')
        final_log(self.node.get_name(), msg)

    def destroy_node(self) -> None:
        self.node.destroy_node()


def _help() -> str:
    return st.help_text('simulator', __doc__.split('\n\n')[0].strip() + ' ' + ' '.join(
        __doc__.split('\n\n')[1].split()), simulator_schema(), TOPICS)


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    print_help_if_asked(argv, _help, lambda _variant: st.defaults_file(simulator_schema()))

    def spin(sim):
        from rclpy.executors import SingleThreadedExecutor
        ex = SingleThreadedExecutor()
        ex.add_node(sim.node)
        sim.run(ex)

    made = []

    def make():
        made.append(SimulatorNode())
        return made[-1]
    code = run_node(make, spin, args)
    if code != 0 or not made:
        return code
    return _exit(made[0])


def _exit(sim: SimulatorNode) -> int:
    """The exit status of a run that ended (rrp3_sim.outcome: 0, or
    EXIT_DIVERGED), after writing status_file if it is set."""
    status = sim.outcome()
    path = sim.params.settings.status_file
    if path:
        try:
            outcome.write_status(path, status, sim.core.diverged or '',
                                 t_s=sim.plant.t, steps=sim.plant.k)
        except OSError as e:
            print(f'[ERROR] status_file: cannot write {path}: {e}', file=sys.stderr, flush=True)
            return outcome.EXIT_FAILED
    return outcome.exit_code(status)


if __name__ == '__main__':
    sys.exit(main())
