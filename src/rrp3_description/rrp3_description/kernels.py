"""What the Robot computes, one component kernel per quantity (the registry :data:`KERNELS`).

Each kernel body is ``body(m, be, *groups) -> list`` of the Model, a
:class:`~.batch.Backend` and input groups (lists of components: q, qd,
qdd or tau, and, for those that take one, the wrench f of 3 forces or a
6-wrench [force; moment]); it returns the output components flat, row-major.
Components are floats (one state), (N,) arrays (N states) or traced symbols:
so the bodies are the reference implementation and, traced by
:mod:`.tracer` (:func:`trace_kernel`), the source of the specialised
straight-line kernels that the :class:`~.robot.Robot` runs
(:func:`.ckernels.specialised`).

A wrench f is what the environment exerts ON the end-effector, base frame:
forces (N) at the end-effector point, moments (N m) about it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

from .batch import SCALAR, VECTOR, Backend
from .chain import frames_flat, jacobian_columns, jacobian_dot_columns
from .dynamics import bdot, christoffel_matrix, kinetic_gradient, mass_terms
from .linalg import solve_spd_ldl
from .model import Model
from .newton_euler import mass_matrix_ne, rnea
from .regressor import regressor_components
from .tracer import Traced, trace

__all__ = ["Kernel", "KERNELS", "trace_kernel", "reference", "tip_wrench", "jt_wrench"]

Comps = Sequence[Any]


# ------------------------------------------------------------------ helpers
def _flat(rows: Sequence[Sequence[Any]]) -> list:
    return [v for row in rows for v in row]


def _jacobian_flat(n: int, P: list, A: list) -> list:
    """Columns P (linear) and A (angular, None = 0) as a 6 x n row-major list."""
    flat = []
    for i in range(3):
        flat.extend(P[j][i] for j in range(n))
    for i in range(3):
        flat.extend(0.0 if A[j] is None else A[j][i] for j in range(n))
    return flat


def _force_moment(f: Comps) -> tuple:
    return (f[0], f[1], f[2]) + ((f[3], f[4], f[5]) if len(f) == 6 else (0.0, 0.0, 0.0))


def tip_wrench(m: Model, Tn: Sequence[Any], f: Comps) -> list:
    """-f expressed in frame n, moment about the origin of frame n (NE's f_{n+1}, mu_{n+1}).

    ``Tn``: the flat pose of frame n in base_link (:func:`~.chain.frames_flat`).
    """
    Fx, Fy, Fz, Mx, My, Mz = _force_moment(f)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = Tn[:9]
    fx, fy, fz = -(r00 * Fx + r10 * Fy + r20 * Fz), -(r01 * Fx + r11 * Fy + r21 * Fz), -(r02 * Fx + r12 * Fy + r22 * Fz)
    mx, my, mz = -(r00 * Mx + r10 * My + r20 * Mz), -(r01 * Mx + r11 * My + r21 * Mz), -(r02 * Mx + r12 * My + r22 * Mz)
    tx, ty, tz = m.ee[9:12]                  # frame n -> ee origin, in frame n
    return [fx, fy, fz, mx + ty * fz - tz * fy, my + tz * fx - tx * fz, mz + tx * fy - ty * fx]


def jt_wrench(m: Model, F: list, f: Comps) -> list:
    """J^T f: the linear Jacobian for 3 forces, the full geometric one for a 6-wrench."""
    Fx, Fy, Fz, Mx, My, Mz = _force_moment(f)
    P, A = jacobian_columns(m, F, F[-1][9:12])
    out = []
    for j in range(m.n):
        v = P[j][0] * Fx + P[j][1] * Fy + P[j][2] * Fz
        if A[j] is not None:
            v = v + A[j][0] * Mx + A[j][1] * My + A[j][2] * Mz
        out.append(v)
    return out


def _friction(m: Model, be: Backend, qd: Comps, tau: list) -> list:
    for i in range(m.n):
        if m.viscous[i] or m.coulomb[i]:
            tau[i] = tau[i] + m.viscous[i] * qd[i] + m.coulomb[i] * be.sign(qd[i])
    return tau


# ------------------------------------------------------------- kinematics
def fk(m: Model, be: Backend, q: Comps) -> list:
    """T_be(q) as 16 components of the 4x4 homogeneous matrix."""
    T = frames_flat(m, q, be)[-1]
    return [T[0], T[1], T[2], T[9], T[3], T[4], T[5], T[10], T[6], T[7], T[8], T[11], 0.0, 0.0, 0.0, 1.0]


def ee_position(m: Model, be: Backend, q: Comps) -> list:
    return list(frames_flat(m, q, be)[-1][9:12])


def jacobian(m: Model, be: Backend, q: Comps) -> list:
    """Geometric Jacobian at the end-effector point, 6 x n [linear; angular]."""
    F = frames_flat(m, q, be)
    P, A = jacobian_columns(m, F, F[-1][9:12])
    return _jacobian_flat(m.n, P, A)


def jacobian_dot(m: Model, be: Backend, q: Comps, qd: Comps) -> list:
    F = frames_flat(m, q, be)
    P, A = jacobian_columns(m, F, F[-1][9:12])
    Pd, Ad = jacobian_dot_columns(m, P, A, qd)
    return _jacobian_flat(m.n, Pd, Ad)


def ee_velocity(m: Model, be: Backend, q: Comps, qd: Comps) -> list:
    """End-effector position p and linear velocity J_P(q) qd: 6 components."""
    F = frames_flat(m, q, be)
    point = F[-1][9:12]
    P, _ = jacobian_columns(m, F, point)
    return list(point) + [_dot([P[j][i] for j in range(m.n)], qd) for i in range(3)]


def task_kinematics(m: Model, be: Backend, q: Comps, qd: Comps) -> list:
    """What a position-space control law needs, in one pass over the chain:
    p (3), the 3 x n position Jacobian J_P (row-major) and Jdot_P(q, qd) qd (3)."""
    F = frames_flat(m, q, be)
    point = F[-1][9:12]
    P, A = jacobian_columns(m, F, point)
    Pd, _ = jacobian_dot_columns(m, P, A, qd)
    out = list(point)
    for i in range(3):
        out.extend(P[j][i] for j in range(m.n))
    return out + [_dot([Pd[j][i] for j in range(m.n)], qd) for i in range(3)]


def _dot(a: Sequence[Any], b: Comps) -> Any:
    v = a[0] * b[0]
    for x, y in zip(a[1:], b[1:]):
        v = v + x * y
    return v


# --------------------------------------------------------------- dynamics
def mass_matrix(m: Model, be: Backend, q: Comps) -> list:
    """B(q) by unit accelerations of NE (the same B as eq. 7.32, fewer operations)."""
    return _flat(mass_matrix_ne(m, q, be))


def mass_matrix_derivative(m: Model, be: Backend, q: Comps) -> list:
    return [v for Dk in mass_terms(m, q, be, derivative=True)[1] for row in Dk for v in row]


def coriolis_matrix(m: Model, be: Backend, q: Comps, qd: Comps) -> list:
    return _flat(christoffel_matrix(mass_terms(m, q, be, derivative=True)[1], qd))


def gravity(m: Model, be: Backend, q: Comps) -> list:
    """g(q) = -sum m g0^T J_P (eq. 7.39): structural zeros (an axis along gravity) come out exactly 0."""
    return list(mass_terms(m, q, be, gravity=True, inertia=False)[2])


def _kinetic(m: Model, be: Backend, q: Comps, qd: Comps) -> Any:
    """K = 1/2 qd^T (B qd), B qd being one NE pass with qd = 0 and qdd = qd, no gravity or friction."""
    Bqd = rnea(m, q, [0.0] * m.n, qd, be, gravity=False, friction=False)
    k = 0.0
    for i in range(m.n):
        k = k + qd[i] * Bqd[i]
    return 0.5 * k


def kinetic_energy(m: Model, be: Backend, q: Comps, qd: Comps) -> list:
    return [_kinetic(m, be, q, qd)]


def potential_energy(m: Model, be: Backend, q: Comps) -> list:
    return [mass_terms(m, q, be, gravity=True, inertia=False)[3]]


def total_energy(m: Model, be: Backend, q: Comps, qd: Comps) -> list:
    return [_kinetic(m, be, q, qd) + mass_terms(m, q, be, gravity=True, inertia=False)[3]]


def id_newton_euler(m: Model, be: Backend, q: Comps, qd: Comps, qdd: Comps, f: Comps | None = None) -> list:
    """Recursive NE; the end-effector's reaction -f starts the backward recursion."""
    tip = None if f is None else tip_wrench(m, frames_flat(m, q, be)[m.n], f)
    return rnea(m, q, qd, qdd, be, tip)


def _lagrange(m: Model, be: Backend, q: Comps, qd: Comps, qdd: Comps, f: Comps | None, christoffel: bool) -> list:
    n = m.n
    B, dB, g, _ = mass_terms(m, q, be, derivative=True, gravity=True)
    tau = [sum((B[i][j] * qdd[j] for j in range(n)), g[i]) for i in range(n)]
    if christoffel:
        C = christoffel_matrix(dB, qd)
        tau = [tau[i] + sum((C[i][j] * qd[j] for j in range(n)), 0.0) for i in range(n)]
    else:
        Bd = bdot(dB, qd)
        grad = kinetic_gradient(dB, qd)
        tau = [tau[i] + sum((Bd[i][j] * qd[j] for j in range(n)), 0.0) - 0.5 * grad[i] for i in range(n)]
    tau = _friction(m, be, qd, tau)
    if f is not None:
        jt = jt_wrench(m, frames_flat(m, q, be), f)
        tau = [tau[i] - jt[i] for i in range(n)]
    return tau


def id_lagrange(m: Model, be: Backend, q: Comps, qd: Comps, qdd: Comps, f: Comps | None = None) -> list:
    """B qdd + C qd + g + friction - J^T f, C from the Christoffel symbols."""
    return _lagrange(m, be, q, qd, qdd, f, christoffel=True)


def id_lagrange_derivatives(m: Model, be: Backend, q: Comps, qd: Comps, qdd: Comps,
                            f: Comps | None = None) -> list:
    """B qdd + Bdot qd - 1/2 (d(qd^T B qd)/dq)^T + g + friction - J^T f."""
    return _lagrange(m, be, q, qd, qdd, f, christoffel=False)


def forward_dynamics(m: Model, be: Backend, q: Comps, qd: Comps, tau: Comps, f: Comps | None = None) -> list:
    """qdd = B^-1 (tau - bias), bias = NE with qdd = 0 (C qd + g + friction - J^T f),
    B by unit accelerations of NE, solved by L D L^T (B never inverted)."""
    tip = None if f is None else tip_wrench(m, frames_flat(m, q, be)[m.n], f)
    bias = rnea(m, q, qd, [0.0] * m.n, be, tip)
    B = mass_matrix_ne(m, q, be)
    return solve_spd_ldl(B, [tau[i] - bias[i] for i in range(m.n)], be)


# ------------------------------------------------------------ integration
#: The elastic wall as a kernel input group: point (3, m), unit normal (3),
#: stiffness [N/m], damping [N s/m] (rrp3_sim.wall.Wall).
WALL_COMPONENTS = 8


def _wall_force(m: Model, be: Backend, q: Comps, qd: Comps, wall: Comps) -> list:
    """The elastic wall's force on the end-effector (rrp3_sim.wall.Wall.force):
    n (K delta - D n.v) while the penetration delta and that magnitude are
    positive, else 0; base frame, the same operations as Wall.force_components."""
    pv = ee_velocity(m, be, q, qd)
    p, v = pv[:3], pv[3:]
    c, n, stiffness, damping = wall[0:3], wall[3:6], wall[6], wall[7]
    delta = (c[0] - p[0]) * n[0] + (c[1] - p[1]) * n[1] + (c[2] - p[2]) * n[2]
    vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2]
    mag = be.relu(stiffness * delta - damping * vn) * be.relu(be.sign(delta))
    return [mag * n[0], mag * n[1], mag * n[2]]


