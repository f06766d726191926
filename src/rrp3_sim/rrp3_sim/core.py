"""What the simulator computes and decides per step, without rclpy: the stepping core.

The simulator node and the in-process fast run (fast.py) both drive a
:class:`SimulatorCore`: the plant, the F/T sensor, the state it publishes
after each step (:class:`Published`: the JointState, the sensor's force, the
end-effector pose, the stamp), and the lockstep protocol's decisions (README,
"Lockstep protocol"): which command is accepted and which is dropped
(:meth:`SimulatorCore.offer`: malformed, stale, a duplicate, an answer to an
older state), which effort the next step applies (the answer, the held
command, or the safe effort: :meth:`~SimulatorCore.lockstep_effort`,
:meth:`~SimulatorCore.realtime_effort`, with the realtime watchdog's
hysteresis), and when the run has ended. The node only turns messages into
these calls (and waits, the one thing that is timing); the fast run makes
the same calls, so both apply the same efforts by construction.

The published state is computed once per step: a republished state (the
lockstep start, the hold after a divergence) carries the same sensor reading
and does not advance the sensor's noise or filter.
"""
from __future__ import annotations

import array
import math
from typing import NamedTuple, Optional

from rrp3_description.kinematics import quaternion

from .plant import Plant, PlantDiverged
from .sensor import ForceSensor
from .settings import for_robot

_isfinite = math.isfinite
#: What offer() did with a command.
ACCEPTED, STALE, REJECTED = 'accepted', 'stale', 'rejected'
#: Realtime watchdog hysteresis: once on the safe effort, commands are applied
#: again only when one is at most this fraction of command_timeout old.
RECOVER_FRACTION = 0.5
#: lockstep_effort()'s changes: the controller fell silent, it answers again.
SILENT, ANSWERING = 'silent', 'answering'


class Published(NamedTuple):
    """The simulator's outputs at one instant (one per step)."""

    sec: int
    nanosec: int
    position: array.array         #: rad | m, joint order
    velocity: array.array         #: rad/s | m/s
    effort: array.array           #: N m | N applied over the step that ended here
    force: tuple                  #: N, base frame: the sensor's reading (env. on the ee)
    ee_position: tuple            #: m, base frame
    ee_orientation: tuple         #: quaternion (x, y, z, w)


def simulated_robot(settings):
    """The robot the simulator simulates: settings.robot_file (empty: the
    packaged one) with settings.payload_mass at the end-effector (a payload
    the controller may not know)."""
    from rrp3_ros.validation import robot_model
    return robot_model(settings.robot_file, settings.payload_mass, settings.robot_description,
                       settings.tip_link, settings.check_inertia)


