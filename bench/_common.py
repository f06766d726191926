"""What the benchmark scripts share: timing, tables, verdicts, the peer models.

Not a test module: the benchmarks are scripts (see README.md). Everything the
peers know about the arm comes from the project's data: the generated URDF
(rrp3_description's urdf/rrp3.urdf, checked against generate_urdf(params)) or
robot.params; no number of the robot is written here.
"""
from __future__ import annotations

import cProfile
import io
import os
import platform
import pstats
import statistics
import sys
import time
import timeit
import warnings
from pathlib import Path
from typing import Callable, Optional

import numpy as np

BENCH_DIR = Path(__file__).resolve().parent


# ------------------------------------------------------------------ printing
def banner(title: str) -> None:
    print('=' * 78)
    print(title)
    print('=' * 78)
    import numpy
    cpus = os.cpu_count()
    try:
        cpus = f'{len(os.sched_getaffinity(0))} usable of {os.cpu_count()}'
    except AttributeError:
        pass
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    print(f'python {platform.python_version()}, numpy {numpy.__version__}, {cpu}, cores: {cpus}')
    obc = os.environ.get('OPENBLAS_CORETYPE')
    print(f'OPENBLAS_CORETYPE = {obc!r} (may be set on this machine to pin the OpenBLAS '
          'kernel; the benchmarks leave it as found)')
    try:
        load = ', '.join(f'{x:.2f}' for x in os.getloadavg())
    except OSError:
        load = '?'
    print(f'started {time.strftime("%Y-%m-%d %H:%M:%S")}, load average {load} (other jobs on '
          'the 2 cores slow every column alike); times are medians of repeats; ratios compare '
          'numbers measured in this same run')
    print()


def table(headers: list[str], rows: list[list], title: Optional[str] = None) -> None:
    """A plain-text table; numbers are formatted by the caller."""
    cells = [[str(c) for c in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h)
              for i, h in enumerate(headers)]
    if title:
        print(title)
    line = '  '.join(h.ljust(w) if i == 0 else h.rjust(w) for i, (h, w) in enumerate(zip(headers, widths)))
    print(line)
    print('-' * len(line))
    for r in cells:
        print('  '.join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))))
    print()


def fmt(x: Optional[float], digits: int = 3) -> str:
    """A number with `digits` significant digits, or '-'."""
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return '-'
    if x == 0:
        return '0'
    mag = abs(x)
    if mag >= 10 ** digits:
        return f'{x:,.0f}'
    return f'{x:.{digits}g}' if mag < 1e-3 else f'{x:,.{max(0, digits - 1 - int(np.floor(np.log10(mag))))}f}'


def ratio(a: Optional[float], b: Optional[float]) -> str:
    if a is None or b is None or b == 0:
        return '-'
    return f'{a / b:.2f}x'


class Verdicts:
    """Collects PASS/MISS lines of one script; printed together at its end."""

    def __init__(self) -> None:
        self.items: list[tuple[str, bool, str]] = []

    def check(self, name: str, value: Optional[float], target: float, unit: str,
              higher_is_better: bool) -> bool:
        if value is None or not np.isfinite(value):
            self.items.append((name, False, f'not measured (target {target:g} {unit})'))
            return False
        ok = value >= target if higher_is_better else value <= target
        if higher_is_better:
            margin = value / target
        else:
            margin = target / value if value > 0 else float('inf')
        rel = (f'{margin:.2f}x the target' if ok else f'short by {1 / margin:.2f}x') \
            if np.isfinite(margin) else ''
        op = '>=' if higher_is_better else '<='
        self.items.append((name, ok, f'{fmt(value)} {unit} (target {op} {target:g} {unit}; {rel})'))
        return ok

    def zero(self, name: str, n: int, unit: str) -> bool:
        """A count that must be 0."""
        self.items.append((name, n == 0, f'{n} {unit} (target 0)'))
        return n == 0

    def misses(self) -> list[str]:
        return [n for n, ok, _ in self.items if not ok]

    def print(self, title: str = 'targets') -> None:
        print(title)
        print('-' * len(title))
        for name, ok, text in self.items:
            print(f'  {"PASS" if ok else "MISS"}  {name}: {text}')
        print()


# -------------------------------------------------------------------- timing
def time_call(stmt: Callable[[], object], repeats: int = 5, min_time: float = 0.04,
              max_number: int = 1_000_000) -> float:
    """Seconds per call: the median over `repeats` of timeit runs of ~min_time each."""
    t = timeit.Timer(stmt)
    number = 1
    while True:                       # calibrate like timeit.autorange, to min_time
        dt = t.timeit(number)
        if dt >= min_time or number >= max_number:
            break
        number = min(max_number, max(number * 2, int(number * min_time / max(dt, 1e-9) * 1.1)))
    runs = [t.timeit(number) / number for _ in range(repeats)]
    return statistics.median(runs)


