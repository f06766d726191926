"""The fast mode: a scenario in one process, the lockstep run without middleware.

    experiment SCENARIO --fast [--out DIR]        (or rrp3_sim.fast.run)

The simulator's stepping core (core.SimulatorCore) and the controller's
(rrp3_controllers.core.ControllerCore) are driven in lockstep as the nodes
drive them over DDS: the state of step k (JointState, then the wrench of the
same stamp), the controller's answer to it, one step with that effort, and
so on to the scenario's duration. The two cores are the code the nodes run,
so the floats are the ROS run's by construction; the parity test compares
the two bags message for message.

Outputs as an experiment's: DIR/bag/ (rosbag2, written with the recorder's
BagWriter, the same topics, messages and log times = sim stamps as the
recorder writes in lockstep), params/, scenario.yaml, metrics.json and
figures/ (the same analysis, from the recorded series in memory).

A run whose plant diverges stops there: the bag and the metrics hold the
states up to the last finite one and metrics['status'] is 'diverged' (with
metrics['reason'], the reason); otherwise 'ok'. A state the controller
does not answer (a law's non-finite effort) gets the simulator's safe effort,
as a lockstep simulator applies it after lockstep_timeout.
"""
from __future__ import annotations

import array
import contextlib
import gc
import itertools
import json
import operator
import time
from pathlib import Path
from typing import Callable, NamedTuple, Optional

import numpy as np
from rosbags.interfaces import Nodetype

from rrp3_controllers import settings as controller_settings
from rrp3_controllers.core import ControllerCore
from rrp3_ros import interfaces as itf

from . import outcome
from .analysis.report import analyze_series
from .analysis.series import Series, message_columns
from .bag import SUITE_TOPICS, BagWriter, discovered_qos
from .cdr import Layout, Text, messages
from .core import SimulatorCore, simulated_robot
from .scenario import Scenario, empty_output_dir, params_file
from .settings import recorder_settings, simulator_settings

#: Wall seconds between two progress lines.
PROGRESS_S = 1.0
#: The suite's topics as the fast mode's bags name them (no namespace, as
#: the experiment runner's).
JOINT_STATES, WRENCH, EE_POSE, EFFORT_COMMANDS, CONTROLLER_STATE = (itf.qualify(t) for t in (
    itf.JOINT_STATES, itf.WRENCH, itf.EE_POSE, itf.EFFORT_COMMANDS, itf.CONTROLLER_STATE_TOPIC))
#: The controller's topics: one message per answered state.
ANSWER_TOPICS = (EFFORT_COMMANDS, CONTROLLER_STATE)


class FastRunError(RuntimeError):
    """The run could not start or write its outputs; the message says why."""


def _say_nothing(text: str) -> None:
    pass


def _settings(scenario: Scenario):
    """The simulator's and the controller's settings, as their nodes build them
    (rrp3_sim.settings, rrp3_controllers.settings)."""
    sim = simulator_settings({**scenario.simulator, 'end_time': scenario.duration})
    ctl = controller_settings.build_settings(scenario.controller)
    return sim, ctl['robot'], ctl          # the model the controller believes


class Lockstep(NamedTuple):
    """What a lockstep run published: states[k] is the simulator's Published
    of step k, answers[k] the controller's Answer to it (None: not answered)."""

    states: list
    answers: list
    diverged: Optional[str]          #: why the plant diverged, or None
    joint_names: tuple               #: the JointState's names
    stepping_s: float                #: wall time of the stepping (set-up excluded)


def simulate(scenario: Scenario, say: Callable[[str], None] = _say_nothing) -> Lockstep:
    """Step the scenario in lockstep, as the nodes do, to its duration."""
    sim_settings, ctl_robot, ctl_settings = _settings(scenario)
    sim_robot = simulated_robot(sim_settings)
    sim = SimulatorCore(sim_robot, sim_settings, mode='lockstep')    # end_time: the duration
    notes: dict = {}

    def note(key: str, text: str, level: str) -> None:
        if key not in notes:             # once per kind, like the node's throttled log
            notes[key] = text
            say(f'controller: {text}')
    ctl = ControllerCore(ctl_robot, ctl_settings, note)
    if ctl_settings['warning']:
        say(f'controller: {ctl_settings["warning"]}')
    force = ctl.law.needs_force
    names = list(sim_robot.joint_names)
    states, answers = [], []
    t0 = time.monotonic()
    with _no_gc():
        start = time.perf_counter()
        stepping = _step_all(sim, ctl, force, names, states, answers, scenario, say, t0)
    return Lockstep(states, answers, sim.diverged, tuple(names), stepping - start)


