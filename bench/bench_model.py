#!/usr/bin/env python3
"""Model library speed: rrp3_description vs Pinocchio vs roboticstoolbox-python.

    .venv/bin/python bench/bench_model.py [--quick] [--no-profile] [--per-call]

0. the public API's per-call inverse and forward dynamics against Pinocchio's
   Python pin.rnea / pin.aba, timed interleaved in this one process, for each
   arm of ARMS (the report's 3-joint arm; the 7-joint Panda), Pinocchio's model
   built by its own URDF parser from the same file; the ratios
   (``--per-call``: only this, no roboticstoolbox needed);

1. builds the peers from the project's data (the generated URDF; robot.params)
   and checks that they reproduce our numbers at random states;
2. us per call of fk, jacobian, mass_matrix, coriolis_matrix, gravity,
   inverse_dynamics (3 methods), forward_dynamics, and the ratio ours/theirs;
3. samples/s of our vectorised inverse dynamics over 100,000 states vs a
   Pinocchio per-call rnea loop over the same states (and rtb's rne on the
   (N, 3) arrays);
4. PASS/MISS against the targets; for a miss, where the time goes (cProfile
   and timed pieces of the call).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (Pin, RtbDH, RtbURDF, Verdicts, banner, count_ops, fmt,  # noqa: E402
                     model_caveats, profile, random_states, table, time_call, urdf_text)

REL_TOL = 1e-9
N_VEC = 100_000
#: The arms of the interleaved per-call table: (label, robot file for load_robot;
#: None = the packaged robot, whose URDF is the generated urdf/rrp3.urdf).
ARMS = [('report arm (3 joints)', None),
        ('Panda (7 joints)', 'package://rrp3_description/urdf/panda.urdf')]


def _urdf_file(path) -> Path:
    """The URDF file Pinocchio parses for an arm of ARMS."""
    from rrp3_description.paths import resolve_robot_path
    from rrp3_description.resources import share_file
    if path is None:
        return share_file('rrp3_description', 'urdf', 'rrp3.urdf')
    return Path(resolve_robot_path(path))


def interleaved(ours, theirs, rounds: int, min_time: float) -> tuple[float, float, float]:
    """(ours s/call, theirs s/call, median of the per-round ratios ours/theirs):
    each round times ours then theirs with the same number of calls, so that a
    change of the machine's load hits both alike."""
    t_o, t_t = timeit.Timer(ours), timeit.Timer(theirs)
    number = 1
    while t_o.timeit(number) + t_t.timeit(number) < min_time:
        number *= 2
    a, b = [], []
    for _ in range(rounds):
        a.append(t_o.timeit(number) / number)
        b.append(t_t.timeit(number) / number)
    return statistics.median(a), statistics.median(b), statistics.median(x / y for x, y in zip(a, b))


def per_call_vs_pinocchio(quick: bool) -> dict:
    """Section 0: robot.inverse_dynamics / forward_dynamics vs pin.rnea / pin.aba,
    one state as numpy (n,) arrays, interleaved; {(arm, 'id'|'fd'): ratio}."""
    import pinocchio as pin
    from rrp3_description import load_robot
    rounds, min_time = (7, 0.02) if quick else (21, 0.05)
    rows, out = [], {}
    for label, path in ARMS:
        robot = load_robot(path)
        urdf = _urdf_file(path)
        model = pin.buildModelFromUrdf(str(urdf))
        model.gravity.linear = np.asarray(robot.params.gravity, dtype=float)
        data = model.createData()
        assert model.nq == robot.n and model.nv == robot.n, (model.nq, robot.n)
        Q, QD, A = random_states(robot, 200, seed=13)
        d_id = max(np.abs(robot.inverse_dynamics(q, qd, a) - pin.rnea(model, data, q, qd, a)).max()
                   for q, qd, a in zip(Q, QD, A))
        d_fd = max(np.abs(robot.forward_dynamics(q, qd, a) - pin.aba(model, data, q, qd, a)).max()
                   for q, qd, a in zip(Q, QD, A))
        q, qd, a = Q[0], QD[0], A[0]
        robot.inverse_dynamics(q, qd, a), robot.forward_dynamics(q, qd, a)      # built, loaded
        rnea, aba = pin.rnea, pin.aba
        for what, ours, theirs, diff, peer in (
                ('inverse dynamics', lambda: robot.inverse_dynamics(q, qd, a),
                 lambda: rnea(model, data, q, qd, a), d_id, 'pin.rnea'),
                ('forward dynamics', lambda: robot.forward_dynamics(q, qd, a),
                 lambda: aba(model, data, q, qd, a), d_fd, 'pin.aba')):
            t_o, t_t, r = interleaved(ours, theirs, rounds, min_time)
            out[(label, what)] = r
            rows.append([label, what, fmt(t_o * 1e6), peer, fmt(t_t * 1e6), f'{r:.2f}', f'{diff:.1e}'])
        print(f'{label}: {robot!r}; pinocchio: pin.buildModelFromUrdf({urdf.name}), gravity from robot.params')
    print()
    table(['arm', 'call', 'ours us', 'peer', 'peer us', 'ours/peer', 'max |diff| (200 states)'], rows,
          title='Per-call public API vs Pinocchio from Python, interleaved in one process (one state, '
                f'numpy (n,) arrays; medians of {rounds} alternating rounds; ratio = median of the '
                'per-round ratios, <= 1: ours is not slower)')
    return out


