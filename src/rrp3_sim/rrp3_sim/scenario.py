"""Scenarios: one YAML file describes one experiment, validated on load.

A scenario file (see config/scenarios/*.yaml)::

    name: joint_pd_gravity           # optional; default: the file's stem
    description: Report 5.1 ...      # optional, one line
    duration: 3.0                    # s of simulation time (> 0)
    robot:                           # optional; default: the report arm (robot.yaml)
      description_file: package://rrp3_description/urdf/panda.urdf
      tip_link: panda_link8          # optional (a URDF's link; default: its only leaf)
      check_inertia: true            # optional; false accepts a published model as it is
    simulator:                       # simulator parameters (simulator --help)
      initial_positions: [0.0, -0.15, 0.0]
      wall: {enabled: true, stiffness: 2000.0}
    controller:                      # controller parameters (controller --help)
      controller: joint_pd_gravity   # the law
      q_desired: [0.6, -0.05, 0.4]   # the reference
    record: [/joint_states, ...]     # optional; default: all the suite's topics
    recorder:                        # optional: recorder parameters (recorder --help)
      storage: sqlite3               #   but bag, stats_file, topics (= record)

``robot:`` gives the robot once, for both nodes: ``description_file`` (a
robot YAML or a ``.urdf``: a path relative to the scenario file, an absolute
one, or ``package://rrp3_description/...``) becomes the simulator's and the
controller's ``robot_description_file``, ``tip_link`` and ``check_inertia``
their parameters of that name, unless a section sets its own (a mismatch
study: the controller believes another model than the one simulated). The
per-joint parameters then take one value per joint of that robot
(``initial_positions``, ``q_desired``, ``kp`` and ``kd`` of a joint law, ...);
a bare number for a list parameter is that one-element list (``kp: 100.0``:
every joint's gain, where the law takes one value for all).

Values not given keep the nodes' defaults (their parameter schemas,
``config/*_parameters.yaml``). Lockstep is the default mode of a scenario, so
that a rerun gives the same bag. Every key is checked as the nodes check it
(rrp3_sim.settings, rrp3_controllers.settings: the schema's entries, then the
node's own checks), and an error names the file, the key and what was expected.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import yaml

from rrp3_description.params import YAML_LOADER
from rrp3_description.resources import flatten
from rrp3_ros import settings as st
from rrp3_ros.validation import ParameterValueError

from .bag import SUITE_TOPICS
from .settings import recorder_schema, recorder_settings, simulator_schema, simulator_settings

TOP_KEYS = {'name', 'description', 'duration', 'robot', 'simulator', 'controller', 'record',
            'recorder'}
#: The keys of a scenario's `robot:`, and the node parameter each becomes.
ROBOT_KEYS = {'description_file': 'robot_description_file', 'tip_link': 'tip_link',
              'check_inertia': 'check_inertia'}
#: Simulator parameters the runner sets itself, and from what.
RUNNER_OWNED = {'end_time': 'from duration', 'expected_subscribers': 'the recorder and the controller',
                'status_file': 'DIR/simulator_status.json'}
#: Recorder parameters the runner sets itself, and from what.
RECORDER_RUNNER_OWNED = {'bag': 'DIR/bag', 'stats_file': 'DIR/recorder_stats.json',
                         'topics': 'from record:'}


class ScenarioError(ValueError):
    """A scenario file is invalid; the message names the file and the key."""


@dataclass(frozen=True)
class Scenario:
    path: Path
    name: str
    description: str
    duration: float
    simulator: dict = field(default_factory=dict)    #: resolved: every parameter, dotted names
    controller: dict = field(default_factory=dict)   #: resolved: every parameter, dotted names
    record: tuple = tuple(SUITE_TOPICS)
    recorder: dict = field(default_factory=dict)     #: resolved, without the runner-owned ones

    @property
    def law(self) -> str:
        return self.controller['controller']


def _fail(path: Path, key: str, why: str):
    raise ScenarioError(f'{path}: {key}: {why}')


def _check_given(path: Path, section: str, schema, given: dict, owned: dict) -> dict:
    """A scenario's section (nested or dotted) as dotted names, each a parameter
    of the node's schema that the runner does not set."""
    flat = flatten(given)
    for k in flat:
        if k not in schema:
            _fail(path, f'{section}.{k}', 'unknown parameter; expected one of '
                  + ', '.join(sorted(set(schema.params) - set(owned))))
        if k in owned:
            _fail(path, f'{section}.{k}', f'set by the experiment runner ({owned[k]}); remove it')
    return flat


