"""The shipped robots' C kernels (setup.py, rrp3_description.ckernels): every
robot file the package installs (config/*.yaml, urdf/*.urdf; urdf/rrp3.urdf is
the packaged robot again) finds compiled kernels inside the installed package,
with no cache and no compiler; the Panda's kernels that the laws and the plant
call are those C functions and give the generated Python's floats bit for bit,
and the public API's array path gives the tuple kernels' floats bit for bit."""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

import rrp3_description
from rrp3_description import load_robot
from rrp3_description.ckernels import CACHE_ENV, SHIPPED_DIR, array_kernel, compiled
from rrp3_description.kernels import trace_kernel
from rrp3_description.resources import share_file
from rrp3_description.tracer import compile_kernel

PACKAGE_DIR = Path(rrp3_description.__file__).resolve().parent
SHARE = share_file("rrp3_description", "config", "robot.yaml").parent.parent
SHIPPED_FILES = sorted(p for p in list((SHARE / "config").glob("*.yaml")) + list((SHARE / "urdf").glob("*.urdf"))
                       if p.name != "rrp3.urdf")
PANDA = "package://rrp3_description/urdf/panda.urdf"
#: What the laws and the plant call through robot.kernel(...) (name, wrench).
LAW_KERNELS = [("gravity", None), ("newton_euler", None), ("task_kinematics", None), ("forward_dynamics", 3)]


@pytest.fixture
def no_build(tmp_path, monkeypatch):
    """An empty cache and a compiler that fails: a module found now is a shipped one."""
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "empty-cache"))
    monkeypatch.setenv("CC", "/bin/false")
    return tmp_path / "empty-cache"


@pytest.fixture(scope="module")
def panda():
    return load_robot(PANDA)


def test_the_shipped_files_are_there():
    names = {p.name for p in SHIPPED_FILES}
    assert {"robot.yaml", "puma560.yaml", "panda.urdf"} <= names, names


@pytest.mark.parametrize("path", SHIPPED_FILES, ids=lambda p: p.name)
def test_every_shipped_robot_has_compiled_kernels_in_the_package(path, no_build, caplog):
    robot = load_robot(path, check_inertia=False)
    with caplog.at_level(logging.WARNING, logger="rrp3_description.ckernels"):
        module = compiled(robot.model, build=False)
        fn = robot.kernel("forward_dynamics")
    assert module is not None, f"{path.name}: no shipped C kernels"
    where = Path(module.__file__).resolve()
    assert where.parent in (PACKAGE_DIR, PACKAGE_DIR / SHIPPED_DIR), where
    assert fn.__self__ is module
    assert not no_build.exists() and not caplog.records


def _random_groups(robot, t, rng):
    out = []
    for g, syms in t.groups:
        if g == "q":
            out.append(rng.uniform(np.maximum(robot.lower, -3.0), np.minimum(robot.upper, 3.0)).tolist())
        else:
            out.append(rng.uniform(-5.0, 5.0, len(syms)).tolist())
    return out


@pytest.mark.parametrize("name, wrench", LAW_KERNELS)
def test_the_pandas_law_kernels_are_compiled_and_bitwise_the_python_ones(panda, name, wrench, rng):
    module = compiled(panda.model, build=False)
    assert module is not None and Path(module.__file__).resolve().parent == PACKAGE_DIR / SHIPPED_DIR
    fn = panda.kernel(name, wrench)
    assert fn.__self__ is module
    t = trace_kernel(panda.model, name, wrench)
    py = compile_kernel(t)
    for _ in range(50):
        args = _random_groups(panda, t, rng)
        got, want = fn(*args), py(*args)
        assert len(got) == len(want) and got == want, t.name


@pytest.mark.parametrize("arm", ["packaged", "panda"])
def test_the_array_path_is_bitwise_the_tuple_kernels(arm, panda, robot, rng):
    """Robot's one-state methods on (n,) float64 arrays (the C array entry points)
    and on lists (the tuple kernels) give the same floats, with f_ext too."""
    r = robot if arm == "packaged" else panda
    n = r.n
    for name in ("newton_euler", "forward_dynamics", "mass_matrix"):
        assert array_kernel(r.model, name).__self__ is compiled(r.model), name
    for _ in range(20):
        q = rng.uniform(np.maximum(r.lower, -3.0), np.minimum(r.upper, 3.0))
        qd, x = rng.normal(size=n), rng.normal(size=n)
        f3, f6 = rng.normal(size=3), rng.normal(size=6)
        L = [q.tolist(), qd.tolist(), x.tolist()]
        pairs = [
            (r.inverse_dynamics(q, qd, x), r.kernel("newton_euler")(*L)),
            (r.inverse_dynamics(q, qd, x, method="lagrange"), r.kernel("lagrange")(*L)),
            (r.inverse_dynamics(q, qd, x, f_ext=f6), r.kernel("newton_euler", 6)(*L, f6.tolist())),
            (r.forward_dynamics(q, qd, x), r.kernel("forward_dynamics")(*L)),
            (r.forward_dynamics(q, qd, x, f_ext=f3), r.kernel("forward_dynamics", 3)(*L, f3.tolist())),
            (r.mass_matrix(q), r.kernel("mass_matrix")(L[0])),
            (r.gravity(q), r.kernel("gravity")(L[0])),
            (r.jacobian(q), r.kernel("jacobian")(L[0])),
            (r.fk(q), r.kernel("fk")(L[0])),
            (r.jacobian_dot(q, qd), r.kernel("jacobian_dot")(L[0], L[1])),
            (r.coriolis_matrix(q, qd), r.kernel("coriolis_matrix")(L[0], L[1])),
        ]
        for got, want in pairs:
            assert isinstance(got, np.ndarray) and got.dtype == np.float64 and got.flags.writeable
            assert got.ravel().tolist() == list(want)
        # a list, an int array and a strided view take the general path: the same floats
        tau = r.inverse_dynamics(q, qd, x)
        assert r.inverse_dynamics(L[0], L[1], L[2]).tolist() == tau.tolist()
        assert r.inverse_dynamics(np.stack([q, q])[:, :][0], qd, x).tolist() == tau.tolist()
        assert r.inverse_dynamics(np.repeat(q, 2)[::2], qd, x).tolist() == tau.tolist()
    with pytest.raises(ValueError, match="q must have shape"):
        r.inverse_dynamics(np.zeros(n + 1), np.zeros(n), np.zeros(n))