def rel_err(ours: np.ndarray, theirs: np.ndarray) -> tuple[float, float]:
    """(max |diff|, max |diff| / max(|ours|_inf, 1e-12)) over states (leading axis)."""
    ours = np.asarray(ours, dtype=float)
    theirs = np.asarray(theirs, dtype=float)
    d = np.abs(ours - theirs).reshape(len(ours), -1)
    scale = np.maximum(np.abs(ours).reshape(len(ours), -1).max(axis=1), 1e-12)
    return float(d.max()), float((d.max(axis=1) / scale).max())


QUANTITIES = [   # name, our call, peer method, arguments
    ('fk', lambda r, q, qd, a: r.fk(q), 'fk', 'q'),
    ('jacobian', lambda r, q, qd, a: r.jacobian(q), 'jacobian', 'q'),
    ('mass_matrix', lambda r, q, qd, a: r.mass_matrix(q), 'mass_matrix', 'q'),
    ('coriolis_matrix', lambda r, q, qd, a: r.coriolis_matrix(q, qd), 'coriolis_matrix', 'q qd'),
    ('gravity', lambda r, q, qd, a: r.gravity(q), 'gravity', 'q'),
    ('inverse_dynamics newton_euler', lambda r, q, qd, a: r.inverse_dynamics(q, qd, a), 'inverse_dynamics', 'q qd qdd'),
    ('inverse_dynamics lagrange', lambda r, q, qd, a: r.inverse_dynamics(q, qd, a, method='lagrange'), 'inverse_dynamics', 'q qd qdd'),
    ('inverse_dynamics lagrange_derivatives',
     lambda r, q, qd, a: r.inverse_dynamics(q, qd, a, method='lagrange_derivatives'), 'inverse_dynamics', 'q qd qdd'),
    ('forward_dynamics', lambda r, q, qd, a: r.forward_dynamics(q, qd, a), 'forward_dynamics', 'q qd tau'),
]
PEER_CALL = {   # what each peer runs, for the table's legend
    'fk': ('forwardKinematics + updateFramePlacement(ee).homogeneous', 'fkine(q, end=ee).A', 'fkine(q).A'),
    'jacobian': ('computeJointJacobians + getFrameJacobian(ee, LOCAL_WORLD_ALIGNED)', 'jacob0(q, end=ee)', 'jacob0(q)'),
    'mass_matrix': ('crba', 'inertia', 'inertia'),
    'coriolis_matrix': ('computeCoriolisMatrix', 'coriolis', 'coriolis'),
    'gravity': ('computeGeneralizedGravity', 'gravload', 'gravload'),
    'inverse_dynamics': ('rnea', 'rne', 'rne'),
    'forward_dynamics': ('aba', 'accel', 'accel'),
}


