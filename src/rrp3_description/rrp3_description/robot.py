"""The :class:`Robot` facade: one object with the whole model of the arm.

The quantities are the component kernels of :mod:`.kernels`, specialised to
the robot's model (:mod:`.tracer`: straight-line code with the model's
constants folded in, generated on first use; for one state its C twin,
:mod:`.ckernels`) unless the robot is built with ``specialise=False``, which
runs the generic kernels (the reference).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Callable, Literal

import numpy as np

from . import kinematics as kin
from .batch import split
from .ckernels import array_kernel, specialised
from .errors import RobotDescriptionError
from .ik import NumericIK, PositionIK
from .kernels import KERNELS, reference
from .model import Model
from .params import RobotParams, load_params
from .paths import packaged_robot_yaml
from .regressor import payload_params

__all__ = ["Robot", "load_robot", "load_robot_description"]

Method = Literal["newton_euler", "lagrange", "lagrange_derivatives"]
_METHODS = frozenset(("newton_euler", "lagrange", "lagrange_derivatives"))
_WRENCH_SHAPES = ((3,), (6,))
_asarray = np.asarray
_array = np.array


def _readonly(values: list[float]) -> np.ndarray:
    a = np.array(values, dtype=float)
    a.setflags(write=False)
    return a


#: Vectorised calls run in blocks of this many states, so that the (N,)
#: temporaries of the kernels stay in cache.
CHUNK = 8192


def _blocks(fn: Callable[..., tuple], groups: list, size: int, batch: int) -> np.ndarray:
    """Run a vectorised kernel block by block over the states: (batch, size) result.

    ``groups``: lists of components, each an (batch,) array or a float (the
    same for every state).
    """
    out = np.empty((batch, size))
    chunk = CHUNK
    for start in range(0, batch, chunk):
        if batch <= chunk:
            part, sl = groups, slice(None)
        else:
            sl = slice(start, start + chunk)
            part = [[c[sl] if isinstance(c, np.ndarray) else c for c in g] for g in groups]
        for k, v in enumerate(fn(*part)):
            out[sl, k] = v
    return out


class _OneState(dict):
    """Kernel name (or (name, wrench size)) -> the robot's one-state kernel, compiled on first use."""

    def __init__(self, robot: "Robot") -> None:
        super().__init__()
        self._robot = robot

    def __missing__(self, key: str | tuple[str, int]) -> Callable[..., tuple]:
        fn = self[key] = self._robot.kernel(*key) if isinstance(key, tuple) else self._robot.kernel(key)
        return fn


def _no_array_path(*groups: Any) -> None:
    """A robot without a compiled array entry point: the caller takes its general path."""
    return None


class _Arrays(dict):
    """Kernel name (or (name, wrench size)) -> the robot's array entry point
    (:func:`.ckernels.array_kernel`: (n,) float64 arrays in, the result array
    out, None for any other argument), or :func:`_no_array_path`; found on first use."""

    def __init__(self, robot: "Robot") -> None:
        super().__init__()
        self._robot = robot

    def __missing__(self, key: str | tuple[str, int]) -> Callable[..., Any]:
        name, wrench = key if isinstance(key, tuple) else (key, None)
        fn = self[key] = self._robot._array_kernel(name, wrench)
        return fn


def load_robot(path: str | Path | None = None, base_link: str | None = None, tip_link: str | None = None,
               check_inertia: bool = True) -> "Robot":
    """Load a robot: a robot.yaml (DH; default: the packaged one, see :mod:`.paths`)
    or a ``.urdf`` file (a path, or ``package://PKG/REL`` through the ament index) (:mod:`.urdf_loader`: the chain from ``base_link``,
    default the root, to ``tip_link``, default the only leaf).

    ``check_inertia=False`` accepts physically invalid link inertias (not
    positive definite, or breaking the triangle inequality) as published.
    """
    if path is not None:
        from .paths import resolve_robot_path
        path = resolve_robot_path(path)
    if path is not None and Path(path).suffix.lower() == ".urdf":
        from .urdf_loader import load_urdf_params
        return Robot(load_urdf_params(path, base_link, tip_link, check_inertia=check_inertia))
    if base_link is not None or tip_link is not None:
        from .errors import RobotDescriptionError
        raise RobotDescriptionError(f"{path or packaged_robot_yaml()}: base_link and tip_link choose a chain "
                                    "of a URDF (a .urdf file); a robot.yaml is one chain already")
    return Robot(load_params(packaged_robot_yaml() if path is None else path, check_inertia=check_inertia))


