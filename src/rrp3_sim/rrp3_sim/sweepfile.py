"""Sweep files: one base scenario and what varies, expanded into runs (pure, no Dask).

A sweep file (see config/sweeps/*.yaml)::

    scenario: force_inner_position_p   # a shipped scenario's name or stem, or a path
    grid:                              # the product of these lists (file order, last fastest)
      controller.kf: [0.0005, 0.001, 0.002]
      simulator.wall.stiffness: [1000.0, 2000.0, 4000.0]
      duration: [2.0]                  # a one-element list: the same for every run
    random:                            # optional: these samples at every grid point
      samples: 100
      seed: 1                          # optional, default 0
      keys:
        simulator.initial_positions.0: {uniform: [-0.5, 0.5]}   # [low, high)
        controller.kp.1: {normal: [400.0, 40.0]}                # [mean, std]
    figures:                           # optional: results.csv columns to plot
      - error.final_norm
      - {metric: theory.1.measured, theory: theory.1.predicted, label: steady force error [N]}

A key is ``duration``, ``simulator.<parameter>`` or ``controller.<parameter>``
(dotted names, as in the scenario and ``--help``), optionally followed by
``.<index>`` to set one element of a list parameter (an initial_positions
not given is the robot's home: ``simulator.initial_positions.1`` sets joint 2
of it). A number given for a list parameter sets every element
(``controller.kf: 0.001`` is kf = [0.001]*3).

Every grid point is checked with the scenario loader when the file is loaded
(and each random key with the centre of its distribution), so an error names
the sweep file, the key and what was expected. A random sample outside a
parameter's range fails that run only (a row with the loader's reason).
"""
from __future__ import annotations

import itertools
import json
import numbers
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import yaml

from rrp3_description.params import YAML_DUMPER
from rrp3_description.resources import flatten, unflatten

from .scenario import (RUNNER_OWNED, Scenario, ScenarioError, find_scenario, load_scenario,
                       read_mapping)
from .settings import SIZED_BY_ROBOT, for_robot, simulator_settings

TOP_KEYS = {'scenario', 'grid', 'random', 'figures'}
RANDOM_KEYS = {'samples', 'seed', 'keys'}
DISTRIBUTIONS = {'uniform': '[low, high]', 'normal': '[mean, std]'}
SECTIONS = ('simulator', 'controller')


class SweepError(ValueError):
    """A sweep file is invalid; the message names the file and the key."""


@dataclass(frozen=True)
class Figure:
    metric: str                  #: a column of results.csv
    theory: str | None = None    #: a column holding the prediction of that metric
    label: str | None = None


@dataclass(frozen=True)
class Run:
    run: str                     #: the run's id, e.g. '0007' (its directory under runs/)
    overrides: dict              #: sweep key -> value, the grid's keys then the random ones


@dataclass(frozen=True)
class Sweep:
    path: Path
    base: Scenario               #: the base scenario, validated
    grid: dict                   #: key -> list of values
    samples: int                 #: random samples per grid point (1 without `random:`)
    random: dict                 #: key -> (distribution, (a, b))
    seed: int
    figures: tuple = field(default_factory=tuple)

    @property
    def keys(self) -> list[str]:
        """Every swept key, in the order of results.csv's columns."""
        return list(self.grid) + list(self.random)

    @property
    def varying(self) -> list[str]:
        """The grid keys with more than one value (the axes of the figures)."""
        return [k for k, vs in self.grid.items() if len(vs) > 1]

    def runs(self) -> list[Run]:
        """Every run: each grid point (itertools.product order) times the samples.

        The same samples are used at every grid point (common random numbers),
        so that the grid's cells differ only by the grid's values."""
        rng = np.random.default_rng(self.seed)
        draws = {k: (rng.uniform(a, b, self.samples) if dist == 'uniform'
                     else rng.normal(a, b, self.samples)).tolist()
                 for k, (dist, (a, b)) in self.random.items()}
        points = list(itertools.product(*self.grid.values()))
        n = len(points) * self.samples
        width = max(4, len(str(n - 1)))
        out = []
        for point in points:
            for s in range(self.samples):
                ov = dict(zip(self.grid, point))
                ov.update({k: d[s] for k, d in draws.items()})
                out.append(Run(f'{len(out):0{width}d}', ov))
        return out

    @cached_property
    def base_doc(self) -> dict:
        """The base scenario's file as given (untouched keys keep the nodes' defaults)."""
        return yaml.safe_load(self.base.path.read_text(encoding='utf-8'))

    def scenario_text(self, run: Run) -> str:
        """The run's scenario file: the base file with the run's overrides."""
        return run_scenario_text(self.base, run.overrides, f'{self.base.name}-{run.run}',
                                 self.base_doc)


