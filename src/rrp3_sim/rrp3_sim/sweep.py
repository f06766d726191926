"""The sweep command: many runs of one scenario, on Dask.

    sweep SWEEP.yaml --out DIR [--workers N | --scheduler tcp://HOST:PORT] [--ros] [--bags]
          [--run-figures] [--batch N]

Expands the sweep file (sweepfile.py: a base scenario, a grid, random
samples) into runs and hands them to Dask workers: a LocalCluster of N worker
processes with one thread each (default: one per core), or an existing
cluster at --scheduler (dask scheduler / dask worker, dask-jobqueue,
Kubernetes; its workers need rrp3 installed and DIR on a shared filesystem).

Each run is the fast in-process mode by default, or with --ros a full ROS
experiment (the experiment runner: recorder, controller and simulator
processes), each in its own private ROS domain. Fast runs go to the workers
in batches (--batch N runs per Dask task; by default up to 20, and at least
16 tasks per worker): a Dask task costs the scheduler and the client ~10 ms
of CPU, a 1 s fast run ~150 ms.

DIR holds: results.csv (and results.parquet if pyarrow is importable), one
row per run; runs/<run>/ each run's outputs (metrics.json, its scenario.yaml;
bag/ only with --bags, figures/ only with --run-figures: a run's PNGs and
animation take ~3 s, ten times a short fast run) and result.json once it finished;
scenarios/<run>.yaml the run's scenario (replayable with `experiment`);
figures/ the sweep's figures; plan.json what the sweep is.

Re-running the same command skips the runs that finished (ok or diverged)
and retries the failed and unfinished ones (after Ctrl-C or a lost worker).
A failed run is a row with its reason, never the end of the sweep.

Exit status: 0 when every run finished (ok or diverged), 1 when some failed,
2 for a bad sweep file or DIR, 130 on Ctrl-C.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import sys
import time
import traceback
from pathlib import Path

from . import outcome
from .sweepfile import Run, Sweep, SweepError, cell_value, load_sweep

#: Statuses of a finished run (a rerun skips them); 'failed' runs are retried.
FINISHED = (outcome.OK, outcome.DIVERGED)
#: Default wall-time limit of one --ros run (a run that hangs fails, the sweep goes on).
RUN_TIMEOUT_S = 600.0
#: Fast runs per Dask task at most, by default (--batch): the scheduler and
#: the client spend ~10 ms of CPU per task here, on the cores the workers
#: use, against ~150 ms for a 1 s fast run.
BATCH_MAX = 20
#: Tasks per worker at least, by default: the last ones end close together.
TASKS_PER_WORKER = 16
#: What a sweep needs beyond rrp3's own dependencies: Dask and its distributed
#: scheduler (the modules, as pip names them; requirements/runtime.txt pins them).
DASK_MODULES = ('dask', 'distributed')


def _say(msg: str) -> None:
    print(f'[sweep] {msg}', file=sys.stderr, flush=True)


# ------------------------------------------------------------------ one run
def _run_fast(scenario, out: Path, bags: bool, figures: bool) -> dict:
    """One run in fast mode (rrp3_sim.fast: the nodes' stepping code in one process)."""
    from .fast import run as fast_run
    return fast_run(scenario, out, write_bag=bags, figures=figures)


def _run_ros(scenario, out: Path, bags: bool, timeout_s: float, figures: bool) -> dict:
    """One run as a full ROS experiment: the `experiment` executable (which
    stops its nodes on SIGINT), in a leased private domain, at most timeout_s.
    Its metrics.json, whose status and reason (ok, diverged, failed) agree with
    the experiment's exit code; RuntimeError when there is none that does."""
    import subprocess

    from .processes import executable
    from rrp3_ros.lifecycle import PARENT_ENV
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}
    # A lost or stopped worker: the experiment gets SIGINT and stops its nodes.
    env[PARENT_ENV] = str(os.getpid())
    proc = subprocess.Popen([executable('experiment'), str(scenario.path), '--out', str(out)]
                            + ([] if figures else ['--no-figures']),
                            env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        output, _ = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.send_signal(2)
        try:
            output, _ = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            output, _ = proc.communicate()
        output += f'\n[sweep] stopped after {timeout_s:g} s (--run-timeout)\n'
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    (out / 'logs').mkdir(parents=True, exist_ok=True)
    (out / 'logs' / 'experiment.log').write_text(output)
    if not bags:
        shutil.rmtree(out / 'bag', ignore_errors=True)
    try:
        metrics = json.loads((out / 'metrics.json').read_text())
    except (OSError, ValueError):
        metrics = {}
    status = metrics.get('status')
    if status in outcome.RUN_STATUSES and outcome.exit_code(status) == proc.returncode:
        return metrics
    raise RuntimeError(f'experiment exited with code {proc.returncode} and '
                       + (f'status {status}' if status else 'no status in metrics.json')
                       + f' (see {out / "logs" / "experiment.log"})')


def flatten_metrics(metrics: dict) -> dict:
    """metrics.json as one row: nested keys and list indices joined by dots."""
    def items(prefix, v):
        if isinstance(v, dict):
            for k, x in v.items():
                yield from items(f'{prefix}{k}.', x)
        elif isinstance(v, list):
            for i, x in enumerate(v):
                yield from items(f'{prefix}{i}.', x)
        else:
            yield prefix[:-1], v
    return dict(items('', metrics))


def _saturated(metrics: dict, scenario) -> bool:
    """Did any joint's applied effort reach its limit?"""
    from rrp3_ros.validation import robot_of
    peak = metrics.get('peak_effort')
    if peak is None:
        return False
    limit = robot_of(scenario.simulator).effort_limit     # the simulated robot's
    return any(p >= (1.0 - 1e-9) * lim for p, lim in zip(peak, limit))


def run_one(task: dict) -> dict:
    """One run of a sweep, on a worker: its row of results.csv (task: make_task's). Never raises
    for the run's own failures (they are its status and reason); writes
    runs/<run>/result.json last, which marks the run finished."""
    from .scenario import load_scenario
    t0 = time.monotonic()
    out = Path(task['out'])
    shutil.rmtree(out, ignore_errors=True)        # what an interrupted attempt left
    scenario_file = Path(task['scenario_file'])
    scenario_file.parent.mkdir(parents=True, exist_ok=True)
    scenario_file.write_text(task['scenario_text'])
    row = {'run': task['run'], 'status': 'ok', 'reason': '', 'saturated': False}
    metrics: dict = {}
    try:
        scenario = load_scenario(scenario_file)
        figures = task.get('figures', False)
        metrics = (_run_ros(scenario, out, task['bags'], task['timeout_s'], figures)
                   if task['ros'] else _run_fast(scenario, out, task['bags'], figures))
        # The run's outcome is its metrics' status (rrp3_sim.outcome), with the reason.
        row.update(status=metrics['status'], reason=metrics['reason'])
        row['saturated'] = _saturated(metrics, scenario)
    except Exception as e:  # noqa: BLE001 - a failed run is a row, with its reason
        row.update(status=outcome.FAILED, reason=f'{type(e).__name__}: {e}'.strip())
        (out / 'logs').mkdir(parents=True, exist_ok=True)
        (out / 'logs' / 'sweep_error.txt').write_text(traceback.format_exc())
    row['wall_s'] = round(time.monotonic() - t0, 3)
    row['metrics'] = flatten_metrics({k: v for k, v in metrics.items()
                                      if k not in ('status', 'reason')})
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / 'result.json.tmp'
    tmp.write_text(json.dumps(row))
    tmp.replace(out / 'result.json')
    return row


def make_task(sweep: Sweep, run: Run, out: Path, *, ros: bool = False, bags: bool = False,
              figures: bool = False, timeout_s: float = RUN_TIMEOUT_S) -> dict:
    """The task of one run of a sweep into out (what run_one takes): its
    scenario's text, where that is written (out/scenarios/), its outputs
    (out/runs/<run>/) and how it runs."""
    return {'run': run.run, 'scenario_text': sweep.scenario_text(run),
            'scenario_file': str(Path(out) / 'scenarios' / f'{run.run}.yaml'),
            'out': str(Path(out) / 'runs' / run.run), 'ros': ros, 'bags': bags,
            'figures': figures, 'timeout_s': timeout_s}


def run_batch(tasks: list[dict]) -> list[dict]:
    """Several runs in one Dask task, one after the other: their rows. Each
    run writes its own result.json, so a batch cut short (a lost worker,
    Ctrl-C) keeps the runs it finished, and Dask's retry of it on another
    worker does not run them again."""
    return [_finished_row(t['run'], t['out']) or run_one(t) for t in tasks]


def _finished_row(run: str, out) -> dict | None:
    """The row in run's result.json (in its directory out) if the run
    finished (ok or diverged)."""
    try:
        res = json.loads((Path(out) / 'result.json').read_text())
    except (OSError, ValueError):
        return None
    return res if res.get('run') == run and res.get('status') in FINISHED else None


def batch_size(todo: int, workers: int, ros: bool) -> int:
    """Runs per Dask task by default: 1 for --ros runs (seconds each), else
    as many as keep TASKS_PER_WORKER tasks per worker, 1..BATCH_MAX."""
    if ros:
        return 1
    return max(1, min(BATCH_MAX, todo // (TASKS_PER_WORKER * max(1, workers))))


# ------------------------------------------------------------------ results
def result_rows(sweep: Sweep, plan: list[Run], done: dict) -> tuple[list[str], list[dict]]:
    """(columns, rows) of results.csv: run, status, reason, saturated, the swept
    keys, wall_s, then every metric column seen, in the order first seen."""
    rows, metric_cols = [], {}
    for r in plan:
        res = done.get(r.run)
        if res is None:
            continue
        row = {'run': r.run, 'status': res['status'], 'reason': res['reason'],
               'saturated': res['saturated'], **{k: cell_value(v) for k, v in r.overrides.items()},
               'wall_s': res.get('wall_s')}
        for k, v in res.get('metrics', {}).items():
            metric_cols.setdefault(k, None)
            row[k] = cell_value(v)
        rows.append(row)
    cols = ['run', 'status', 'reason', 'saturated', *sweep.keys, 'wall_s',
            *(k for k in metric_cols if k not in sweep.keys)]
    return cols, rows


def write_results(out: Path, cols: list[str], rows: list[dict]) -> list[Path]:
    """results.csv, and results.parquet when pyarrow is importable."""
    tmp = out / 'results.csv.tmp'
    with open(tmp, 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction='ignore')
        w.writeheader()
        w.writerows(rows)
    tmp.replace(out / 'results.csv')
    written = [out / 'results.csv']
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return written
    columns = {}
    for c in cols:
        vals = [r.get(c) for r in rows]
        given = [v for v in vals if v is not None]
        if all(isinstance(v, bool) for v in given):
            columns[c] = pa.array(vals, type=pa.bool_())
        elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in given):
            columns[c] = pa.array([None if v is None else float(v) for v in vals], type=pa.float64())
        else:
            columns[c] = pa.array([None if v is None else str(v) for v in vals], type=pa.string())
    pq.write_table(pa.table(columns), out / 'results.parquet')
    written.append(out / 'results.parquet')
    return written


# ------------------------------------------------------------------ progress
class Progress:
    """count/total, rate and ETA on stderr: one line redrawn on a terminal,
    a line every few seconds otherwise (logs, CI)."""

    def __init__(self, total: int, skipped: int, stream=sys.stderr, every_s: float = 5.0) -> None:
        self.total, self.done, self.failed = total, skipped, 0
        self.skipped = skipped
        self.stream = stream
        self.tty = stream.isatty()
        self.every_s = every_s
        self.t0 = self._last = time.monotonic()

    def update(self, status: str) -> None:
        self.done += 1
        self.failed += status != 'ok'
        now = time.monotonic()
        if self.tty or now - self._last >= self.every_s or self.done == self.total:
            self._last = now
            self._draw(now)

    def _draw(self, now: float) -> None:
        new = self.done - self.skipped
        rate = new / max(now - self.t0, 1e-9)
        left = self.total - self.done
        eta = time.strftime('%H:%M:%S', time.gmtime(left / rate)) if rate > 0 else '--:--:--'
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        line = (f'[sweep] [{"#" * filled}{"." * (width - filled)}] {self.done}/{self.total} runs'
                f' ({self.failed} not ok)  {rate:.2f} runs/s  ETA {eta}')
        self.stream.write(('\r' + line) if self.tty else line + '\n')
        if self.tty and self.done == self.total:
            self.stream.write('\n')
        self.stream.flush()

    def close(self) -> None:
        if self.tty and self.done < self.total:
            self.stream.write('\n')
            self.stream.flush()


# ------------------------------------------------------------------ the sweep
def _plan_doc(sweep: Sweep, plan: list[Run], ros: bool) -> dict:
    return {'sweep': str(sweep.path), 'scenario': sweep.base.path.read_text(),
            'mode': 'ros' if ros else 'fast',
            'runs': {r.run: r.overrides for r in plan}}


def _finished(out: Path, plan: list[Run]) -> dict:
    """The finished runs' rows, by run."""
    rows = {r.run: _finished_row(r.run, out / 'runs' / r.run) for r in plan}
    return {run: row for run, row in rows.items() if row is not None}


def _client(workers: int | None, scheduler: str | None):
    from dask.distributed import Client, LocalCluster
    if scheduler:
        client = Client(scheduler, timeout='30s')
        if workers:
            _say(f'waiting for {workers} workers at {scheduler}')
            client.wait_for_workers(workers, timeout=120)
        return client, None
    n = workers or len(os.sched_getaffinity(0))
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=50)
    return Client(cluster), cluster


def require_dask() -> None:
    """SweepError naming the missing package and how to install it, when Dask
    or dask.distributed cannot be imported (checked before anything is written)."""
    for name in DASK_MODULES:
        try:
            __import__(name)
        except ImportError as e:
            raise SweepError(
                f'sweep needs {" and ".join(DASK_MODULES)} (dask.distributed runs the runs), '
                f'and {e.name or name} cannot be imported ({e}); install them with '
                f'`pip install {" ".join(DASK_MODULES)}` (the versions rrp3 is tested with: '
                'requirements/runtime.txt; docker/Dockerfile installs them)') from None


def run_sweep(sweep: Sweep, out: Path, *, ros: bool = False, bags: bool = False,
              workers: int | None = None, scheduler: str | None = None,
              overwrite: bool = False, timeout_s: float = RUN_TIMEOUT_S,
              progress_stream=sys.stderr, run_figures: bool = False,
              batch: int | None = None) -> list[dict]:
    """Run (or resume) a sweep into out; the rows of results.csv. ``batch``:
    runs per Dask task (None: batch_size's choice)."""
    if batch is not None and batch < 1:
        raise SweepError(f'batch must be >= 1 run per task, got {batch}')
    require_dask()                      # before anything is written
    out = Path(out).resolve()
    plan = sweep.runs()
    doc = _plan_doc(sweep, plan, ros)
    plan_path = out / 'plan.json'
    if plan_path.exists() and not overwrite:
        old = json.loads(plan_path.read_text())
        if {k: old.get(k) for k in ('scenario', 'mode', 'runs')} != \
                {k: doc[k] for k in ('scenario', 'mode', 'runs')}:
            raise SweepError(f'{out} holds another sweep ({old.get("sweep")}, {old.get("mode")} '
                             'mode); use another --out, or --overwrite to replace it')
    elif out.exists() and any(out.iterdir()) and not overwrite:
        raise SweepError(f'{out} exists, is not empty and holds no sweep; use another --out '
                         'or --overwrite')
    if overwrite and out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    plan_path.write_text(json.dumps(doc, indent=1))
    done = _finished(out, plan)
    todo = [r for r in plan if r.run not in done]
    _say(f'{sweep.path.name}: {len(plan)} runs of {sweep.base.name} '
         f'({len(done)} already finished, {len(todo)} to run) '
         f'in {"ROS" if ros else "fast"} mode -> {out}')
    progress = Progress(len(plan), len(done), progress_stream)
    try:
        if todo:
            _dispatch(sweep, out, todo, done, ros, bags, workers, scheduler, timeout_s, progress,
                      run_figures, batch)
    finally:
        progress.close()
        cols, rows = result_rows(sweep, plan, done)
        written = write_results(out, cols, rows)
        _say(f'{len(rows)} of {len(plan)} rows in ' + ', '.join(str(p) for p in written))
    from .analysis.sweep_figures import sweep_figures
    figs = sweep_figures(sweep, rows, out / 'figures')
    if figs:
        _say(f'figures: {", ".join(str(p) for p in figs)}')
    bad = [r for r in rows if r['status'] != 'ok']
    for r in bad[:10]:
        _say(f'run {r["run"]}: {r["status"]}: {r["reason"][:300]}')
    if len(bad) > 10:
        _say(f'... and {len(bad) - 10} more not ok (see results.csv)')
    return rows


def _dispatch(sweep, out, todo, done, ros, bags, workers, scheduler, timeout_s,
              progress, run_figures=False, batch=None) -> None:
    from dask.distributed import as_completed
    client, cluster = _client(workers, scheduler)
    try:
        n_workers = len(client.scheduler_info()['workers'])
        size = batch or batch_size(len(todo), n_workers, ros)
        _say(f'dask: {n_workers} workers at {client.scheduler.address}'
             + (f', {size} runs per task' if size > 1 else ''))
        tasks = [make_task(sweep, r, out, ros=ros, bags=bags, figures=run_figures,
                           timeout_s=timeout_s) for r in todo]
        batches = [tasks[i:i + size] for i in range(0, len(tasks), size)]
        futures = client.map(run_batch, batches,
                             key=[f'rrp3-runs-{out}-{b[0]["run"]}-{b[-1]["run"]}' for b in batches],
                             pure=False)
        by_key = {f.key: b for f, b in zip(futures, batches)}
        for fut in as_completed(futures):
            try:
                rows = fut.result()
            except Exception as e:  # noqa: BLE001 - a lost worker: these runs failed, retry later
                rows = [_lost(t, e) for t in by_key[fut.key]]
            for res in rows:
                done[res['run']] = res
                progress.update(res['status'])
            fut.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _lost(task: dict, error: Exception) -> dict:
    """The row of a run whose task did not come back: its result.json if the
    run finished before (a batch cut short), else failed with the reason."""
    return _finished_row(task['run'], task['out']) or {
        'run': task['run'], 'status': outcome.FAILED, 'saturated': False,
        'reason': f'{type(error).__name__}: {error}', 'metrics': {}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog='sweep', description=__doc__.split('\n\n')[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='\n\n'.join(__doc__.split('\n\n')[1:]) + '\n\nShipped sweeps: '
        'share/rrp3_sim/config/sweeps/ (sweep --list). The sweep file format: '
        'see the README, "Sweeps".')
    ap.add_argument('sweep', nargs='?', help='sweep YAML file, or the name of a shipped one')
    ap.add_argument('--out', type=Path, metavar='DIR',
                    help='output directory (default: runs/sweep_<name>)')
    ap.add_argument('--workers', type=int, metavar='N',
                    help='local worker processes (default: one per core); with --scheduler, '
                    'wait until N workers have joined')
    ap.add_argument('--scheduler', metavar='tcp://HOST:PORT',
                    help='an existing Dask scheduler instead of a local cluster')
    ap.add_argument('--ros', action='store_true',
                    help='each run as a full ROS experiment (processes, DDS) instead of fast mode')
    ap.add_argument('--bags', action='store_true', help="keep each run's bag")
    ap.add_argument('--run-figures', action='store_true',
                    help="each run's own figures and animation too (~3 s per run); "
                         "the sweep's are always made")
    ap.add_argument('--run-timeout', type=float, default=RUN_TIMEOUT_S, metavar='S',
                    help='with --ros: stop a run after S wall seconds; it fails '
                    '(default %(default)g)')
    ap.add_argument('--batch', type=int, metavar='N',
                    help='runs per Dask task (default: 1 with --ros; else enough for '
                    f'{TASKS_PER_WORKER} tasks per worker, at most {BATCH_MAX})')
    ap.add_argument('--overwrite', action='store_true', help='replace what DIR holds')
    ap.add_argument('--list', action='store_true', help='list the shipped sweeps and exit')
    args = ap.parse_args(argv)
    if args.list:
        for p in shipped_sweeps():
            print(p.stem, '\t', p)
        return 0
    if not args.sweep:
        ap.error('a sweep file is required (see --list)')
    if not args.run_timeout > 0:
        ap.error(f'--run-timeout must be > 0 s, got {args.run_timeout:g}')
    if args.workers is not None and args.workers < 1:
        ap.error(f'--workers must be >= 1, got {args.workers}')
    path = Path(args.sweep)
    if not path.exists():
        named = [p for p in shipped_sweeps() if p.stem == args.sweep]
        path = named[0] if named else path
    try:
        sweep = load_sweep(path)
        out = args.out or Path('runs') / f'sweep_{path.stem}'
        rows = run_sweep(sweep, out, ros=args.ros, bags=args.bags, workers=args.workers,
                         scheduler=args.scheduler, overwrite=args.overwrite,
                         timeout_s=args.run_timeout, run_figures=args.run_figures,
                         batch=args.batch)
    except SweepError as e:
        print(f'[sweep] error: {e}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('[sweep] interrupted: the finished runs are in results.csv; rerun the same '
              'command to resume', file=sys.stderr)
        return 130
    except OSError as e:
        print(f'[sweep] error: {e}', file=sys.stderr)
        return 2
    return 1 if any(r['status'] == outcome.FAILED for r in rows) else 0


def shipped_sweeps() -> list[Path]:
    """The sweep files this package ships."""
    from rrp3_description.resources import share_file
    return sorted(share_file('rrp3_sim', 'config', 'sweeps').glob('*.yaml'))


if __name__ == '__main__':
    sys.exit(main())