def _robot(path: Path, given) -> dict:
    """A scenario's `robot:` as node parameters (ROBOT_KEYS), its file resolved
    against the scenario's directory (a package:// URI stays as it is)."""
    if given is None:
        return {}
    if not isinstance(given, dict):
        _fail(path, 'robot', 'expected a mapping with description_file (and optional '
              'tip_link, check_inertia)')
    for k in given:
        if k not in ROBOT_KEYS:
            _fail(path, f'robot.{k}', 'unknown key; expected one of ' + ', '.join(ROBOT_KEYS))
    out = {}
    f = given.get('description_file')
    if not isinstance(f, str) or not f.strip():
        _fail(path, 'robot.description_file', 'expected a robot YAML or .urdf (a path relative '
              f'to the scenario, absolute, or package://PKG/PATH), got {f!r}')
    f = f.strip()
    if not f.startswith('package://'):
        file = Path(f) if Path(f).is_absolute() else path.parent / f
        if not file.is_file():
            _fail(path, 'robot.description_file', f'{file}: no such file')
        f = str(file.resolve())
    out['robot_description_file'] = f
    if 'tip_link' in given:
        tip = given['tip_link']
        if not isinstance(tip, str):
            _fail(path, 'robot.tip_link', f'expected a link name, got {tip!r}')
        out['tip_link'] = tip
    if 'check_inertia' in given:
        if not isinstance(given['check_inertia'], bool):
            _fail(path, 'robot.check_inertia', f'expected true or false, got '
                  f'{given["check_inertia"]!r}')
        out['check_inertia'] = given['check_inertia']
    return out


def _lists(schema, flat: dict) -> dict:
    """A bare number given for a list parameter as that one-element list."""
    return {k: [x] if (k in schema and schema.params[k].type.endswith('_array')
                       and isinstance(x, (int, float)) and not isinstance(x, bool)) else x
            for k, x in flat.items()}


def _resolve_simulator(path: Path, given: dict, robot: Optional[dict] = None) -> dict:
    schema = simulator_schema()
    flat = _lists(schema, _check_given(path, 'simulator', schema, given, RUNNER_OWNED))
    # Lockstep is a scenario's default mode (a rerun gives the same bag).
    resolved = {**schema.defaults(), 'mode': 'lockstep', **(robot or {}), **flat}
    try:
        settings = simulator_settings(resolved)
        resolved = st.build(schema, resolved)          # the checked values (doubles as doubles)
    except ParameterValueError as e:
        _fail(path, 'simulator', str(e))
    from .core import simulated_robot
    from .plant import Plant, PlantError
    from .settings import for_robot
    try:
        robot_model = simulated_robot(settings)
        settings = for_robot(settings, robot_model)
        Plant(robot_model, settings.step_ns, settings.integrator, settings.wall,
              settings.q0, settings.qd0)
    except (PlantError, OSError, ValueError) as e:
        _fail(path, 'simulator', str(e))
    return resolved


def _resolve_controller(path: Path, given: dict, robot: Optional[dict] = None) -> dict:
    from rrp3_controllers.laws import LAWS
    from rrp3_controllers.settings import law_schema, resolve

    flat = {**(robot or {}), **flatten(given)}
    name = flat.get('controller')
    if name is None:
        _fail(path, 'controller.controller', f'missing; expected one of {", ".join(LAWS)}')
    if name not in LAWS:
        _fail(path, 'controller.controller', f'unknown law {name!r}; expected one of '
              + ', '.join(LAWS))
    schema = law_schema(name)            # what a node running that law declares
    for k in flat:
        if k not in schema:
            _fail(path, f'controller.{k}', f'not a parameter of {name}; expected one of '
                  + ', '.join(sorted(schema.params)))
    try:
        resolved, _ = resolve(_lists(schema, flat))
    except ParameterValueError as e:
        _fail(path, 'controller', str(e))
    return resolved


def _resolve_recorder(path: Path, given: dict) -> dict:
    schema = recorder_schema()
    flat = _check_given(path, 'recorder', schema, given, RECORDER_RUNNER_OWNED)
    try:
        recorder_settings(flat)
        resolved = st.build(schema, flat)
    except ParameterValueError as e:
        _fail(path, 'recorder', str(e))
    return {k: v for k, v in resolved.items() if k not in RECORDER_RUNNER_OWNED}