def cell_value(v):
    """A value as one cell of results.csv: numbers, strings and booleans as
    they are, anything else (a list) as JSON."""
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return json.dumps(v)


def _fail(path: Path, key: str, why: str):
    raise SweepError(f'{path}: {key}: {why}')


def _parse_key(base: Scenario, key: str) -> tuple[str, str, int | None]:
    """(section, parameter, index or None) of a sweep key; ValueError with the reason."""
    if key == 'duration':
        return 'duration', '', None
    section, _, rest = key.partition('.')
    if section not in SECTIONS or not rest:
        raise ValueError('expected duration, simulator.<parameter> or controller.<parameter>'
                         ' (optionally .<index> of a list)')
    params = getattr(base, section)
    if rest in params:
        return section, rest, None
    head, _, tail = rest.rpartition('.')
    if head in params and tail.isdigit():
        value = _current(base, section, head)
        if not isinstance(value, list):
            raise ValueError(f'{section}.{head} is not a list, it has no element {tail}')
        if int(tail) >= len(value):
            raise ValueError(f'{section}.{head} has {len(value)} elements, no index {tail}')
        return section, head, int(tail)
    settable = set(params) - (RUNNER_OWNED if section == 'simulator' else set())
    raise ValueError(f'{section} has no parameter {rest!r}; expected one of '
                     + ', '.join(sorted(settable)))


def _current(base: Scenario, section: str, param: str):
    """The base scenario's value of a parameter, as the node runs it: an
    empty initial_positions or initial_velocities is the robot's home or
    zeros (settings.for_robot), so that ``.<index>`` sets one joint of it."""
    value = getattr(base, section)[param]
    if section == 'simulator' and param in SIZED_BY_ROBOT and value == []:
        from .core import simulated_robot
        s = simulator_settings(base.simulator)
        value = getattr(for_robot(s, simulated_robot(s)), SIZED_BY_ROBOT[param]).tolist()
    return value


def run_scenario_text(base: Scenario, overrides: dict, name: str, doc: dict | None = None) -> str:
    """The base scenario's file (or its doc) with overrides applied to its given
    values (untouched keys keep the nodes' defaults), as YAML text."""
    doc = dict(yaml.safe_load(base.path.read_text(encoding='utf-8')) if doc is None else doc)
    robot = doc.get('robot')
    if isinstance(robot, dict) and isinstance(robot.get('description_file'), str):
        f = robot['description_file']     # relative to the base scenario: made absolute, as the
        if not f.startswith('package://') and not Path(f).is_absolute():    # run's file is elsewhere
            doc['robot'] = {**robot, 'description_file': str((base.path.parent / f).resolve())}
    given = {s: flatten(doc.get(s) or {}) for s in SECTIONS}
    for key, value in overrides.items():
        section, param, index = _parse_key(base, key)
        if section == 'duration':
            doc['duration'] = value
            continue
        current = given[section].get(param, _current(base, section, param))
        if index is not None:
            current = list(current)
            current[index] = value
            value = current
        elif isinstance(current, list) and isinstance(value, numbers.Real) \
                and not isinstance(value, bool):
            value = [value] * len(current)
        given[section][param] = value
    doc.update({s: unflatten(given[s]) for s in SECTIONS}, name=name)
    return yaml.dump(doc, Dumper=YAML_DUMPER, sort_keys=False, default_flow_style=None, width=100)


def _check_point(path: Path, base: Scenario, overrides: dict, where: str) -> None:
    """Load the scenario of these overrides; SweepError naming `where` if it fails."""
    import tempfile
    text = run_scenario_text(base, overrides, base.name)
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / f'{base.name}.yaml'
        p.write_text(text)
        try:
            load_scenario(p)
        except ScenarioError as e:
            _fail(path, where, str(e).replace(f'{p}: ', '', 1))


def _number_list(path, key, value, n, what):
    if not isinstance(value, list) or len(value) != n or not all(
            isinstance(x, numbers.Real) and not isinstance(x, bool) and np.isfinite(x)
            for x in value):
        _fail(path, key, f'expected {what}, got {value!r}')
    return tuple(float(x) for x in value)