def check_peers(robot, peers: dict, n_states: dict) -> list[str]:
    """Print the agreement table; return the names of disagreeing (peer, quantity)."""
    bad = []
    rows = []
    for qname, ours, meth, _ in QUANTITIES:
        row = [qname]
        for pname, peer in peers.items():
            Q, QD, A = random_states(robot, n_states[pname], seed=7)
            mine = np.array([ours(robot, q, qd, a) for q, qd, a in zip(Q, QD, A)])
            f = getattr(peer, meth)
            if meth == 'fk':
                theirs = np.array([f(q) for q in Q])
            elif meth in ('jacobian', 'mass_matrix', 'gravity'):
                theirs = np.array([f(q) for q in Q])
            elif meth == 'coriolis_matrix':
                theirs = np.array([f(q, qd) for q, qd in zip(Q, QD)])
            else:
                theirs = np.array([f(q, qd, a) for q, qd, a in zip(Q, QD, A)])
            ab, rel = rel_err(mine, theirs)
            flag = '' if rel <= REL_TOL else '  <-- DISAGREES'
            if flag:
                bad.append(f'{pname}: {qname}')
            row.append(f'{ab:.1e} / {rel:.1e}{flag}')
        rows.append(row)
    table(['quantity'] + [f'{p} (abs / rel)' for p in peers], rows,
          title='Agreement with the peers at random states (q uniform in the limits, qd, qdd, tau ~ N(0,1)); '
                'states: ' + ', '.join(f'{p} {n}' for p, n in n_states.items())
                + f'; tolerance {REL_TOL:g} relative')
    # our three inverse-dynamics methods against each other
    Q, QD, A = random_states(robot, 1000, seed=3)
    ne = robot.inverse_dynamics(Q, QD, A)
    for m in ('lagrange', 'lagrange_derivatives'):
        ab, rel = rel_err(ne, robot.inverse_dynamics(Q, QD, A, method=m))
        print(f'ours: {m} vs newton_euler over 1000 states: max |diff| {ab:.1e}, rel {rel:.1e}')
    # vectorised vs per call
    per = np.array([robot.inverse_dynamics(q, qd, a) for q, qd, a in zip(Q[:200], QD[:200], A[:200])])
    print(f'ours: vectorised vs per-call inverse_dynamics over 200 states: max |diff| '
          f'{np.abs(per - ne[:200]).max():.1e}')
    print()
    return bad


def per_call_table(robot, peers: dict, repeats: int, min_time: float) -> dict:
    rng = np.random.default_rng(11)
    q = rng.uniform(robot.lower, robot.upper)
    qd = rng.normal(size=robot.n)
    a = rng.normal(size=robot.n)
    res = {}
    rows = []
    for qname, ours, meth, args in QUANTITIES:
        t_ours = time_call(lambda: ours(robot, q, qd, a), repeats, min_time)
        row = [qname, fmt(t_ours * 1e6)]
        res[(qname, 'ours')] = t_ours
        for pname, peer in peers.items():
            f = getattr(peer, meth)
            if args == 'q':
                stmt = lambda f=f: f(q)
            elif args == 'q qd':
                stmt = lambda f=f: f(q, qd)
            else:
                stmt = lambda f=f: f(q, qd, a)
            # the three ID methods compute the same tau: compare each with the
            # peer's one ID call (timed once)
            key = (meth, pname)
            if key not in res:
                res[key] = time_call(stmt, repeats, min_time)
            t = res[key]
            row += [fmt(t * 1e6), f'{t_ours / t:.2f}']
        rows.append(row)
    hdr = ['call', 'ours us']
    for p in peers:
        hdr += [f'{p} us', 'ours/' + p]
    table(hdr, rows, title='Per-call time [us per call], one state, numpy (3,) arrays in '
          '(ratio > 1: ours is slower)')
    print('peer calls:')
    for k, (p, u, d) in PEER_CALL.items():
        print(f'  {k:17s} pin.{p}; rtb_urdf.{u}; rtb_dh.{d}')
    print('  (the lagrange rows compare with the same peer rnea/rne call as newton_euler)')
    print()
    return res