@contextlib.contextmanager
def _no_gc():
    """The cyclic garbage collector off meanwhile: the stepping and the bag
    make no reference cycles, only many small containers, on which its
    generational passes (ever longer, as the run's lists grow) were spent."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _step_all(sim, ctl, force, names, states, answers, scenario, say, t0) -> float:
    """The lockstep loop of simulate(); the perf_counter at its end."""
    plant = sim.plant
    last = t0
    while True:
        # As the simulator node: publish the state (it awaits its answer), take
        # the controller's command through the core's accept/drop rules, step
        # with the effort the core decides (the answer, or the safe effort).
        # The stamp the command's tag names is the answer's own (the
        # controller core makes the tag from it; test_fast checks they agree),
        # as the node has it from itf.parse_tag(label).
        o = sim.published
        states.append(o)
        sim.expect_answer()
        a = None
        if force:
            a = ctl.wrench(o.sec, o.nanosec, o.force)
        a = ctl.joint_state(o.sec, o.nanosec, names, o.position, o.velocity) if a is None else a
        answers.append(a)
        if sim.ended():
            break
        if a is not None:
            sim.offer(a.effort, a.sec * 1_000_000_000 + a.nanosec)
        if sim.step(sim.lockstep_effort()[0]) is not None:
            say(f'the plant diverged at t = {plant.t:.3f} s: {sim.diverged}')
            break
        if plant.k % 1000 == 0 and time.monotonic() - last >= PROGRESS_S:
            last = time.monotonic()
            say(f't = {plant.t:6.2f} / {scenario.duration:g} s sim ({last - t0:5.1f} s wall)')
    return time.perf_counter()


# ------------------------------------------------------------------ the bag
_SEC, _NSEC = operator.attrgetter('sec'), operator.attrgetter('nanosec')


def _stamps(items) -> tuple:
    """(sec, nanosec) of each item as two int64 arrays."""
    n = len(items)
    return (np.fromiter(map(_SEC, items), dtype=np.int64, count=n),
            np.fromiter(map(_NSEC, items), dtype=np.int64, count=n))


def _rows(col: list) -> np.ndarray:
    """N equally long rows of floats (array.array or tuples) as an N x n array."""
    width = len(col[0]) if col else 0
    if col and isinstance(col[0], array.array):       # their buffers, joined: no per-float work
        return np.frombuffer(b''.join(col), dtype=float).reshape(len(col), width)
    return np.fromiter(itertools.chain.from_iterable(col), dtype=float,
                       count=len(col) * width).reshape(len(col), width)


def _columns(col: list) -> np.ndarray:
    """_rows(col) as a writable array of its own (the analysis's input)."""
    return _rows(col).copy()


def _encoded(run: Lockstep, topic: str, stamps: Optional[tuple] = None, rows: bool = False):
    """The CDR messages of one topic, in step order (answered steps only for
    the controller's topics), as the nodes' publishers send them: a list of
    bytes, or with ``rows`` an N x size uint8 array (row i: message i), None
    when the topic's messages differ in length. The layouts come from the
    message definitions (cdr.Layout.of). ``stamps``: _stamps(run.states),
    when the caller has it already."""
    states = run.states
    if topic in ANSWER_TOPICS:
        return _answer_messages(topic, [a for a in run.answers if a is not None], rows)
    if topic not in SUITE_TOPICS:
        raise FastRunError(f'{topic}: not a topic of the suite')
    sec, nsec = _stamps(states) if stamps is None else stamps
    stamp = {'header.stamp.sec': sec, 'header.stamp.nanosec': nsec}
    if topic == JOINT_STATES:
        n = len(run.joint_names)
        fixed = {'header.frame_id': '', 'name': list(run.joint_names),
                 'position': n, 'velocity': n, 'effort': n}
        cols = {**stamp, 'position': _rows([s.position for s in states]),
                'velocity': _rows([s.velocity for s in states]),
                'effort': _rows([s.effort for s in states])}
    elif topic == WRENCH:
        fixed = {'header.frame_id': itf.BASE_FRAME}
        cols = {**stamp, 'wrench.force': _rows([s.force for s in states]),
                'wrench.torque': np.zeros((len(states), 3))}
    elif topic == EE_POSE:
        fixed = {'header.frame_id': itf.BASE_FRAME}
        cols = {**stamp, 'pose.position': _rows([s.ee_position for s in states]),
                'pose.orientation': _rows([s.ee_orientation for s in states])}
    else:                                                   # the clock
        fixed, cols = {}, {'clock.sec': sec, 'clock.nanosec': nsec}
    lay = Layout.of(SUITE_TOPICS[topic], fixed)
    return lay.encode_rows(cols) if rows else lay.encode(cols)


#: The ControllerState fields an Answer does not carry under their own name.
_DERIVED = {'force_valid': lambda a: a.force_desired is not None}


def answer_values(got: list, name: str, ts=None) -> list:
    """The values of ControllerState field ``name`` for the Answers got, as
    the controller node fills them: each Answer's attribute of that name
    (None for a nested message: zeros), or _DERIVED's rule. ts: the typestore
    (default rrp3_sim.bag's, from the installed .msg files)."""
    rule = _DERIVED.get(name)
    values = [rule(a) for a in got] if rule is not None else [getattr(a, name) for a in got]
    if any(v is None for v in values):
        if ts is None:
            from .bag import typestore
            ts = typestore()
        node, arg = dict(ts.fielddefs[SUITE_TOPICS[CONTROLLER_STATE]][1])[name]
        zero = (0.0,) * len(ts.fielddefs[arg][1]) if node == Nodetype.NAME else None
        values = [zero if v is None else v for v in values]
    return values


def _answer_messages(topic: str, got: list, rows: bool = False):
    if not got:
        return np.zeros((0, 0), dtype=np.uint8) if rows else []
    typename = SUITE_TOPICS[topic]
    if topic == EFFORT_COMMANDS:
        # The tag's length changes with the digits of the seconds: one layout per length.
        raws: list = [None] * len(got)
        by_len: dict = {}
        for j, a in enumerate(got):
            by_len.setdefault(len(a.tag.encode()), []).append(j)
        if rows and len(by_len) > 1:
            return None                     # messages of different lengths: no rows
        n = len(got[0].effort)             # one effort per joint
        for length, idx in by_len.items():
            lay = Layout.of(typename, {'layout.dim': 1, 'layout.dim.0.label': Text(length),
                                       'layout.dim.0.size': n, 'layout.dim.0.stride': n,
                                       'layout.data_offset': 0, 'data': n})
            cols = {'layout.dim.0.label': [got[j].tag.encode() for j in idx],
                    'data': _rows([got[j].effort for j in idx])}
            if rows:
                return lay.encode_rows(cols)    # one length: every message, in order
            for j, r in zip(idx, lay.encode(cols)):
                raws[j] = r
        return raws
    fixed, cols = _state_columns(typename, got)
    lay = Layout.of(typename, fixed)
    return lay.encode_rows(cols) if rows else lay.encode(cols)


def _state_columns(typename: str, got: list, ts=None) -> tuple:
    """(Layout.of's fixed, encode_rows' columns) of the controller's state
    messages, field by field from the message definition: the header from
    the Answer's stamp and frame_id, strings from the first Answer (one law
    per run), sequences of the first Answer's length (constant over a run),
    every other field a column of answer_values. ts: the typestore (default
    rrp3_sim.bag's, the installed .msg files)."""
    if ts is None:
        from .bag import typestore
        ts = typestore()
    a0 = got[0]
    sec, nsec = _stamps(got)
    fixed: dict = {'header.frame_id': a0.frame_id}
    cols: dict = {'header.stamp.sec': sec, 'header.stamp.nanosec': nsec}
    for name, (node, arg) in ts.fielddefs[typename][1]:
        if name == 'header':
            continue
        values = answer_values(got, name, ts)
        if node == Nodetype.BASE and arg[0] == 'string':
            fixed[name] = values[0]
        elif node == Nodetype.SEQUENCE:
            fixed[name] = len(values[0])
            if fixed[name]:
                cols[name] = _rows(values)
        elif node == Nodetype.NAME:                     # a nested message of numbers
            cols[name] = _rows(values)
        else:
            cols[name] = np.array(values)
    return fixed, cols


def _in_log_order(run: Lockstep, state_topics: list, answer_topics: list, raws: dict) -> tuple:
    """(topics, log times, CDR) of every message, in the order the recorder
    writes a lockstep run: step by step, the states' topics, then the answer's."""
    stamps = [s.sec * 1_000_000_000 + s.nanosec for s in run.states]
    if all(a is not None for a in run.answers):         # every step answered: interleave at once
        order = state_topics + answer_topics
        k = len(order)
        topics, times, data = order * len(stamps), [None] * (k * len(stamps)), [None] * (k * len(stamps))
        for i, t in enumerate(order):
            times[i::k] = stamps
            data[i::k] = raws[t]
        return topics, times, data
    topics, times, data = [], [], []
    it = {t: iter(raws[t]) for t in answer_topics}
    for j, (t_ns, a) in enumerate(zip(stamps, run.answers)):
        for t in state_topics:
            topics.append(t)
            times.append(t_ns)
            data.append(raws[t][j])
        if a is not None:
            for t in answer_topics:
                topics.append(t)
                times.append(t_ns)
                data.append(next(it[t]))
    return topics, times, data


def record_bag(path: Path, run: Lockstep, topics, recorder: Optional[dict] = None) -> dict:
    """The run's bag, as the recorder writes it in lockstep (log time = the
    sim stamp), through the recorder's BagWriter with the recorder's settings
    (``recorder``: its resolved parameters; storage, compression, reorder
    window) and the QoS the nodes' publishers offer; the count per topic."""
    rec = recorder_settings({**(recorder or {}), 'bag': str(path), 'topics': list(topics)})
    order = rec['topics']                    # the recorder's topics, in its order
    stamps = _stamps(run.states)
    state_topics = [t for t in order if t not in ANSWER_TOPICS]
    answer_topics = [t for t in order if t in ANSWER_TOPICS]
    rows = {t: _encoded(run, t, stamps, rows=True) for t in order}    # None: lengths differ
    qos = [discovered_qos()]
    bag = BagWriter(path, rec['storage'], False, rec['compression'], rec['reorder_window_ns'],
                    qos_of=lambda topic: qos)
    try:
        for t in order:
            bag.add_topic(t, SUITE_TOPICS[t])
        # Log times never decrease: no reorder queue, the whole bag in one call.
        if all(a is not None for a in run.answers) and all(r is not None for r in rows.values()):
            # Every step answered: a row per step, its topics' messages in log order.
            step_topics = state_topics + answer_topics
            bag.write_ordered_rows(step_topics, stamps[0] * 1_000_000_000 + stamps[1],
                                   [rows[t] for t in step_topics])
        else:
            raws = {t: _encoded(run, t, stamps) if r is None else messages(r)
                    for t, r in rows.items()}
            bag.write_ordered_many(*_in_log_order(run, state_topics, answer_topics, raws))
    finally:
        bag.close()
    return dict(bag.written)


# ------------------------------------------------------------- the analysis
def series(run: Lockstep, topics) -> tuple:
    """(joint states, controller state, wrench) Series of the recorded topics, as
    analysis.series reads them from a bag (None for a topic not recorded)."""
    states, answers = run.states, run.answers
    t = np.array([s.sec + s.nanosec * 1e-9 for s in states])
    # From the rows' buffers (_columns): np.array of a list of array('d')
    # reads them float by float; the same arrays.
    js = Series(t, {'q': _columns([s.position for s in states]),
                    'qd': _columns([s.velocity for s in states]),
                    'effort': _columns([s.effort for s in states])}) \
        if JOINT_STATES in topics else None
    w = Series(t, {'force': _columns([s.force for s in states])}) if WRENCH in topics else None
    got = [a for a in answers if a is not None]
    cs = None
    if CONTROLLER_STATE in topics and got:
        cs = Series(np.array([a.sec + a.nanosec * 1e-9 for a in got]),
                    message_columns(SUITE_TOPICS[CONTROLLER_STATE],
                                    lambda name: answer_values(got, name)))
    return js, cs, w


def _counts(run: Lockstep, topics) -> dict:
    answered = sum(a is not None for a in run.answers)
    return {t: answered if t in ANSWER_TOPICS else len(run.states) for t in topics}


# ------------------------------------------------------------------- a run
def run(scenario: Scenario, out_dir, *, write_bag: bool = True, figures: bool = True,
        overwrite: bool = False, say: Optional[Callable[[str], None]] = None,
        storage: Optional[str] = None) -> dict:
    """Run a scenario (a loaded rrp3_sim.scenario.Scenario) in fast mode into out_dir.

    Returns the metrics as written to out_dir/metrics.json, with
    ``status`` (rrp3_sim.outcome): 'ok', or 'diverged' (the plant diverged:
    ``reason`` says where and why; the outputs hold the run up to there;
    '' when ok), and ``run``: the
    mode, the number of steps, the set-up time (building the plant and the
    law), the wall time of the stepping and the bag, and steps/s over it. ``write_bag=False`` skips the bag, ``figures=False`` the PNGs
    (the metrics are the same). ``storage`` (mcap or sqlite3), when given,
    overrides the scenario's recorder section, as for experiment.run. Raises FastRunError when out_dir exists and
    is not empty (unless overwrite), or when a recorded topic is not one of
    the suite's (the fast run publishes only those).
    """
    say = say or _say_nothing
    unknown = [t for t in scenario.record if t not in SUITE_TOPICS]
    if unknown:
        raise FastRunError(f'{scenario.path}: record: {unknown} are not topics of the suite '
                           f'({", ".join(SUITE_TOPICS)}); the fast mode publishes only those')
    out = empty_output_dir(out_dir, overwrite, FastRunError)
    (out / 'params').mkdir(parents=True, exist_ok=True)
    (out / 'params' / 'simulator.yaml').write_text(params_file(
        {**scenario.simulator, 'end_time': scenario.duration}))
    (out / 'params' / 'controller.yaml').write_text(params_file(scenario.controller))
    (out / 'scenario.yaml').write_text(scenario.path.read_text())
    say(f'{scenario.name}: {scenario.description or scenario.law} '
        f'({scenario.duration:g} s, fast mode: one process, no middleware)')
    if scenario.simulator.get('mode', 'lockstep') != 'lockstep':
        say(f'note: the scenario sets simulator.mode = {scenario.simulator["mode"]}; '
            'the fast mode always steps in lockstep')
    t0 = time.perf_counter()
    lockstep = simulate(scenario, say)
    setup = time.perf_counter() - t0 - lockstep.stepping_s
    topics = tuple(scenario.record)
    t1 = time.perf_counter()
    recorder = {**scenario.recorder, **({'storage': storage} if storage else {})}
    with _no_gc():
        counts = (record_bag(out / 'bag', lockstep, topics, recorder) if write_bag
                  else _counts(lockstep, topics))
    wall = lockstep.stepping_s + time.perf_counter() - t1       # stepping + recording
    steps = len(lockstep.states) - 1
    diverged = lockstep.diverged
    say(f'{steps} steps in {wall:.2f} s ({steps / wall:,.0f} steps/s, set-up {setup:.2f} s), '
        f'{sum(counts.values())} messages' + (f' -> {out / "bag"}' if write_bag else ''))
    js, cs, w = series(lockstep, topics)
    if js is None:
        raise FastRunError(f'{scenario.path}: record: the analysis needs {JOINT_STATES}')
    m = analyze_series(js, cs, w, counts, out / 'figures' if figures else None, scenario,
                       bag=str(out / 'bag') if write_bag else None)
    m = outcome.with_status(
        {'scenario': scenario.name, 'description': scenario.description,
         'run': {'mode': 'fast', 'steps': steps, 'setup_s': round(setup, 6),
                 'wall_s': round(wall, 6),
                 'steps_per_s': round(steps / wall, 1) if wall > 0 else None}, **m},
        outcome.OK if diverged is None else outcome.DIVERGED, diverged or '')
    (out / 'metrics.json').write_text(json.dumps(m, indent=2))
    return m
