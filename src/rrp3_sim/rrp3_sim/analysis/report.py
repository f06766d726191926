"""One run's analysis: metrics.json and figures/ from its bag."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import numpy as np

from rrp3_description import load_robot

from ..bag import SUITE_TOPICS, BagError, find_bag, read_bag
from . import figures, metrics, spaces
from .sections import ANIMATION
from .series import Series, controller_state, joint_states, wrench


def _round(x, nd=6):
    if isinstance(x, dict):
        return {k: _round(v, nd) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_round(v, nd) for v in np.asarray(x).tolist()]
    if isinstance(x, float):
        return None if not np.isfinite(x) else round(x, nd)
    return x


def _plant_model(scenario):
    """The simulator's robot of the scenario (its file and payload), else the packaged one."""
    if scenario is None:
        return load_robot()
    from rrp3_ros.validation import robot_of
    s = scenario.simulator
    return robot_of(s, s['payload_mass'])


def _true_change(plant, initial):
    """The plant's inertial parameters minus the estimate's start, or None (unknown plant)."""
    from rrp3_description import inertial_parameters
    try:
        return inertial_parameters(plant) - initial
    except ValueError:          # a plant with rotors has no regressor parameters
        return None


def analyze_bag(bag_path: Path, fig_dir: Optional[Path], scenario=None,
                animation: bool = True, robot=None) -> dict:
    """Metrics of a bag (and its figures in fig_dir). BagError if it can't be read.

    Only the suite's topics are read: a bag from `ros2 bag record -a` may hold
    others (/rosout, /parameter_events, ...). robot: the plant's model (default:
    the scenario's simulator's, else the packaged arm)."""
    bag = read_bag(bag_path, SUITE_TOPICS)
    return analyze_series(joint_states(bag), controller_state(bag), wrench(bag),
                          {k: len(v) for k, v in bag.topics.items()}, fig_dir, scenario,
                          bag=str(bag.path), title=bag.path.name, animation=animation,
                          robot=robot)


def _animate(path: Path, title: str, robot, js: Series, cs: Optional[Series],
             w: Optional[Series], scenario) -> Path:
    """The arm in motion (animation.py) from the run's series."""
    from . import animation as anim
    ref = None
    if cs is not None:
        ref = (cs.t, cs['reference'], 'task' if cs['space'] == 1 else 'joint')
    return anim.animate(path, title, robot, js.t, js['q'], reference=ref,
                        force=None if w is None else (w.t, w['force']),
                        wall=anim.wall_of(scenario), task_axes=_task_axes(scenario, cs))


def _task_axes(scenario, cs: Optional[Series]) -> Optional[spaces.TaskAxes]:
    """The components of the run's task-space state (None: a joint-space law or no state)."""
    if cs is None or cs['space'] != 1:
        return None
    return spaces.task_axes(None if scenario is None else scenario.controller,
                            cs['measurement'].shape[1])


