"""The C kernels of a model that is not the packaged one (rrp3_description.ckernels):
compiled at first use into a cache keyed by the model's content, loaded from
there by the next process, equal to the generated Python bit for bit; a failing
compiler falls back to the tape with one warning and the same numbers; two
processes building the same key at once both end with one complete module.

Each test uses a model of its own (the packaged arm with a link mass no other
test uses) and a cache of its own in tmp_path, so that nothing is prebuilt."""
from __future__ import annotations

import functools
import logging
import os
import subprocess
import sys
import sysconfig

import pytest

from rrp3_description import RobotDescriptionError, load_robot
from rrp3_description.ckernels import CACHE_ENV, cache_root, model_key
from rrp3_description.kernels import KERNELS, trace_kernel
from rrp3_description.tracer import compile_kernel

# Prints where a robot's forward_dynamics comes from: the module's file, or "tape".
PROBE = """
import sys
from rrp3_description import load_robot
fn = load_robot(sys.argv[1]).kernel("forward_dynamics")
print(getattr(getattr(fn, "__self__", None), "__file__", None) or type(fn).__name__)
"""


@pytest.fixture
def arm_yaml(packaged_data, write_yaml):
    """arm_yaml(mass) -> a robot.yaml: the packaged arm with link 3 of that mass [kg]."""
    def make(mass: float):
        packaged_data["joints"][2]["link"]["mass"] = mass
        return write_yaml(packaged_data, f"arm_{mass}.yaml")
    return make


@pytest.fixture
def cache(tmp_path, monkeypatch):
    path = tmp_path / "kernel-cache"
    monkeypatch.setenv(CACHE_ENV, str(path))
    return path


def _probe(path, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", PROBE, str(path)], capture_output=True, text=True,
                          env={**os.environ, **env}, timeout=300)


def _assert_bitwise_equal_to_python(robot, rng, n_inputs=30):
    """Every one-state kernel robot runs equals its generated Python exactly."""
    checked = 0
    for name, k in KERNELS.items():
        for w in (None, 3, 6) if k.wrench else (None,):
            try:
                t = trace_kernel(robot.model, name, w)
            except RobotDescriptionError:
                continue
            fn, py = robot.kernel(name, w), compile_kernel(t)
            for _ in range(n_inputs):
                args = [rng.uniform(-3.0, 3.0, len(syms)).tolist() for _, syms in t.groups]
                assert fn(*args) == py(*args), t.name
            checked += 1
    assert checked >= 20


def test_a_model_is_compiled_at_first_use_and_cached(arm_yaml, cache, rng):
    path = arm_yaml(1.2345)
    robot = load_robot(path)
    key = model_key(robot.model)
    assert cache_root() == cache and not cache.exists()
    fn = robot.kernel("forward_dynamics")
    module = fn.__self__
    so = cache / key / f"_k_{key}{sysconfig.get_config_var('EXT_SUFFIX')}"
    assert module.__name__ == f"rrp3_description._k_{key}" and module.KEY == key
    assert module.__file__ == str(so) and (cache / key / f"_k_{key}.c").is_file()
    assert sorted(p.name for p in cache.iterdir()) == [key]        # no temporary left behind
    # Every kernel is this module's C function, and equals the generated Python bit for bit.
    for name in ("mass_matrix", "newton_euler", "rk4_step_wall", "regressor"):
        assert robot.kernel(name).__self__ is module
    _assert_bitwise_equal_to_python(robot, rng)
    # A second process loads it from the cache: it cannot compile (CC fails), and warns of nothing.
    r = _probe(path, CC="/bin/false")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(so) and r.stderr == ""


def test_a_failing_compiler_falls_back_to_the_tape_with_one_warning(arm_yaml, cache, rng, caplog,
                                                                    monkeypatch):
    from rrp3_description import _ckernels
    monkeypatch.setenv("CC", "/bin/false")
    robot = load_robot(arm_yaml(1.3579))
    with caplog.at_level(logging.WARNING, logger="rrp3_description.ckernels"):
        fn = robot.kernel("forward_dynamics")
        _assert_bitwise_equal_to_python(robot, rng, n_inputs=10)
    assert isinstance(fn, functools.partial) and fn.func is _ckernels.tape
    warnings = [r for r in caplog.records if r.name == "rrp3_description.ckernels"]
    assert len(warnings) == 1, [r.getMessage() for r in warnings]
    text = warnings[0].getMessage()
    assert "could not build the C kernels" in text and "/bin/false exited with status 1" in text
    assert model_key(robot.model) in text
    assert not (cache / model_key(robot.model)).exists()
    assert not cache.exists() or not any(cache.iterdir())          # the failed build left nothing


def test_two_processes_building_the_same_key_at_once_share_one_module(arm_yaml, cache):
    path = arm_yaml(1.4321)
    procs = [subprocess.Popen([sys.executable, "-c", PROBE, str(path)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    try:
        outs = [p.communicate(timeout=300) for p in procs]
    finally:
        for p in procs:
            p.kill()
    assert [p.returncode for p in procs] == [0, 0], [e for _, e in outs]
    key = model_key(load_robot(path).model)
    so = str(cache / key / f"_k_{key}{sysconfig.get_config_var('EXT_SUFFIX')}")
    assert [o.strip() for o, _ in outs] == [so, so] and [e for _, e in outs] == ["", ""]
    assert sorted(p.name for p in cache.iterdir()) == [key]


def test_the_key_is_the_content(arm_yaml, robot):
    """Equal content, equal key (wherever the file is); another mass, another key."""
    a, b = load_robot(arm_yaml(1.5)), load_robot(arm_yaml(1.6))
    assert model_key(robot.model) == model_key(load_robot(robot.params.source).model)
    assert model_key(a.model) != model_key(b.model) != model_key(robot.model)


def test_a_per_run_copy_is_not_compiled(robot, cache):
    """A payload copy (a sweep makes one per run) runs on the tape unless cached: no build."""
    heavy = robot.with_payload(0.6543)
    heavy.kernel("rk4_step")
    assert not cache.exists()


def test_without_a_compiler_the_public_api_runs_on_the_tape_with_the_same_floats(arm_yaml, cache, rng,
                                                                                  caplog, monkeypatch):
    """No compiled module for the model: no array entry point either, and the public
    one-state calls take the general path (the tape), equal to the generated Python."""
    from rrp3_description.ckernels import array_kernel
    monkeypatch.setenv("CC", "/bin/false")
    robot = load_robot(arm_yaml(1.2468))
    with caplog.at_level(logging.WARNING, logger="rrp3_description.ckernels"):
        assert array_kernel(robot.model, "newton_euler") is None
        for _ in range(10):
            q, qd, x = rng.uniform(robot.lower, robot.upper), rng.normal(size=3), rng.normal(size=3)
            args = [q.tolist(), qd.tolist(), x.tolist()]
            for name, call in (("newton_euler", robot.inverse_dynamics), ("forward_dynamics", robot.forward_dynamics)):
                py = compile_kernel(trace_kernel(robot.model, name))
                assert call(q, qd, x).tolist() == list(py(*args)), name
    assert len([r for r in caplog.records if r.name == "rrp3_description.ckernels"]) == 1