def read_mapping(path: Path, keys: set, error: type = ScenarioError) -> dict:
    """A YAML file's mapping, whose top-level keys are all in keys; else error
    (a ValueError class) naming the file and the key."""
    expected = ', '.join(sorted(keys))
    try:
        doc = yaml.load(path.read_text(encoding='utf-8'), Loader=YAML_LOADER)
    except OSError as e:
        raise error(f'{path}: cannot read: {e.strerror}') from None
    except yaml.YAMLError as e:
        raise error(f'{path}: not valid YAML: {e}') from None
    if not isinstance(doc, dict):
        raise error(f'{path}: expected a mapping with keys {expected}')
    for k in doc:
        if k not in keys:
            raise error(f'{path}: {k}: unknown key; expected one of {expected}')
    return doc


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file."""
    path = Path(path)
    doc = read_mapping(path, TOP_KEYS)
    duration = doc.get('duration')
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not duration > 0:
        _fail(path, 'duration', f'expected seconds of simulation time > 0, got {duration!r}')
    for k in ('simulator', 'controller', 'recorder'):
        if not isinstance(doc.get(k) or {}, dict):
            _fail(path, k, f'expected a mapping of {k} parameters')
    record = doc.get('record', list(SUITE_TOPICS))
    if not isinstance(record, list) or not record or not all(
            isinstance(t, str) and t.startswith('/') for t in record):
        _fail(path, 'record', 'expected a non-empty list of absolute topic names')
    name = doc.get('name', path.stem)
    if not isinstance(name, str) or not name or '/' in name:
        _fail(path, 'name', f'expected a non-empty name without "/", got {name!r}')
    robot = _robot(path, doc.get('robot'))
    return Scenario(
        path=path, name=name, description=str(doc.get('description', '')),
        duration=float(duration),
        simulator=_resolve_simulator(path, doc.get('simulator') or {}, robot),
        controller=_resolve_controller(path, doc.get('controller') or {}, robot),
        record=tuple(record),
        recorder=_resolve_recorder(path, doc.get('recorder') or {}))


def empty_output_dir(out: Path, overwrite: bool, error: type = ScenarioError) -> Path:
    """out as an empty directory for a run's outputs: an existing one that is
    not empty is refused with `error` (cleared with overwrite)."""
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        if not overwrite:
            raise error(f'{out} exists and is not empty; refusing to overwrite it '
                        '(use --overwrite or another --out)')
        import shutil
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    return out


def params_file(node_params: dict) -> str:
    """A ROS 2 params file (``/**: ros__parameters:``) of dotted parameters."""
    return st.params_file(node_params)


def shipped_scenarios() -> list[Path]:
    """The scenario files this package ships, in the report's order."""
    from rrp3_description.resources import share_file
    d = share_file('rrp3_sim', 'config', 'scenarios')
    return sorted(d.glob('*.yaml'))


#: The subdirectory of config/scenarios holding the scenarios of the other shipped
#: arms (the planar 2R, the Panda): found by name, run by the demo's "Other arms".
OTHER_ARMS = 'other_arms'


def other_arm_scenarios() -> list[Path]:
    """The scenario files of the other shipped arms (config/scenarios/other_arms/)."""
    from rrp3_description.resources import share_file
    return sorted((share_file('rrp3_sim', 'config', 'scenarios') / OTHER_ARMS).glob('*.yaml'))


def scenario_name(path: Path) -> str:
    """A scenario file's `name:` (its stem when it has none or cannot be read)."""
    try:
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    except (OSError, yaml.YAMLError):
        return path.stem
    name = doc.get('name') if isinstance(doc, dict) else None
    return name if isinstance(name, str) and name else path.stem


def find_scenario(arg: str, base_dir: Optional[Path] = None) -> Path:
    """A scenario given on the command line or in a sweep file: a file (as
    given, or relative to base_dir), or a shipped scenario's `name:` or file
    stem. ScenarioError listing the shipped names otherwise."""
    for path in (Path(arg), *(() if base_dir is None else (Path(base_dir) / arg,))):
        if path.is_file():
            return path
    shipped = shipped_scenarios() + other_arm_scenarios()
    for p in shipped:
        if arg in (p.stem, scenario_name(p)):
            return p
    raise ScenarioError(f'{arg}: no such file, nor a shipped scenario of that name or stem; '
                        'shipped: ' + ', '.join(scenario_name(p) for p in shipped)
                        + ' (see experiment --list)')