class SimulatorCore:
    """The plant and the sensor of one simulator, stepped by a driver.

    ``settings``: the simulator's validated parameters
    (nodes.simulator.SimSettings); ``robot``: the robot description they name.
    ``mode``: 'lockstep' or 'realtime', the rules offer() applies (default
    settings.mode; the fast run steps in lockstep whatever the scenario's).
    The per-joint settings are sized for the robot (settings.for_robot:
    ParameterValueError for a wrong length). Raises PlantError for an
    invalid initial state.

    Commands: offer() each one received, with the stamp its tag names (None:
    untagged); in lockstep, expect_answer() when a new state is published.
    The counters (accepted, rejected, stale, steps_without_fresh,
    safe_episodes, safe_steps) are the simulator's closing summary.
    """

    def __init__(self, robot, settings, mode: Optional[str] = None) -> None:
        self.robot0 = robot
        self.settings = settings = for_robot(settings, robot)
        self.lockstep = (mode or settings.mode) == 'lockstep'
        self.n = len(robot.joint_names)
        end_ns = round(settings.end_time * 1e9) if settings.end_time > 0.0 else None
        #: the first step k whose time k * step_ns reaches end_time (None: no end)
        self._end_k = None if end_ns is None else -(-end_ns // settings.step_ns)
        self._timeout_ns = settings.command_timeout * 1e9
        # Commands.
        self.cmd = None                 #: the latest accepted command (floats, joint order)
        self.cmd_ns = 0                 #: the stamp it answers (untagged: the time it came)
        self.fresh = False              #: a command accepted since the last step
        self.awaiting_ns: Optional[int] = None    #: lockstep: the state awaiting its answer
        self.answered = False           #: lockstep: that state has its answer
        self.silent = False             #: lockstep: on the safe effort, no answer came
        self.safe = False               #: realtime: the watchdog applies the safe effort
        self.rejection = ''             #: why offer() rejected the last malformed command
        self.accepted = self.rejected = self.stale = 0
        self.steps_without_fresh = self.safe_episodes = self.safe_steps = 0
        self.plant = Plant(self._robot_for(settings), settings.step_ns, settings.integrator,
                           settings.wall, settings.q0, settings.qd0)
        self.sensor = self._sensor_for(settings)
        self._fk = robot.kernel('fk')
        self.diverged: Optional[str] = None      #: why stepping stopped, once it has
        self.published = self._observe()

    def _robot_for(self, s):
        if s.friction_viscous is None:
            return self.robot0
        return self.robot0.with_friction(viscous=s.friction_viscous)

    def _sensor_for(self, s) -> ForceSensor:
        return ForceSensor(self.plant.h, s.noise_std, s.filter_cutoff, s.seed)

    def apply(self, settings) -> None:
        """Accepted runtime parameters: friction, wall, sensor, timeouts, safe effort
        (ParameterValueError for a per-joint value of the wrong length)."""
        self.settings = settings = for_robot(settings, self.robot0)
        self._timeout_ns = settings.command_timeout * 1e9
        self.plant.robot = self._robot_for(settings)
        self.plant.wall = settings.wall
        self.sensor = self._sensor_for(settings)

    def safe_effort(self) -> list:
        """The effort applied without a valid command (settings.safe_effort)."""
        s, p = self.settings, self.plant
        if s.safe_effort == 'zero':
            return [0.0] * len(p.q)
        return (p.robot.gravity(p.q) - s.safe_damping * p.qd).tolist()

    # -- commands: accept or drop ------------------------------------------
    def offer(self, data, tag_ns: Optional[int]) -> str:
        """A received command (one effort per joint) and the stamp its tag
        names (None: untagged): ACCEPTED, STALE (counted and dropped), or
        REJECTED (malformed: counted, ``rejection`` says why).

        Lockstep: a tagged command is only the answer to the awaited state;
        a duplicate, an answer to an older state, or any command while no
        state awaits one is stale. An untagged one answers the latest state.
        Realtime: a tagged command answering a state older than
        command_timeout, older than the command held, or from the future
        (another run) is stale; an untagged one counts from now.
        The core keeps ``data`` as given: pass a sequence nobody changes.
        """
        # A finite sum has only finite terms; else each is looked at (exact either way).
        if len(data) != self.n or not (_isfinite(sum(data)) or all(map(_isfinite, data))):
            return self._reject(data)
        if self.lockstep:
            awaiting = self.awaiting_ns
            if self.answered or awaiting is None or (tag_ns is not None and tag_ns != awaiting):
                self.stale += 1
                return STALE
            self.cmd_ns = awaiting          # that state's stamp, tagged or not
        else:
            t_ns = self.plant.t_ns
            if tag_ns is None:
                self.cmd_ns = t_ns
            elif tag_ns > t_ns or tag_ns < self.cmd_ns or t_ns - tag_ns > self._timeout_ns:
                self.stale += 1
                return STALE
            else:
                self.cmd_ns = tag_ns
        self.cmd = data
        self.fresh = self.answered = True
        self.accepted += 1
        return ACCEPTED

    def _reject(self, data) -> str:
        self.rejected += 1
        if len(data) != self.n:
            self.rejection = (f'{len(data)} values, expected {self.n} (one per joint: '
                              f'{", ".join(self.robot0.joint_names)})')
        else:
            self.rejection = f'non-finite value in {[float(x) for x in data]}'
        return REJECTED

    def expect_answer(self) -> None:
        """Lockstep: the current state is published (again: the start); it
        awaits its answer."""
        p = self.plant
        self.awaiting_ns, self.answered = p.k * p.step_ns, False      # p.t_ns

    # -- the effort of the next step ------------------------------------------
    def lockstep_effort(self) -> tuple:
        """(effort, change) of the next lockstep step: the answer to the
        awaited state, or, when none came (within lockstep_timeout: the
        driver's wait), the safe effort. change: SILENT when the controller
        has just fallen silent, ANSWERING when it answers again, else None."""
        if self.answered:
            change = ANSWERING if self.silent else None
            self.silent = False
            return self.cmd, change
        change = None if self.silent else SILENT
        self.silent = True
        return self.safe_effort(), change

    def answer_timeout_s(self) -> float:
        """Lockstep: wall seconds to wait for the next answer: lockstep_timeout,
        one step's time while the controller is silent (the real-time rate)."""
        return self.plant.h if self.silent else self.settings.lockstep_timeout

    def realtime_effort(self) -> tuple:
        """(effort, new_episode) of the next realtime step: the held command
        while it is at most command_timeout old (from its tag, else from its
        arrival); else the safe effort (the watchdog). Once on the safe
        effort, commands take over again only when one is at most
        RECOVER_FRACTION of that old (hysteresis). new_episode: the watchdog
        has just engaged."""
        limit = self._timeout_ns * (RECOVER_FRACTION if self.safe else 1.0)
        if self.cmd is not None and self.plant.t_ns - self.cmd_ns <= limit:
            self.safe = False
            return self.cmd, False
        new = not self.safe
        self.safe = True
        self.safe_episodes += new
        self.safe_steps += 1
        return self.safe_effort(), new

    # -- stepping ---------------------------------------------------------
    def ended(self) -> bool:
        """The run reached settings.end_time (never when it is 0)."""
        return self._end_k is not None and self.plant.k >= self._end_k

    def step(self, u) -> Optional[str]:
        """One step with the effort u held; None, or why the plant diverged
        (it then keeps its last finite state and steps no more)."""
        if not self.fresh:
            self.steps_without_fresh += 1
        self.fresh = False
        self.awaiting_ns = None          # lockstep: no state awaits until the next is out
        try:
            self.plant.step(u)
        except PlantDiverged as e:
            self.diverged = str(e)
            return self.diverged
        self.published = self._observe()
        return None

    def _observe(self) -> Published:
        p = self.plant
        sec, nsec = divmod(p.t_ns, 1_000_000_000)     # itf.ns_to_stamp (t_ns is an int)
        q, qd, u, contact = p.components()
        f = self.sensor.measure_components(contact)
        T = self._fk(q)
        return Published(sec, nsec, array.array('d', q), array.array('d', qd),
                         array.array('d', u), f,
                         (T[3], T[7], T[11]), quaternion(T))