def vectorised(robot, pin_peer, rtb_peers: dict, quick: bool) -> dict:
    N = 20_000 if quick else N_VEC
    Q, QD, A = random_states(robot, N, seed=5)
    out = {}
    # ours, vectorised
    t0 = time.perf_counter()
    tau_ours = robot.inverse_dynamics(Q, QD, A)
    first = time.perf_counter() - t0
    reps = [first]
    for _ in range(4):
        t0 = time.perf_counter()
        robot.inverse_dynamics(Q, QD, A)
        reps.append(time.perf_counter() - t0)
    out['ours'] = statistics.median(reps) / N
    # pinocchio per-call loop
    pin, m, d = pin_peer.pin, pin_peer.model, pin_peer.data

    def pin_loop():
        rnea = pin.rnea
        res = np.empty((N, 3))
        for i in range(N):
            res[i] = rnea(m, d, Q[i], QD[i], A[i])
        return res
    tau_pin = pin_loop()
    out['pin'] = statistics.median(timeit.repeat(pin_loop, number=1, repeat=3)) / N
    rows = [['ours robot.inverse_dynamics((N,3) arrays)', N, fmt(out['ours'] * 1e6),
             f'{1 / out["ours"]:,.0f}', '1.00', '-'],
            ['pinocchio rnea per-call Python loop', N, fmt(out['pin'] * 1e6),
             f'{1 / out["pin"]:,.0f}', f'{out["pin"] / out["ours"]:.2f}',
             f'{np.abs(tau_pin - tau_ours).max():.1e}']]
    for name, peer in rtb_peers.items():
        n = N if name == 'rtb_dh' else (200 if quick else 1000)
        f = lambda n=n, peer=peer: peer.r.rne(Q[:n], QD[:n], A[:n])
        tau_r = np.asarray(f())
        t = statistics.median(timeit.repeat(f, number=1, repeat=3)) / n
        out[name] = t
        rows.append([f'{name} rne((n,3) arrays)', n, fmt(t * 1e6), f'{1 / t:,.0f}',
                     f'{t / out["ours"]:.2f}', f'{np.abs(tau_r - tau_ours[:n]).max():.1e}'])
    table(['inverse dynamics over many states', 'states', 'us/state', 'states/s',
           'their/ours time', 'max|tau - ours|'], rows,
          title=f'Vectorised inverse dynamics (newton_euler), N = {N:,} random states '
                '(rtb_urdf on a prefix: its rne loops in Python)')
    return out