def _rk4(m: Model, be: Backend, q: Comps, qd: Comps, tau: Comps, h: Any, wall: Comps | None) -> list:
    """One classic RK4 step of q'' = forward_dynamics(q, q', tau [, wall force]) with
    tau held, in the order rrp3_sim.plant.Plant writes it; q (n) then q' (n)."""
    def acc(x: Comps, v: Comps) -> list:
        if wall is None:
            return forward_dynamics(m, be, x, v, tau)
        return forward_dynamics(m, be, x, v, tau, _wall_force(m, be, x, v, wall))
    n = m.n
    hh = 0.5 * h
    a1 = acc(q, qd)
    q2 = [q[i] + hh * qd[i] for i in range(n)]
    v2 = [qd[i] + hh * a1[i] for i in range(n)]
    a2 = acc(q2, v2)
    q3 = [q[i] + hh * v2[i] for i in range(n)]
    v3 = [qd[i] + hh * a2[i] for i in range(n)]
    a3 = acc(q3, v3)
    q4 = [q[i] + h * v3[i] for i in range(n)]
    v4 = [qd[i] + h * a3[i] for i in range(n)]
    a4 = acc(q4, v4)
    h6 = h / 6.0
    return ([q[i] + h6 * (qd[i] + 2.0 * (v2[i] + v3[i]) + v4[i]) for i in range(n)]
            + [qd[i] + h6 * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i]) for i in range(n)])