def profile(fn: Callable[[], object], top: int = 14, sort: str = 'tottime',
            title: str = '') -> str:
    """cProfile fn() once; the top entries by own time, as text."""
    pr = cProfile.Profile()
    pr.enable()
    fn()
    pr.disable()
    s = io.StringIO()
    st = pstats.Stats(pr, stream=s)
    st.strip_dirs().sort_stats(sort).print_stats(top)
    text = s.getvalue()
    # drop the pstats preamble up to the column header
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if 'ncalls' in line:
            lines = lines[i:]
            break
    out = '\n'.join(l for l in lines if l.strip())
    if title:
        out = f'{title}\n{out}'
    return out


def count_ops(fn: Callable[[], object], code, opnames=('BINARY_OP',)) -> int:
    """How many instructions named in opnames run inside `code` during fn()."""
    import dis
    wanted = {i.offset for i in dis.get_instructions(code) if i.opname in opnames}
    n = 0

    def tracer(frame, event, arg):
        if frame.f_code is not code:
            return None
        frame.f_trace_opcodes = True
        frame.f_trace_lines = False

        def local(frame, event, arg):
            nonlocal n
            if event == 'opcode' and frame.f_lasti in wanted:
                n += 1
            return local
        return local
    old = sys.gettrace()
    sys.settrace(tracer)
    try:
        fn()
    finally:
        sys.settrace(old)
    return n


def stats_by_function(fn: Callable[[], object]) -> dict:
    """cProfile fn() once; {function name: (ncalls, tottime s, cumtime s)}."""
    pr = cProfile.Profile()
    pr.enable()
    fn()
    pr.disable()
    st = pstats.Stats(pr)
    out = {}
    for (file, line, name), (cc, nc, tt, ct, _) in st.stats.items():
        key = f'{Path(file).name}:{name}'
        a = out.get(key, (0, 0.0, 0.0))
        out[key] = (a[0] + nc, a[1] + tt, a[2] + ct)
    return out


# --------------------------------------------------------------------- peers
def urdf_text(robot) -> tuple[str, str]:
    """(URDF text, where it came from): the packaged urdf/rrp3.urdf when it equals
    generate_urdf(robot.params), else the generated text (and a warning)."""
    from rrp3_description.resources import share_file
    from rrp3_description.urdf import generate_urdf
    generated = generate_urdf(robot.params)
    try:
        path = share_file('rrp3_description', 'urdf', 'rrp3.urdf')
        text = path.read_text()
    except FileNotFoundError:
        return generated, 'generate_urdf(robot.params) (no packaged urdf found)'
    if text.strip() != generated.strip():
        print(f'WARNING: {path} differs from generate_urdf(robot.params) (stale?); '
              'the peers use the generated text')
        return generated, 'generate_urdf(robot.params)'
    return text, str(path)


def model_caveats(robot) -> list[str]:
    """Terms of our model a URDF cannot carry (then the peers must disagree)."""
    out = []
    for j in robot.params.joints:
        m = j.motor
        if m.gear_ratio or m.rotor_inertia or m.rotor_mass:
            out.append(f'{j.name}: motor terms (k_r, I_m, m_m) are not in the URDF/peer models')
        if j.friction.viscous or j.friction.coulomb:
            out.append(f'{j.name}: friction enters our inverse dynamics, not pin.rnea')
    return out


class Pin:
    """Pinocchio model from the URDF text; gravity from robot.params."""

    def __init__(self, robot, urdf: str) -> None:
        import pinocchio as pin
        self.pin = pin
        self.model = pin.buildModelFromXML(urdf)
        self.model.gravity.linear = np.asarray(robot.params.gravity, dtype=float)
        self.data = self.model.createData()
        self.fid = self.model.getFrameId(robot.params.ee_frame)
        assert self.model.nq == robot.n and self.model.nv == robot.n
        names = [self.model.names[i] for i in range(1, self.model.njoints)]
        assert names == list(robot.joint_names), names
        self.version = pin.__version__

    # one call each, returning the same quantity as ours
    def fk(self, q):
        pin, m, d = self.pin, self.model, self.data
        pin.forwardKinematics(m, d, q)
        return pin.updateFramePlacement(m, d, self.fid).homogeneous

    def jacobian(self, q):
        pin, m, d = self.pin, self.model, self.data
        pin.computeJointJacobians(m, d, q)
        return pin.getFrameJacobian(m, d, self.fid, pin.LOCAL_WORLD_ALIGNED)

    def mass_matrix(self, q):
        return self.pin.crba(self.model, self.data, q)

    def coriolis_matrix(self, q, qd):
        return self.pin.computeCoriolisMatrix(self.model, self.data, q, qd)

    def gravity(self, q):
        return self.pin.computeGeneralizedGravity(self.model, self.data, q)

    def inverse_dynamics(self, q, qd, qdd):
        return self.pin.rnea(self.model, self.data, q, qd, qdd)

    def forward_dynamics(self, q, qd, tau):
        return self.pin.aba(self.model, self.data, q, qd, tau)


