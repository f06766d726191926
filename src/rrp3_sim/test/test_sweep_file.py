"""Sweep files, the runs they expand to, rows and figures (no Dask, no ROS here;
the end-to-end sweeps are in integration/test_sweep.py)."""
import json
import subprocess

import numpy as np
import pytest
import yaml

from rrp3_sim.processes import executable
from rrp3_sim.scenario import load_scenario
from rrp3_sim.sweep import (BATCH_MAX, _lost, batch_size, flatten_metrics, make_task, run_batch,
                            run_one, run_sweep)
from rrp3_sim.sweepfile import SweepError, load_sweep

GRID = {'controller.kf': [0.0005, 0.001, 0.002], 'simulator.wall.stiffness': [1000.0, 4000.0]}


def sweep_file(tmp_path, **doc):
    doc = {'scenario': 'force_inner_position_p', **doc}
    p = tmp_path / 's.yaml'
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return p


@pytest.mark.parametrize('doc, key, expected', [
    ({'grid': GRID, 'grdi': {}}, 'grdi', 'unknown key; expected one of figures, grid, random, scenario'),
    ({'scenario': 'no_such_scenario', 'grid': GRID}, 'scenario', 'no such file, nor a shipped scenario'),
    ({'grid': {'controller.kff': [1.0]}}, 'grid.controller.kff', "no parameter 'kff'; expected one of"),
    ({'grid': {'wall.stiffness': [1.0]}}, 'grid.wall.stiffness', 'expected duration, simulator.<parameter>'),
    ({'grid': {'controller.kf.3': [1.0]}}, 'grid.controller.kf.3', 'controller.kf has 3 elements, no index 3'),
    ({'grid': {'simulator.wall.stiffness': [-5.0]}}, 'grid.simulator.wall.stiffness', 'wall.stiffness'),
    ({'grid': {'controller.kf': 0.001}}, 'grid.controller.kf', 'expected a non-empty list of values'),
    ({'grid': {}}, 'grid', 'nothing varies'),
    ({'random': {'samples': 0, 'keys': {'controller.kp.1': {'normal': [400.0, 40.0]}}}},
     'random.samples', 'expected an integer >= 1, got 0'),
    ({'random': {'samples': 2, 'keys': {'controller.kp.1': {'gauss': [400.0, 40.0]}}}},
     'random.keys.controller.kp.1', 'expected {uniform: [low, high]} or {normal: [mean, std]}'),
    ({'random': {'samples': 2, 'keys': {'controller.kp.1': {'uniform': [5.0, 1.0]}}}},
     'random.keys.controller.kp.1.uniform', 'expected low < high'),
    ({'random': {'samples': 2, 'keys': {'controller.kp.1': {'normal': [-400.0, 1.0]}}}},
     'random.keys.controller.kp.1', 'kp'),
    ({'grid': {'controller.kf': [0.001]}, 'random': {'samples': 2, 'keys': {
        'controller.kf': {'uniform': [0.0, 1.0]}}}}, 'random.keys.controller.kf', 'also in grid'),
    ({'grid': GRID, 'figures': [{'metrik': 'x'}]}, 'figures.0', 'expected a column name'),
])
def test_a_bad_sweep_file_names_the_file_the_key_and_what_was_expected(tmp_path, doc, key, expected):
    p = sweep_file(tmp_path, **doc)
    with pytest.raises(SweepError) as e:
        load_sweep(p)
    assert str(e.value).startswith(f'{p}: {key}: '), str(e.value)
    assert expected in str(e.value)