def rk4_step(m: Model, be: Backend, q: Comps, qd: Comps, tau: Comps, h: Comps) -> list:
    """(q, q') after one RK4 step of h[0] seconds with the effort tau held, no contact."""
    return _rk4(m, be, q, qd, tau, h[0], None)


def rk4_step_wall(m: Model, be: Backend, q: Comps, qd: Comps, tau: Comps, h: Comps,
                  wall: Comps) -> list:
    """rk4_step with the elastic wall's force on the end-effector (WALL_COMPONENTS)."""
    return _rk4(m, be, q, qd, tau, h[0], wall)


# ---------------------------------------------------------------- registry
@dataclass(frozen=True)
class Kernel:
    """A kernel body, its input groups (n components each), whether it takes
    a wrench group f, the shape of its output for n joints, and groups of a
    fixed size after the others (``extra``: (name, size) pairs).

    ``cold``: not called per control or simulation step (cross-checks,
    analysis): its C is compiled without optimisation (:data:`.ckernels.COLD_CFLAGS`;
    the same floats, slower), which for a 7-joint arm saves most of the
    module's compile time (these are its largest kernels)."""
    body: Callable[..., list]
    inputs: tuple[str, ...]
    shape: Callable[[int], tuple[int, ...]]
    wrench: bool = False
    extra: tuple[tuple[str, int], ...] = ()
    cold: bool = False