def where_time_goes(robot, which: set, pin_rnea_us: float) -> None:
    """cProfile + timed pieces of a per-call ID / FD (for misses)."""
    try:
        from rrp3_description.batch import SCALAR, pack, split
        from rrp3_description.dynamics import mass_terms
        from rrp3_description.linalg import solve_spd
        from rrp3_description.newton_euler import rnea
    except ImportError as e:          # internals moved: the cProfile text still says it
        print(f'(timed pieces unavailable: {e})')
        rnea = None
    rng = np.random.default_rng(2)
    q = rng.uniform(robot.lower, robot.upper)
    qd = rng.normal(size=3)
    a = rng.normal(size=3)
    m = robot.model
    print('Where the time of one call goes (miss analysis)')
    print('-----------------------------------------------')
    if 'id' in which:
        print(profile(lambda: [robot.inverse_dynamics(q, qd, a) for _ in range(20000)],
                      top=10, title='cProfile of 20,000 inverse_dynamics(q, qd, qdd) calls '
                      '(tottime = own time; cProfile adds ~0.1 us per function call):'))
        print()
    if 'fd' in which:
        print(profile(lambda: [robot.forward_dynamics(q, qd, a) for _ in range(20000)],
                      top=12, title='cProfile of 20,000 forward_dynamics(q, qd, tau) calls:'))
        print()
    if rnea is None:
        return
    qs, qds, as_ = q.tolist(), qd.tolist(), a.tolist()
    z = [0.0] * robot.n
    B = mass_terms(m, qs, SCALAR)[0]
    bias = rnea(m, qs, qds, z, SCALAR, None)
    rhs = [as_[i] - bias[i] for i in range(3)]
    pieces = [
        ('split(): np.asarray + tolist, per argument', lambda: split(q, 3)),
        ('rnea kernel on Python floats (tau)', lambda: rnea(m, qs, qds, as_, SCALAR, None)),
        ('pack(): list -> (3,) ndarray', lambda: pack(bias, (3,), None)),
        ('mass_terms(): B(q) on Python floats', lambda: mass_terms(m, qs, SCALAR)[0]),
        ('solve_spd(): 3x3 Cholesky in Python', lambda: solve_spd(B, rhs)),
        ('np.array(list of 3)', lambda: np.array(rhs)),
        ('reference: one Python float multiply-add (x*y+z)', None),
    ]
    rows = []
    x, y, zz = 1.2345, 2.3456, 3.4567
    measured = {}
    for name, f in pieces:
        if f is None:
            t = min(timeit.repeat('x*y+z', globals={'x': x, 'y': y, 'z': zz}, number=200000, repeat=5)) / 200000
        else:
            t = time_call(f, 5, 0.03)
        measured[name] = t
        rows.append([name, fmt(t * 1e6, 3)])
    t_id = time_call(lambda: robot.inverse_dynamics(q, qd, a), 5, 0.03)
    t_fd = time_call(lambda: robot.forward_dynamics(q, qd, a), 5, 0.03)
    rows.append(['= inverse_dynamics(q, qd, qdd) total', fmt(t_id * 1e6)])
    rows.append(['= forward_dynamics(q, qd, tau) total', fmt(t_fd * 1e6)])
    table(['piece', 'us'], rows, title='Timed pieces of the per-call path (pure Python kernels, SCALAR backend)')
    # how much arithmetic the kernel does: executed float operations
    n_ops = count_ops(lambda: rnea(m, qs, qds, as_, SCALAR, None), rnea.__code__)
    t_k = measured['rnea kernel on Python floats (tau)']
    consts = [x for c in m.ne for x in (*c.rot, *c.r, *c.com, *c.inertia)]
    trivial = sum(1 for x in consts if x in (0.0, 1.0, -1.0))
    print(f'one scalar rnea call executes {n_ops} binary float operations (plus tuple packing, '
          f'attribute loads, cos/sin): {t_k * 1e9 / n_ops:.0f} ns per operation all told. The whole '
          f'pin.rnea Python call ({pin_rnea_us:.2f} us) costs as much as ~{pin_rnea_us * 1e3 / (t_k * 1e9 / n_ops):.0f} '
          f'of them. {trivial} of the {len(consts)} model constants the kernel multiplies by '
          '(link rotations, offsets, CoMs, inertias) are exactly 0 or +-1.')
    print()
    if 'vec' in which:
        import rrp3_description.robot as rmod
        N = 65536
        Q, QD, A = random_states(robot, N, seed=9)
        rows = []
        chunk0 = rmod.CHUNK
        try:
            for c in (1024, 4096, chunk0, 32768, N):
                rmod.CHUNK = c       # experiment only, in this process; restored below
                t = time_call(lambda: robot.inverse_dynamics(Q, QD, A), 3, 0.1)
                rows.append([f'{c}' + (' (shipped)' if c == chunk0 else ''), fmt(t / N * 1e9)])
        finally:
            rmod.CHUNK = chunk0
        c = chunk0
        x, y = np.random.default_rng(0).normal(size=(2, c))
        t_op = time_call(lambda: x * y, 5, 0.03)
        n_vec = count_ops(lambda: robot.inverse_dynamics(Q[:c], QD[:c], A[:c]), rnea.__code__)
        table(['CHUNK (states per block)', 'ns per state'], rows,
              title=f'Vectorised inverse dynamics at N = {N:,} vs block size (an experiment: '
                    'rrp3_description.robot.CHUNK patched in this process only)')
        t_block = time_call(lambda: robot.inverse_dynamics(Q[:c], QD[:c], A[:c]), 5, 0.05)
        print(f'one block of {c} states runs {n_vec} numpy binary operations in rnea; one numpy '
              f'multiply of two ({c},) arrays takes {t_op * 1e6:.1f} us ({t_op / c * 1e9:.2f} ns per '
              f'element), so {n_vec} of them cost ~{n_vec * t_op / c * 1e9:.0f} ns per state of the '
              f'measured {t_block / c * 1e9:.0f} ns per state (the rest: cos/sin, temporaries, '
              'split/pack copies). Each operation streams its (N,) operands through memory once: '
              'the kernel is bound by the number of numpy passes, not by arithmetic.')
        print()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--quick', action='store_true', help='fewer repeats and states (a smoke run)')
    ap.add_argument('--no-profile', action='store_true', help='skip the miss analysis')
    ap.add_argument('--per-call', action='store_true',
                    help='only section 0: per-call ID/FD vs pin.rnea/aba, interleaved, 3 and 7 joints')
    args = ap.parse_args()
    t_start = time.perf_counter()
    banner('bench_model: rrp3_description vs Pinocchio vs roboticstoolbox-python')
    pc = per_call_vs_pinocchio(args.quick)
    v0 = Verdicts()
    for (label, what), r in pc.items():
        v0.check(f'{label}: per-call {what} vs Pinocchio (ours/pin, interleaved)', r, 1.0, 'x',
                 higher_is_better=False)
    v0.print('targets (per call vs Pinocchio, interleaved)')
    if args.per_call:
        print(f'bench_model wall time: {time.perf_counter() - t_start:.1f} s')
        return 0
    from rrp3_description import load_robot
    robot = load_robot()
    print(f'robot: {robot!r}')
    text, src = urdf_text(robot)
    pin_peer = Pin(robot, text)
    rtb_u = RtbURDF(robot, text)
    rtb_d = RtbDH(robot)
    print(f'pinocchio {pin_peer.version}: pin.buildModelFromXML(<{src}>), model.gravity.linear = '
          f'robot.params.gravity = {np.asarray(robot.params.gravity).tolist()}, frame {robot.params.ee_frame!r}')
    print(f'roboticstoolbox {rtb_u.version}: rtb_urdf = Robot.URDF(same URDF), gravity from robot.params'
          + ('; coriolis() with nofriction() bypassed (rtb 1.5.0 bug with fixed-joint URDFs, '
             'friction is zero)' if rtb_u.bypassed_nofriction else ''))
    print('                        rtb_dh = DHRobot(RevoluteDH/PrismaticDH from robot.params, '
          'base = A(base_dh), tool = A(ee_dh))')
    for c in model_caveats(robot):
        print(f'CAVEAT: {c}')
    print()

    peers = {'pin': pin_peer, 'rtb_urdf': rtb_u, 'rtb_dh': rtb_d}
    bad = check_peers(robot, peers, {'pin': 1000, 'rtb_urdf': 10 if args.quick else 30, 'rtb_dh': 200})
    if bad:
        print('DISAGREEMENT beyond 1e-9 relative: ' + '; '.join(bad))
        print('  check: gravity vector (URDF carries none; we set it from robot.params), the ee frame, '
              'motor/friction terms (not in the URDF), and the DH -> URDF frame conversion')
        print()
    else:
        print('all peers reproduce our fk, jacobian, B, C, g, inverse and forward dynamics '
              f'to {REL_TOL:g} relative')
        print()

    repeats, min_time = (3, 0.01) if args.quick else (5, 0.04)
    res = per_call_table(robot, peers, repeats, min_time)
    vec = vectorised(robot, pin_peer, {'rtb_urdf': rtb_u, 'rtb_dh': rtb_d}, args.quick)

    v = Verdicts()
    t_id = res[('inverse_dynamics newton_euler', 'ours')]
    t_fd = res[('forward_dynamics', 'ours')]
    v.check('per-call inverse dynamics vs Pinocchio rnea (ours/pin)',
            t_id / res[('inverse_dynamics', 'pin')], 3.0, 'x', higher_is_better=False)
    v.check('per-call forward dynamics vs Pinocchio aba (ours/pin)',
            t_fd / res[('forward_dynamics', 'pin')], 3.0, 'x', higher_is_better=False)
    for p in ('rtb_urdf', 'rtb_dh'):
        v.check(f'speed-up over {p} rne (theirs/ours)', res[('inverse_dynamics', p)] / t_id, 5.0, 'x',
                higher_is_better=True)
        v.check(f'speed-up over {p} accel (theirs/ours)', res[('forward_dynamics', p)] / t_fd, 5.0, 'x',
                higher_is_better=True)
    v.check('vectorised ID per state vs Pinocchio per-call loop (pin/ours)',
            vec['pin'] / vec['ours'], 10.0, 'x', higher_is_better=True)
    v.print('targets (bench_model)')

    if not args.no_profile:
        which = set()
        misses = ' '.join(v.misses())
        if 'inverse dynamics' in misses or 'rne' in misses:
            which.add('id')
        if 'forward dynamics' in misses or 'accel' in misses:
            which.add('fd')
        if 'Pinocchio per-call loop' in misses:
            which.add('vec')
        if which:
            where_time_goes(robot, which, res[('inverse_dynamics', 'pin')] * 1e6)
    print(f'bench_model wall time: {time.perf_counter() - t_start:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