def analyze_series(js: Series, cs: Optional[Series], w: Optional[Series], messages: dict,
                   fig_dir: Optional[Path], scenario=None, bag: Optional[str] = None,
                   title: str = '', animation: bool = True, robot=None) -> dict:
    """Metrics of a run's series (those of its bag: series.py), and its figures
    in fig_dir (None: no figures, no animation): the PNG plots and, unless
    ``animation`` is false, the arm in motion (``arm.gif``, listed first).
    ``messages``: the count per topic. Any arm: joint names, units and the
    number of joints come from ``robot`` (default: the scenario's simulator's
    robot, else the packaged arm), task components from the law's task axes."""
    if robot is None:
        robot = _plant_model(scenario)
    if js['q'].shape[1] != robot.n:
        raise BagError(f'{bag or title}: /joint_states has {js["q"].shape[1]} joints, the robot '
                       f'{robot.params.name} {robot.n}; give the run\'s robot (analyze --robot)')
    if scenario is not None:
        title = scenario.name
    elif cs is not None:
        title = cs['controller']
    out: dict = {
        'bag': bag,
        'messages': dict(messages),
        'duration_s': float(js.t[-1] - js.t[0]),
    }
    if fig_dir is None:
        plot = lambda fn, name, *args: None  # noqa: E731 - no figures
    else:
        fig_dir.mkdir(parents=True, exist_ok=True)
        plot = lambda fn, name, *args: fn(fig_dir / name, title, *args)  # noqa: E731
    joint_ref = cs if cs is not None and cs['space'] == 0 else None
    out['joints'] = {'names': list(robot.joint_names),
                     'position_units': list(spaces.joint_units(robot)),
                     'effort_units': list(spaces.effort_units(robot)),
                     'effort_limits': [float(x) for x in robot.effort_limit]}
    figs = [plot(_animate, ANIMATION, robot, js, cs, w, scenario) if animation else None,
            plot(figures.joints, 'joints.png', js.t, js['q'],
                 None if joint_ref is None else (joint_ref.t, joint_ref['reference']),
                 spaces.joint_labels(robot)),
            plot(figures.efforts, 'efforts.png', js.t, js['effort'], robot.effort_limit,
                 spaces.effort_labels(robot))]
    energy = robot.kinetic_energy(js['q'], js['qd']) + robot.potential_energy(js['q'])
    out['energy_J'] = {'initial': float(energy[0]), 'final': float(energy[-1]),
                       'min': float(np.min(energy)), 'max': float(np.max(energy))}
    out['peak_effort'] = metrics.peak_abs(js['effort'])
    if cs is not None:
        task = cs['space'] == 1
        e = cs['error']
        axes = _task_axes(scenario, cs)
        units = axes.units() if task else spaces.joint_units(robot)
        labels = (axes.labels('e_') if task else spaces.joint_error_labels(robot))
        out['controller'] = cs['controller']
        out['space'] = 'task' if task else 'joint'
        if task:
            out['task_axes'] = ''.join(spaces.AXES[a] for a in axes.axes)
        out['error'] = {
            'unit': spaces.common_unit(units),
            'final_norm': metrics.final_error(e),
            'final': e[-1],
            'rms_norm': metrics.rms_error(e),
            'settling_time_s': metrics.settling_time(cs.t, e),
            'overshoot_percent': metrics.overshoot_percent(cs['measurement']),
        }
        figs.append(plot(figures.errors, 'error.png', cs.t, e, task, labels,
                         spaces.common_unit(units)))
        if task:
            figs.append(plot(figures.task, 'task.png', cs.t, cs['measurement'], cs['reference'],
                             axes.labels()))
        if cs['force_valid'].any():
            fd = cs['force_desired'][cs['force_valid']]
            fm = cs['force_measured'][cs['force_valid']]
            out['force'] = {'desired': fd[-1], 'steady': metrics.steady(fm),
                            'steady_error': fd[-1] - metrics.steady(fm)}
    if cs is not None and cs['parameter_estimate'].shape[1] > 0:
        pe = cs['parameter_estimate']
        out['parameter_estimate'] = {'initial': pe[0], 'final': pe[-1]}
        figs.append(plot(figures.parameter_estimate, 'parameters.png', cs.t, pe,
                         _true_change(robot, pe[0]) if scenario else None))
    if w is not None and np.any(w['force'] != 0.0):
        out.setdefault('force', {})['steady_measured'] = metrics.steady(w['force'])
        out['force']['peak_norm'] = float(np.max(np.linalg.norm(w['force'], axis=1)))
        fd = cs['force_desired'] if cs is not None and cs['force_valid'].any() else None
        figs.append(plot(figures.forces, 'force.png', w.t, w['force'],
                         cs.t if fd is not None else None, fd))
    if scenario is not None:
        from .theory import predict
        pred = predict(scenario, robot)
        if pred:
            out['theory'] = pred.compare(out, cs, w)
    out['figures'] = [str(p.name) for p in figs if p is not None]
    return _round(out)


def analyze_run(out_dir: Path, scenario=None, figures: bool = True,
                animation: bool = True, robot=None) -> dict:
    """Analyse an experiment directory; writes metrics.json and (figures) figures/,
    with the animation unless ``animation`` is false (robot: as analyze_series)."""
    out_dir = Path(out_dir)
    if scenario is None and (out_dir / 'scenario.yaml').exists():
        from ..scenario import load_scenario
        scenario = load_scenario(out_dir / 'scenario.yaml')
    m = analyze_bag(find_bag(out_dir), out_dir / 'figures' if figures else None, scenario,
                    animation, robot)
    if scenario is not None:
        m = {'scenario': scenario.name, 'description': scenario.description, **m}
    (out_dir / 'metrics.json').write_text(json.dumps(m, indent=2))
    return m


def summary_lines(m: dict) -> list[str]:
    """A few human lines of a metrics dict."""
    lines = [f"{m.get('scenario', m.get('controller', ''))}: {m['duration_s']:.3f} s, "
             f"{sum(m['messages'].values())} messages"]
    if 'error' in m:
        e = m['error']
        lines.append(f"  error ({m['space']}, {e['unit']}): final {e['final_norm']:.3g}, "
                     f"rms {e['rms_norm']:.3g}, settling {e['settling_time_s']} s, "
                     f"overshoot {e['overshoot_percent']} %")
    if 'force' in m:
        lines.append(f"  force [N]: {m['force']}")
    lines.append(f"  peak effort: {m['peak_effort']}; energy [J]: {m['energy_J']}")
    if 'theory' in m:
        for row in m['theory']:
            lines.append(f"  theory: {row['quantity']}: predicted {row['predicted']}, "
                         f"measured {row['measured']} ({row['agreement']})")
    return lines