KERNELS: dict[str, Kernel] = {
    "fk": Kernel(fk, ("q",), lambda n: (4, 4)),
    "ee_position": Kernel(ee_position, ("q",), lambda n: (3,)),
    "jacobian": Kernel(jacobian, ("q",), lambda n: (6, n)),
    "jacobian_dot": Kernel(jacobian_dot, ("q", "qd"), lambda n: (6, n)),
    "ee_velocity": Kernel(ee_velocity, ("q", "qd"), lambda n: (6,)),
    "task_kinematics": Kernel(task_kinematics, ("q", "qd"), lambda n: (3 * n + 6,)),
    "mass_matrix": Kernel(mass_matrix, ("q",), lambda n: (n, n)),
    "mass_matrix_derivative": Kernel(mass_matrix_derivative, ("q",), lambda n: (n, n, n), cold=True),
    "coriolis_matrix": Kernel(coriolis_matrix, ("q", "qd"), lambda n: (n, n), cold=True),
    "gravity": Kernel(gravity, ("q",), lambda n: (n,)),
    "kinetic_energy": Kernel(kinetic_energy, ("q", "qd"), lambda n: ()),
    "potential_energy": Kernel(potential_energy, ("q",), lambda n: ()),
    "total_energy": Kernel(total_energy, ("q", "qd"), lambda n: ()),
    "newton_euler": Kernel(id_newton_euler, ("q", "qd", "qdd"), lambda n: (n,), wrench=True),
    "lagrange": Kernel(id_lagrange, ("q", "qd", "qdd"), lambda n: (n,), wrench=True, cold=True),
    "lagrange_derivatives": Kernel(id_lagrange_derivatives, ("q", "qd", "qdd"), lambda n: (n,), wrench=True,
                                   cold=True),
    "forward_dynamics": Kernel(forward_dynamics, ("q", "qd", "tau"), lambda n: (n,), wrench=True),
    "regressor": Kernel(regressor_components, ("q", "qd", "qdr", "qddr"), lambda n: (n, 10 * n)),
    "rk4_step": Kernel(rk4_step, ("q", "qd", "tau"), lambda n: (2 * n,), extra=(("h", 1),)),
    "rk4_step_wall": Kernel(rk4_step_wall, ("q", "qd", "tau"), lambda n: (2 * n,),
                            extra=(("h", 1), ("wall", WALL_COMPONENTS))),
}


def _groups(m: Model, name: str, wrench: int | None) -> list[tuple[str, int]]:
    k = KERNELS[name]
    if wrench is not None and (not k.wrench or wrench not in (3, 6)):
        raise ValueError(f"kernel {name!r} takes no wrench of {wrench} components")
    return ([(g, m.n) for g in k.inputs] + list(k.extra)
            + ([] if wrench is None else [("f", wrench)]))


def trace_kernel(m: Model, name: str, wrench: int | None = None) -> Traced:
    """The trace of kernel ``name`` on model m (with a wrench group of 3 or 6 components, or none)."""
    fname = name if wrench is None else f"{name}_f{wrench}"
    return trace(fname, KERNELS[name].body, m, _groups(m, name, wrench))


def reference(m: Model, name: str, wrench: int | None = None, vector: bool = False) -> Callable[..., list]:
    """The generic kernel with the same calling convention as :func:`.ckernels.specialised`."""
    _groups(m, name, wrench)
    body, be = KERNELS[name].body, (VECTOR if vector else SCALAR)
    return lambda *groups: body(m, be, *groups)