def _quiet_rtb():
    warnings.filterwarnings('ignore', module='roboticstoolbox')
    warnings.filterwarnings('ignore', category=DeprecationWarning)
    import roboticstoolbox as rtb
    return rtb


class RtbURDF:
    """roboticstoolbox Robot (ETS) from the same URDF text; gravity from robot.params.

    coriolis(): rtb 1.5.0's Robot.coriolis() calls nofriction(), whose copies
    of the links keep their parents in the original robot, so rne() on the copy
    fails for a URDF with fixed joints ('Link(base_link) is not in list'). With
    zero friction the copy changes nothing: we bypass it on this instance.
    """

    label = 'rtb (URDF, Python rne)'

    def __init__(self, robot, urdf: str) -> None:
        import tempfile
        rtb = _quiet_rtb()
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / 'rrp3.urdf'
            p.write_text(urdf)
            with warnings.catch_warnings():
                warnings.simplefilter('ignore')      # Robot.URDF() is deprecated in 1.5
                self.r = rtb.Robot.URDF(str(p))
        self.r.gravity = np.asarray(robot.params.gravity, dtype=float)
        self.end = robot.params.ee_frame
        self.bypassed_nofriction = False
        if not any(j.friction.viscous or j.friction.coulomb for j in robot.params.joints):
            self.r.nofriction = lambda *a, **k: self.r
            self.bypassed_nofriction = True
        self.version = rtb.__version__

    def fk(self, q):
        return self.r.fkine(q, end=self.end).A

    def jacobian(self, q):
        return self.r.jacob0(q, end=self.end)

    def mass_matrix(self, q):
        return self.r.inertia(q)

    def coriolis_matrix(self, q, qd):
        return self.r.coriolis(q, qd)

    def gravity(self, q):
        return self.r.gravload(q)

    def inverse_dynamics(self, q, qd, qdd):
        return self.r.rne(q, qd, qdd)

    def forward_dynamics(self, q, qd, tau):
        return self.r.accel(q, qd, tau)


class RtbDH:
    """roboticstoolbox DHRobot built from robot.params (C frne for rne).

    Rows: RevoluteDH(d, a, alpha, offset=theta) / PrismaticDH(theta, a, alpha,
    offset=d); base = A(base_dh), tool = A(ee_dh); m, r, I from the links;
    Jm, G, B, Tc from the motor/friction blocks.
    """

    label = 'rtb (DHRobot, C frne)'

    def __init__(self, robot) -> None:
        rtb = _quiet_rtb()
        from spatialmath import SE3
        P = robot.params

        def A(row):
            return SE3.Rz(row.theta) * SE3.Tz(row.d) * SE3.Tx(row.a) * SE3.Rx(row.alpha)
        links = []
        for j in P.joints:
            kw = dict(a=j.dh.a, alpha=j.dh.alpha, m=j.link.mass, r=list(j.link.com),
                      I=j.link.inertia.matrix, Jm=j.motor.rotor_inertia, G=j.motor.gear_ratio,
                      B=j.friction.viscous, Tc=[j.friction.coulomb, -j.friction.coulomb],
                      qlim=[j.limits.lower, j.limits.upper])
            if j.type == 'revolute':
                links.append(rtb.RevoluteDH(d=j.dh.d, offset=j.dh.theta, **kw))
            else:
                links.append(rtb.PrismaticDH(theta=j.dh.theta, offset=j.dh.d, **kw))
        self.r = rtb.DHRobot(links, name=P.name, base=A(P.base_dh), tool=A(P.ee_dh),
                             gravity=np.asarray(P.gravity, dtype=float))
        self.version = rtb.__version__

    def fk(self, q):
        return self.r.fkine(q).A

    def jacobian(self, q):
        return self.r.jacob0(q)

    def mass_matrix(self, q):
        return self.r.inertia(q)

    def coriolis_matrix(self, q, qd):
        return self.r.coriolis(q, qd)

    def gravity(self, q):
        return self.r.gravload(q)

    def inverse_dynamics(self, q, qd, qdd):
        return self.r.rne(q, qd, qdd)

    def forward_dynamics(self, q, qd, tau):
        return self.r.accel(q, qd, tau)


def random_states(robot, n: int, seed: int = 1):
    """n random states: q uniform inside the limits, qd and qdd ~ N(0, 1)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.lower, robot.upper, size=(n, robot.n))
    qd = rng.normal(size=(n, robot.n))
    qdd = rng.normal(size=(n, robot.n))
    return q, qd, qdd


def venv_python() -> str:
    return sys.executable