def _load_random(path: Path, doc) -> tuple[int, int, dict]:
    if doc is None:
        return 1, 0, {}
    if not isinstance(doc, dict):
        _fail(path, 'random', 'expected a mapping with samples, seed and keys')
    for k in doc:
        if k not in RANDOM_KEYS:
            _fail(path, f'random.{k}', f'unknown key; expected one of {", ".join(sorted(RANDOM_KEYS))}')
    samples, seed = doc.get('samples'), doc.get('seed', 0)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        _fail(path, 'random.samples', f'expected an integer >= 1, got {samples!r}')
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        _fail(path, 'random.seed', f'expected an integer >= 0, got {seed!r}')
    keys = doc.get('keys')
    if not isinstance(keys, dict) or not keys:
        _fail(path, 'random.keys', 'expected a mapping of sweep keys to {uniform: [low, high]} '
              'or {normal: [mean, std]}')
    out = {}
    for key, spec in keys.items():
        where = f'random.keys.{key}'
        if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
            _fail(path, where, 'expected {uniform: [low, high]} or {normal: [mean, std]}, '
                  f'got {spec!r}')
        (dist, args), = spec.items()
        a, b = _number_list(path, f'{where}.{dist}', args, 2, f'{DISTRIBUTIONS[dist]}: 2 numbers')
        if dist == 'uniform' and not a < b:
            _fail(path, f'{where}.uniform', f'expected low < high, got [{a:g}, {b:g}]')
        if dist == 'normal' and not b >= 0.0:
            _fail(path, f'{where}.normal', f'expected std >= 0, got {b:g}')
        out[str(key)] = (dist, (a, b))
    return samples, seed, out


def _load_figures(path: Path, doc) -> tuple:
    if doc is None:
        return ()
    if not isinstance(doc, list):
        _fail(path, 'figures', 'expected a list of results.csv columns or '
              '{metric: COLUMN, theory: COLUMN, label: TEXT}')
    out = []
    for i, f in enumerate(doc):
        if isinstance(f, str):
            f = {'metric': f}
        if not isinstance(f, dict) or not isinstance(f.get('metric'), str) or \
                set(f) - {'metric', 'theory', 'label'} or \
                not all(isinstance(v, str) for v in f.values()):
            _fail(path, f'figures.{i}', 'expected a column name or {metric: COLUMN, '
                  f'theory: COLUMN, label: TEXT}} (strings), got {f!r}')
        out.append(Figure(**f))
    return tuple(out)


def load_sweep(path) -> Sweep:
    """Read and validate a sweep file (its base scenario and every grid point)."""
    path = Path(path)
    doc = read_mapping(path, TOP_KEYS, SweepError)
    ref = doc.get('scenario')
    if not isinstance(ref, str) or not ref:
        _fail(path, 'scenario', 'expected the name of a shipped scenario or a path to one')
    try:
        base = load_scenario(find_scenario(ref, path.parent))
    except ScenarioError as e:
        _fail(path, 'scenario', str(e))
    grid = doc.get('grid') or {}
    if not isinstance(grid, dict):
        _fail(path, 'grid', 'expected a mapping of sweep keys to lists of values')
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            _fail(path, f'grid.{key}', f'expected a non-empty list of values, got {values!r}')
    samples, seed, random = _load_random(path, doc.get('random'))
    if not grid and not random:
        _fail(path, 'grid', 'nothing varies: give grid: and/or random:')
    both = set(grid) & set(random)
    if both:
        _fail(path, f'random.keys.{sorted(both)[0]}', 'also in grid: a key varies in one place')
    for key in list(grid) + list(random):
        try:
            _parse_key(base, key)
        except ValueError as e:
            _fail(path, f'grid.{key}' if key in grid else f'random.keys.{key}', str(e))
    centre = {k: (a + b) / 2 if dist == 'uniform' else a for k, (dist, (a, b)) in random.items()}
    for key, (dist, _) in random.items():
        _check_point(path, base, {key: centre[key]}, f'random.keys.{key}')
    for point in itertools.product(*grid.values()):
        ov = dict(zip(grid, point))
        where = f'grid.{next(iter(ov))}' if len(ov) == 1 else \
            'grid point ' + ', '.join(f'{k}={v!r}' for k, v in ov.items())
        _check_point(path, base, {**ov, **centre}, where)
    return Sweep(path=path, base=base, grid={str(k): v for k, v in grid.items()},
                 samples=samples, random=random, seed=seed,
                 figures=_load_figures(path, doc.get('figures')))