def load_robot_description(xml: str, base_link: str | None = None, tip_link: str | None = None,
                           check_inertia: bool = True) -> "Robot":
    """A robot from URDF text (a robot_description), as :func:`load_robot` does for a .urdf file."""
    from .urdf_loader import urdf_params
    return Robot(urdf_params(xml, base_link, tip_link, check_inertia=check_inertia))


class Robot:
    """Kinematics and dynamics of the arm described by ``params``.

    Units: q in rad (revolute) / m (prismatic); qd, qdd per s, per s^2;
    tau in N m / N; positions in m; everything spatial in base_link.
    Functions documented as vectorised accept arrays of shape (N, n) and
    return a leading N axis.
    """

    def __init__(self, params: RobotParams, specialise: bool = True, build_kernels: bool = True) -> None:
        self.params = params
        self.model = Model.from_params(params)
        self.n = self.model.n
        self.joint_names = tuple(j.name for j in params.joints)
        self.lower = _readonly([j.limits.lower for j in params.joints])
        self.upper = _readonly([j.limits.upper for j in params.joints])
        self.effort_limit = _readonly([j.limits.effort for j in params.joints])
        self.velocity_limit = _readonly([j.limits.velocity for j in params.joints])
        #: The rest pose (robot.yaml's ``home``, else the middle of each joint's
        #: range): the simulator's default initial state, the null-space posture.
        self.home = _readonly(list(params.home_positions))
        self._hold_damping: np.ndarray | None = None
        closed = PositionIK(params)
        #: "closed_form" (the RRP3 structure, :class:`.ik.PositionIK`) or "numeric" (:class:`.ik.NumericIK`).
        self.ik_method = "numeric" if closed.problem else "closed_form"
        self._ik = closed if not closed.problem else NumericIK(
            self.ee_position, self.jacobian, self.lower, self.upper, self.model.revolute, self.joint_names)
        #: True: generated kernels (:mod:`.codegen`); False: the generic ones.
        self.specialise = bool(specialise)
        #: True: compile this model's C kernels at first use if they are neither
        #: shipped nor cached (:mod:`.ckernels`); False: run them on the tape then.
        self.build_kernels = bool(build_kernels)
        self._fns: dict[tuple, Callable[..., tuple]] = {}
        self._one = _OneState(self)
        self._arrays = _Arrays(self)
        self._state = (self.n,)

    #: The time constant [s] of the derived hold damping (:attr:`hold_damping`).
    HOLD_TIME_CONSTANT = 0.2

    @property
    def hold_damping(self) -> np.ndarray:
        """The damping D [N m s/rad | N s/m, per joint] of a safe hold
        tau = g(q) - D q' (the simulator's gravity_hold when commands are
        stale): robot.yaml's ``hold_damping`` (the report arm: [2, 20, 0.5]),
        else B_ii(home) / HOLD_TIME_CONSTANT, which slows each joint alone
        with a 0.2 s time constant at the rest pose."""
        if self._hold_damping is None:
            given = self.params.hold_damping
            d = (list(given) if given is not None else
                 (np.diag(self.mass_matrix(self.home)) / self.HOLD_TIME_CONSTANT).tolist())
            self._hold_damping = _readonly(d)
        return self._hold_damping

    def with_friction(self, viscous: Any = None, coulomb: Any = None) -> "Robot":
        """A copy of this robot with other joint friction (per joint; None keeps it).

        viscous: N m s/rad | N s/m, coulomb: N m | N; each >= 0 and finite.
        A per-run copy: its C kernels are not compiled for it (see :mod:`.ckernels`).
        """
        joints = []
        for i, j in enumerate(self.params.joints):
            f = j.friction
            for name, values in (("viscous", viscous), ("coulomb", coulomb)):
                if values is None:
                    continue
                v = np.asarray(values, dtype=float).reshape(-1)
                if v.shape != (self.n,) or not np.all(np.isfinite(v)) or np.any(v < 0.0):
                    raise RobotDescriptionError(
                        f"friction {name} must be {self.n} finite values >= 0, got {v.tolist()}")
                f = dataclasses.replace(f, **{name: float(v[i])})
            joints.append(dataclasses.replace(j, friction=f))
        return Robot(dataclasses.replace(self.params, joints=tuple(joints)), self.specialise,
                     build_kernels=False)

    def with_payload(self, mass: float) -> "Robot":
        """A copy of this robot carrying a point mass [kg, >= 0] at the end-effector
        origin, added to the last link (:func:`.regressor.payload_params`); mass = 0
        returns this robot. A per-run copy: its C kernels are not compiled for it."""
        params = payload_params(self.params, mass)
        if params is self.params:
            return self
        return Robot(params, self.specialise, build_kernels=False)

    def __repr__(self) -> str:
        return f"Robot({self.params.name!r}, joints={self.joint_names}, source={self.params.source!r})"

    def __getstate__(self) -> dict:
        """Pickled without the compiled kernels (they are generated again on first use)."""
        state = dict(self.__dict__)
        del state["_fns"], state["_one"], state["_arrays"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._fns = {}
        self._one = _OneState(self)
        self._arrays = _Arrays(self)

    # ------------------------------------------------------------- evaluation
    # Every quantity has three paths. One state as (n,) float64 arrays: the
    # compiled kernel's array entry point (self._arrays: the C body reads the
    # arrays and writes a new result array; it returns None for anything else).
    # One state as n numbers of any other form: np.asarray, a shape test,
    # tolist, the one-state kernel (self._one), np.array. Arrays of states and
    # the general cases: _run. All three give the same floats.
    def kernel(self, name: str, wrench: int | None = None, vector: bool = False) -> Callable[..., tuple]:
        """The compiled kernel ``name`` of :data:`.kernels.KERNELS` this robot runs:
        ``fn(q, ...)`` on lists of components (a wrench list f of 3 or 6 last,
        for ``wrench``), returning a tuple of components; ``vector`` for (N,) arrays."""
        key = (name, wrench, vector)
        fn = self._fns.get(key)
        if fn is None:
            if self.specialise:
                fn = specialised(self.model, name, wrench, vector, self.build_kernels)
            else:
                fn = reference(self.model, name, wrench, vector)
            self._fns[key] = fn
        return fn

    def _array_kernel(self, name: str, wrench: int | None = None) -> Callable[..., Any]:
        """The array entry point of kernel ``name`` (see :class:`_Arrays`)."""
        if self.specialise:
            fn = array_kernel(self.model, name, wrench, self.build_kernels)
            if fn is not None:
                return fn
        return _no_array_path

    def _run(self, name: str, batch: int | None, groups: list, f_ext: Any = None) -> np.ndarray:
        """Evaluate kernel ``name`` on split arguments (components, see :func:`.batch.split`); shaped result."""
        wrench = None
        if f_ext is not None:
            f = self._wrench(f_ext, batch)
            groups = groups + [f]
            wrench = len(f)
        shape = KERNELS[name].shape(self.n)
        if batch is None:
            return _array(self.kernel(name, wrench)(*groups)).reshape(shape)
        size = int(np.prod(shape, dtype=int))
        return _blocks(self.kernel(name, wrench, True), groups, size, batch).reshape((batch,) + shape)

    def _run_q(self, name: str, a: np.ndarray) -> np.ndarray:
        qs, batch = split(a, self.n)
        return self._run(name, batch, [qs])

    def _split2(self, q: Any, qd: Any) -> tuple[list, list, int | None]:
        """(q, qd) components and their batch; one of them may be a single state (broadcast)."""
        qs, b1 = split(q, self.n)
        qds, b2 = split(qd, self.n, "qd")
        if b1 is not None and b2 is not None and b1 != b2:
            raise ValueError("q and qd must have the same shape")
        return qs, qds, (b1 if b2 is None else b2)

    def _split3(self, q: Any, qd: Any, x: Any, name: str) -> tuple[list, list, list, int | None]:
        """(q, qd, x) components and their common batch (ValueError unless the shapes agree)."""
        qs, batch = split(q, self.n)
        qds, b2 = split(qd, self.n, "qd")
        xs, b3 = split(x, self.n, name)
        if not (batch == b2 == b3):
            raise ValueError(f"q, qd and {name} must have the same shape")
        return qs, qds, xs, batch

    def _energy(self, name: str, q: np.ndarray, qd: np.ndarray | None) -> Any:
        if qd is None:
            qs, batch = split(q, self.n)
            groups = [qs]
        else:
            qs, qds, batch = self._split2(q, qd)
            groups = [qs, qds]
        if batch is None:
            return self.kernel(name)(*groups)[0]
        return _blocks(self.kernel(name, None, True), groups, 1, batch)[:, 0]

    # ---------------------------------------------------------------- kinematics
    def fk(self, q: Any) -> np.ndarray:
        """4x4 pose base_link -> end-effector (report eq. 3); vectorised."""
        r = self._arrays["fk"](q)
        if r is not None:
            return r
        a = _asarray(q, dtype=float)
        if a.shape == self._state:
            return _array(self._one["fk"](a.tolist())).reshape(4, 4)
        return self._run_q("fk", a)

    def frames(self, q: Any) -> list[np.ndarray]:
        """Poses of base, frame 0..n and end-effector, all in base_link; vectorised."""
        return kin.frames(self.model, q)

    def ee_position(self, q: Any) -> np.ndarray:
        """End-effector position (m, base_link); vectorised."""
        r = self._arrays["ee_position"](q)
        if r is not None:
            return r
        a = _asarray(q, dtype=float)
        if a.shape == self._state:
            return _array(self._one["ee_position"](a.tolist()))
        return self._run_q("ee_position", a)

    def ik(self, p: Any, q0: Any = None) -> list[np.ndarray]:
        """Joint vectors inside the limits reaching position p (m, base_link); raises
        UnreachableError saying why if there is none.

        Closed form (``ik_method == "closed_form"``, the RRP3 structure, report
        eqs. 5-11): all of them, sorted (nearest to ``q0`` first when given).
        Numeric (any other arm, :class:`.ik.NumericIK`): the distinct ones that
        damped least squares reaches from its seeds (``q0`` first when given),
        nearest to the first seed first.
        """
        if self.ik_method == "numeric":
            return self._ik.solve(p, q0)
        sols = self._ik.solve(p)
        if q0 is not None:
            ref = np.asarray(q0, dtype=float)
            sols = sorted(sols, key=lambda v: float(np.linalg.norm(v - ref)))
        return sols

    def jacobian(self, q: Any) -> np.ndarray:
        """6 x n geometric Jacobian [linear; angular], base frame, end-effector
        point (Siciliano eq. 3.30); vectorised."""
        r = self._arrays["jacobian"](q)
        if r is not None:
            return r
        a = _asarray(q, dtype=float)
        if a.shape == self._state:
            return _array(self._one["jacobian"](a.tolist())).reshape(6, self.n)
        return self._run_q("jacobian", a)

    def analytical_jacobian(self, q: Any) -> np.ndarray:
        """6 x n analytical Jacobian of [p; ZYZ(R_be)] = [J_P; T(phi)^-1 J_O] (eq. 3.66)."""
        return kin.analytical_jacobian(self.model, q)

    def jacobian_dot(self, q: Any, qd: Any) -> np.ndarray:
        """d/dt of the geometric Jacobian along qd (6 x n, analytic); vectorised."""
        r = self._arrays["jacobian_dot"](q, qd)
        if r is not None:
            return r
        a, b = _asarray(q, dtype=float), _asarray(qd, dtype=float)
        if a.shape == b.shape == self._state:
            return _array(self._one["jacobian_dot"](a.tolist(), b.tolist())).reshape(6, self.n)
        qs, qds, batch = self._split2(a, b)
        return self._run("jacobian_dot", batch, [qs, qds])

    def analytical_jacobian_dot(self, q: Any, qd: Any) -> np.ndarray:
        """d/dt of the analytical Jacobian along qd (6 x n)."""
        return kin.analytical_jacobian_dot(self.model, q, qd)

    @staticmethod
    def zyz(R: Any) -> np.ndarray:
        """ZYZ Euler angles (phi, theta, psi) of R, sin(theta) > 0 branch (eq. 2.19)."""
        return kin.zyz(R)

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q: Any) -> np.ndarray:
        """B(q), n x n, symmetric positive definite (Siciliano eq. 7.32, with rotors; computed column by
        column as NE forces for unit accelerations); vectorised."""
        r = self._arrays["mass_matrix"](q)
        if r is not None:
            return r
        a = _asarray(q, dtype=float)
        if a.shape == self._state:
            return _array(self._one["mass_matrix"](a.tolist())).reshape(self.n, self.n)
        return self._run_q("mass_matrix", a)

    def mass_matrix_derivative(self, q: Any) -> np.ndarray:
        """dB/dq as an array D[k, i, j] = d b_ij / d q_k (analytic); vectorised."""
        return self._run_q("mass_matrix_derivative", _asarray(q, dtype=float))

    def coriolis_matrix(self, q: Any, qd: Any) -> np.ndarray:
        """C(q, qd) from the Christoffel symbols (eq. 7.45): Bdot - 2C is skew; vectorised."""
        r = self._arrays["coriolis_matrix"](q, qd)
        if r is not None:
            return r
        a, b = _asarray(q, dtype=float), _asarray(qd, dtype=float)
        if a.shape == b.shape == self._state:
            return _array(self._one["coriolis_matrix"](a.tolist(), b.tolist())).reshape(self.n, self.n)
        qs, qds, batch = self._split2(a, b)
        return self._run("coriolis_matrix", batch, [qs, qds])

    def gravity(self, q: Any) -> np.ndarray:
        """g(q) = -sum m g0^T J_P (eq. 7.39), N m / N; vectorised."""
        r = self._arrays["gravity"](q)
        if r is not None:
            return r
        a = _asarray(q, dtype=float)
        if a.shape == self._state:
            return _array(self._one["gravity"](a.tolist()))
        return self._run_q("gravity", a)

    def friction(self, qd: Any) -> np.ndarray:
        """Joint friction F_v qd + F_s sign(qd) (Siciliano sec. 7.3), N m / N; vectorised."""
        qd = np.asarray(qd, dtype=float)
        fv = np.array(self.model.viscous)
        fs = np.array(self.model.coulomb)
        return fv * qd + fs * np.sign(qd)

    def kinetic_energy(self, q: Any, qd: Any) -> Any:
        """K = 1/2 qd^T B(q) qd (Siciliano sec. 7.1), J; vectorised."""
        return self._energy("kinetic_energy", q, qd)

    def potential_energy(self, q: Any) -> Any:
        """U = -sum m g0^T p_C over links and rotors (Siciliano sec. 7.1.3), J, zero at the base-frame origin; vectorised."""
        return self._energy("potential_energy", q, None)

    def total_energy(self, q: Any, qd: Any) -> Any:
        """K + U, J; vectorised."""
        return self._energy("total_energy", q, qd)

    # ---------------------------------------------------------- external wrench
    def _wrench(self, f_ext: Any, batch: int | None) -> list:
        """f_ext as 3 or 6 components (floats, or (N,) arrays for one wrench per state)."""
        a = np.asarray(f_ext, dtype=float)
        if a.shape[-1:] not in ((3,), (6,)) or a.ndim > 2 or (a.ndim == 2 and batch is None) \
                or (a.ndim == 2 and a.shape[0] != batch):
            raise ValueError(f"f_ext must be 3 forces or a 6-wrench (force; moment), per state; got {a.shape}")
        return a.tolist() if a.ndim == 1 else [a[:, k] for k in range(a.shape[1])]

    # ------------------------------------------------------- inverse / forward
    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any, method: Method = "newton_euler",
                         f_ext: Any = None) -> np.ndarray:
        """Joint forces tau = B qdd + C qd + g + friction(qd) - J^T f_ext (N m / N); vectorised.

        ``f_ext``: the wrench the environment exerts ON the end-effector, base
        frame: 3 forces (N) applied at the end-effector point, or 6 values
        (force N; moment N m about the end-effector point).
        ``method``:
          * "newton_euler": recursive NE with augmented links (Siciliano eqs.
            7.107-7.114); the end-effector's reaction -f_ext starts the
            backward recursion (f_{n+1} = -force, mu_{n+1} = -moment);
          * "lagrange": B qdd + C qd + g (report eqs. 28-30, Siciliano 7.42);
          * "lagrange_derivatives": B qdd + Bdot qd - 1/2 (d(qd^T B qd)/dq)^T + g
            (report eqs. 23-26), Bdot = sum_k dB/dq_k qd_k.
        """
        if method in _METHODS:
            if f_ext is None:
                r = self._arrays[method](q, qd, qdd)
            elif isinstance(f_ext, np.ndarray) and f_ext.shape in _WRENCH_SHAPES:
                r = self._arrays[method, f_ext.shape[0]](q, qd, qdd, f_ext)
            else:
                r = None
            if r is not None:
                return r
        a, b, c = _asarray(q, dtype=float), _asarray(qd, dtype=float), _asarray(qdd, dtype=float)
        if a.shape == b.shape == c.shape == self._state and method in _METHODS:
            if f_ext is None:
                return _array(self._one[method](a.tolist(), b.tolist(), c.tolist()))
            f = _asarray(f_ext, dtype=float)
            if f.shape in _WRENCH_SHAPES:
                return _array(self._one[method, f.shape[0]](a.tolist(), b.tolist(), c.tolist(), f.tolist()))
        qs, qds, qdds, batch = self._split3(a, b, c, "qdd")
        if method not in _METHODS:
            raise ValueError(f"unknown method {method!r}: 'newton_euler', 'lagrange' or 'lagrange_derivatives'")
        return self._run(method, batch, [qs, qds, qdds], f_ext)

    def forward_dynamics(self, q: Any, qd: Any, tau: Any, f_ext: Any = None) -> np.ndarray:
        """qdd = B^-1 (tau - C qd - g - friction(qd) + J^T f_ext) (direct dynamics, Siciliano sec. 7.6); vectorised.

        ``f_ext`` as in :meth:`inverse_dynamics` (environment ON end-effector,
        base frame).  The bias C qd + g + friction - J^T f_ext is one NE pass
        with qdd = 0 and B comes from NE passes with unit accelerations; the
        system is solved by L D L^T, B is never inverted.
        """
        if f_ext is None:
            r = self._arrays["forward_dynamics"](q, qd, tau)
        elif isinstance(f_ext, np.ndarray) and f_ext.shape in _WRENCH_SHAPES:
            r = self._arrays["forward_dynamics", f_ext.shape[0]](q, qd, tau, f_ext)
        else:
            r = None
        if r is not None:
            return r
        a, b, c = _asarray(q, dtype=float), _asarray(qd, dtype=float), _asarray(tau, dtype=float)
        if a.shape == b.shape == c.shape == self._state:
            if f_ext is None:
                return _array(self._one["forward_dynamics"](a.tolist(), b.tolist(), c.tolist()))
            f = _asarray(f_ext, dtype=float)
            if f.shape in _WRENCH_SHAPES:
                return _array(self._one["forward_dynamics", f.shape[0]](a.tolist(), b.tolist(), c.tolist(),
                                                                        f.tolist()))
        qs, qds, taus, batch = self._split3(a, b, c, "tau")
        return self._run("forward_dynamics", batch, [qs, qds, taus], f_ext)