def test_the_command_reports_a_bad_sweep_file_and_exits_2(tmp_path):
    p = sweep_file(tmp_path, grid={'controller.kff': [1.0]})
    res = subprocess.run([executable('sweep'), str(p), '--out', str(tmp_path / 'o'), '--ros'],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert f'[sweep] error: {p}: grid.controller.kff: ' in res.stderr
    assert not (tmp_path / 'o').exists()
    res = subprocess.run([executable('sweep'), '--help'], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and '--scheduler' in res.stdout and 'results.csv' in res.stdout


def test_runs_are_the_grid_product_times_the_same_seeded_samples(tmp_path):
    p = sweep_file(tmp_path, grid=GRID, random={'samples': 4, 'seed': 7, 'keys': {
        'simulator.initial_positions.0': {'uniform': [-0.5, 0.5]},
        'controller.kp.1': {'normal': [400.0, 40.0]}}})
    sweep = load_sweep(p)
    runs = sweep.runs()
    assert len(runs) == 3 * 2 * 4 and [r.run for r in runs[:2]] == ['0000', '0001']
    assert list(runs[0].overrides) == sweep.keys == [*GRID, 'simulator.initial_positions.0',
                                                     'controller.kp.1']
    # every grid point gets the same samples, and a rerun the same ones
    draws = [tuple(r.overrides[k] for k in sweep.random) for r in runs]
    assert all(draws[i::4] == [draws[i]] * 6 for i in range(4))
    assert len(set(draws)) == 4 and draws == [tuple(r.overrides[k] for k in sweep.random)
                                              for r in load_sweep(p).runs()]
    assert all(-0.5 <= d[0] < 0.5 for d in draws)
    points = [(r.overrides['controller.kf'], r.overrides['simulator.wall.stiffness'])
              for r in runs[::4]]
    assert points == [(kf, k) for kf in GRID['controller.kf'] for k in GRID['simulator.wall.stiffness']]


def test_a_runs_scenario_is_the_base_with_its_overrides(tmp_path):
    p = sweep_file(tmp_path, grid={'controller.kf': [0.002], 'duration': [0.5],
                                   'simulator.initial_positions.1': [-0.2],
                                   'simulator.wall.damping': [5.0]})
    sweep = load_sweep(p)
    (run,) = sweep.runs()
    f = tmp_path / 'run.yaml'
    f.write_text(sweep.scenario_text(run))
    s = load_scenario(f)
    assert s.name == 'force_inner_position_p-0000' and s.duration == 0.5
    assert s.controller['kf'] == [0.002] * 3                    # a number sets every axis
    assert s.simulator['initial_positions'] == [0.0, -0.2, 0.0]  # .1: one element
    assert s.simulator['wall.damping'] == 5.0
    base = sweep.base
    assert {k: v for k, v in s.simulator.items() if k not in ('initial_positions', 'wall.damping')} \
        == {k: v for k, v in base.simulator.items() if k not in ('initial_positions', 'wall.damping')}
    assert {k: v for k, v in s.controller.items() if k != 'kf'} == \
        {k: v for k, v in base.controller.items() if k != 'kf'}


def test_a_run_that_cannot_start_is_a_failed_row_with_the_reason(tmp_path):
    p = sweep_file(tmp_path, grid={'controller.kf': [0.001]})
    sweep = load_sweep(p)
    (run,) = sweep.runs()
    text = sweep.scenario_text(run).replace('ki: [0.0, 0.0, 0.0]', 'ki: [0.0, -1.0, 0.0]')
    assert 'ki: [0.0, -1.0, 0.0]' in text
    out = tmp_path / 'runs' / run.run
    row = run_one({**make_task(sweep, run, tmp_path, ros=True, timeout_s=60.0),
                   'scenario_text': text})
    assert row['status'] == 'failed' and 'ki' in row['reason'] and 'ScenarioError' in row['reason']
    assert json.loads((out / 'result.json').read_text())['status'] == 'failed'


def test_batch_size_keeps_many_tasks_per_worker_and_one_ros_run_each():
    assert batch_size(9, 2, ros=False) == 1               # a small sweep: a run per task
    assert batch_size(1000, 2, ros=False) == BATCH_MAX == 20
    assert batch_size(320, 2, ros=False) == 10            # 32 tasks: 16 per worker
    assert batch_size(320, 0, ros=False) == 20            # no worker yet: as for one
    assert batch_size(1000, 2, ros=True) == 1             # ROS runs take seconds each


def test_a_batch_runs_its_runs_in_order_and_not_those_a_retry_finds_finished(tmp_path):
    """Dask retries a lost worker's task elsewhere: the runs of the batch that
    had finished (their result.json) are not run again; a task that did not
    come back keeps them too, and fails the others with the reason."""
    sweep = load_sweep(sweep_file(tmp_path, grid={'controller.kf': [0.001, 0.002, 0.004],
                                                  'duration': [0.05]}))
    tasks = [make_task(sweep, r, tmp_path, timeout_s=60.0) for r in sweep.runs()]
    assert all('duration: 0.05' in t['scenario_text'] for t in tasks)
    done = tmp_path / 'runs' / tasks[1]['run']
    done.mkdir(parents=True)
    finished = {'run': tasks[1]['run'], 'status': 'ok', 'reason': '', 'saturated': False,
                'wall_s': 1.0, 'metrics': {'x': 1.0}}
    (done / 'result.json').write_text(json.dumps(finished))
    (done / 'mark').write_text('kept')
    rows = run_batch(tasks)
    assert [r['run'] for r in rows] == [t['run'] for t in tasks]
    assert rows[1] == finished and (done / 'mark').exists()      # not run again
    for r, t in zip(rows[::2], tasks[::2]):
        assert r['status'] == 'ok', r
        assert json.loads((tmp_path / 'runs' / t['run'] / 'result.json').read_text()) == r
    lost = tmp_path / 'runs' / tasks[0]['run'] / 'result.json'
    lost.unlink()
    error = OSError('worker lost')
    assert _lost(tasks[1], error) == finished
    assert _lost(tasks[0], error) == {'run': tasks[0]['run'], 'status': 'failed', 'saturated': False,
                                      'reason': 'OSError: worker lost', 'metrics': {}}


def test_metrics_flatten_with_dots_and_list_indices():
    m = {'force': {'steady_measured': [0.0, 9.5, 0.0], 'peak_norm': 12.0}, 'duration_s': 1.0,
         'theory': [{'predicted': [1.0, 2.0], 'quantity': 'q'}]}
    assert flatten_metrics(m) == {
        'force.steady_measured.0': 0.0, 'force.steady_measured.1': 9.5,
        'force.steady_measured.2': 0.0, 'force.peak_norm': 12.0, 'duration_s': 1.0,
        'theory.0.predicted.0': 1.0, 'theory.0.predicted.1': 2.0, 'theory.0.quantity': 'q'}


def fake_results(sweep, out, status=lambda i: 'ok'):
    """result.json of every run, as workers write them: a metric that depends on
    the swept values, and its 'prediction'."""
    for i, r in enumerate(sweep.runs()):
        d = out / 'runs' / r.run
        d.mkdir(parents=True)
        kf, k = r.overrides['controller.kf'], r.overrides['simulator.wall.stiffness']
        err = 10.0 / (1.0 + kf * k)
        (d / 'result.json').write_text(json.dumps({
            'run': r.run, 'status': status(i), 'reason': '' if status(i) == 'ok' else 'why',
            'saturated': i == 1, 'wall_s': 1.0,
            'metrics': {'theory.1.measured': err + 1e-4, 'theory.1.predicted': err,
                        'error.final_norm': kf}}))


def test_a_finished_sweep_is_not_run_again_and_its_results_and_figures_are_written(tmp_path, capfd):
    p = sweep_file(tmp_path, grid=GRID, figures=[
        {'metric': 'theory.1.measured', 'theory': 'theory.1.predicted', 'label': 'err [N]'}])
    sweep = load_sweep(p)
    out = tmp_path / 'out'
    out.mkdir()
    (out / 'plan.json').write_text(json.dumps({'scenario': sweep.base.path.read_text(),
                                               'mode': 'ros',
                                               'runs': {r.run: r.overrides for r in sweep.runs()}}))
    fake_results(sweep, out, lambda i: 'diverged' if i == 4 else 'ok')
    rows = run_sweep(sweep, out, ros=True, workers=1)       # nothing to run: no cluster
    assert '(6 already finished, 0 to run)' in capfd.readouterr().err
    assert [r['status'] for r in rows] == ['ok'] * 4 + ['diverged', 'ok']
    header = (out / 'results.csv').read_text().splitlines()[0].split(',')
    assert header[:7] == ['run', 'status', 'reason', 'saturated', 'controller.kf',
                          'simulator.wall.stiffness', 'wall_s']
    assert {'theory.1.measured', 'theory.1.predicted', 'error.final_norm'} <= set(header)
    figs = {f.name: f for f in (out / 'figures').glob('*.png')}
    assert set(figs) == {'heatmap_theory.1.measured.png', 'stability.png'}
    assert all(f.stat().st_size > 10_000 for f in figs.values())
    # Another sweep into the same directory is refused.
    other = load_sweep(sweep_file(tmp_path, grid={'controller.kf': [0.003]}))
    with pytest.raises(SweepError, match='holds another sweep'):
        run_sweep(other, out, ros=True, workers=1)


def test_a_1d_sweep_with_random_keys_plots_each_metric_against_them(tmp_path):
    from rrp3_sim.analysis.sweep_figures import sweep_figures
    p = sweep_file(tmp_path, grid={'controller.kf': [0.001, 0.002]}, random={
        'samples': 20, 'seed': 3, 'keys': {'simulator.wall.stiffness': {'uniform': [500.0, 5000.0]}}})
    sweep = load_sweep(p)
    rows = []
    for i, r in enumerate(sweep.runs()):
        k = r.overrides['simulator.wall.stiffness']
        rows.append({'run': r.run, 'status': 'diverged' if i == 3 else 'ok', 'saturated': False,
                     **r.overrides, 'error.final_norm': 10.0 / (1 + r.overrides['controller.kf'] * k)})
    (fig,) = sweep_figures(sweep, rows, tmp_path / 'figs')
    assert fig.name == 'error.final_norm.png' and fig.stat().st_size > 10_000
    assert np.isfinite([r['error.final_norm'] for r in rows]).all()


def test_the_shipped_force_sweep_loads_and_its_figures_name_the_theory_rows():
    from rrp3_sim.sweep import shipped_sweeps
    (path,) = [p for p in shipped_sweeps() if p.stem == 'force_p_kf_stiffness']
    sweep = load_sweep(path)
    assert sweep.base.law == 'force_inner_position' and sweep.varying == list(sweep.grid)
    assert len(sweep.runs()) == 16
    assert [f.theory for f in sweep.figures][:2] == ['theory.1.predicted', 'theory.0.predicted.1']
    # theory.1 is the steady force error along n that analysis/theory.py predicts
    from rrp3_description import load_robot
    from rrp3_sim.analysis.theory import predict
    rows = predict(sweep.base, load_robot()).rows
    assert 'error along n' in rows[1][0] and abs(rows[1][1] - 10.0 / 3.0) < 1e-12
