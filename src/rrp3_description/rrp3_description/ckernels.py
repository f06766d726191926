"""The C kernels of a model: generated, compiled, cached and loaded.

The one-state kernels a :class:`~.robot.Robot` runs are the generated
straight-line code of :mod:`.tracer`, in C: one extension module per model,
generated from the traced graph of every kernel of :data:`.kernels.KERNELS`
(:func:`c_module_source`) and linked with the hand-written runtime
(``csrc/rrp3_kernels.c``, ``csrc/rrp3_kernels.h``: reading the arguments,
building the result, the tape interpreter). Compiled with
``-ffp-contract=off`` (no FMA), the C evaluates the Python's expressions in
the Python's order on the same literals, so it gives the generated Python's
floats bit for bit (tested).

Where a model's module comes from (:func:`compiled`), first hit wins:

1. the **shipped** modules: ``rrp3_description._ckernels``, the packaged
   robot's kernels, built by ``setup.py`` (pip and colcon alike) with
   :func:`compile_module`, and ``rrp3_description/_shipped/_k_<key>`` for
   every other shipped robot file (:func:`build_shipped`), found by the
   model's key, so an installed package needs neither a compiler nor a
   writable cache for its shipped robots;
2. the **cache**: ``<cache>/<key>/_k_<key><EXT_SUFFIX>``, ``<cache>`` being
   ``$RRP3_KERNEL_CACHE``, else ``$XDG_CACHE_HOME/rrp3/kernels``, else
   ``~/.cache/rrp3/kernels``; ``<key>`` (:func:`model_key`) hashes the model's
   content with the sources that generate and compile the code, so a changed
   robot.yaml or a changed generator is a new key, never a stale module;
3. a **build** into the cache (unless the caller says not to): generated and
   compiled in a temporary directory beside the cache entries, then renamed
   into place in one step, so two processes building the same key at once
   both end with one complete module (the loser's copy is discarded).

Each kernel has two entry points on one C body: ``<name>`` (sequences of
floats in, a tuple out: :func:`specialised`) and ``a_<name>`` (float64 arrays
in, a new result array out, None for anything else: :func:`array_kernel`, what
the Robot's one-state methods call first). The cold kernels
(:attr:`.kernels.Kernel.cold`) are compiled without optimisation in a
translation unit of their own (:data:`COLD_CFLAGS`).

Every module carries the Python source of each kernel's twin (``SOURCES``),
and a C function is used only when that source is what the model generates
now. Without a module (no compiler, a failing build, or a model the caller
chose not to build: the per-run payload and friction copies of a Robot) a
kernel runs on the runtime's tape interpreter (:func:`tape_kernel`: the same
operations in the same order, bit for bit), or as generated Python when no
module is loaded at all; a failed build logs one warning per model.
"""
from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.machinery
import importlib.util
import logging
import os
import shlex
import shutil
import subprocess
import sysconfig
import tempfile
from pathlib import Path
from types import ModuleType
from typing import Callable

from .errors import RobotDescriptionError
from .kernels import KERNELS, trace_kernel
from .model import Model
from .tracer import Traced, compile_kernel, emit, emit_c, emit_c_body, emit_c_entry, tape_program

__all__ = ["SHIPPED", "SHIPPED_DIR", "build_shipped", "CACHE_ENV", "CFLAGS", "COLD_CFLAGS", "model_key",
           "c_module_source", "c_module_sources", "compile_module",
           "cache_root", "compiled", "c_twin", "tape_kernel", "specialised", "array_kernel"]

log = logging.getLogger(__name__)

PACKAGE_DIR = Path(__file__).resolve().parent
RUNTIME_DIR = PACKAGE_DIR / "csrc"
RUNTIME_SOURCES = ("rrp3_kernels.c",)
#: The module name of the packaged robot's kernels (built by setup.py into the package).
SHIPPED = "_ckernels"
#: The package's directory of the other shipped robots' modules, ``_k_<key><EXT_SUFFIX>``
#: (built by setup.py with :func:`build_shipped`).
SHIPPED_DIR = "_shipped"
#: The environment variable that overrides the cache directory.
CACHE_ENV = "RRP3_KERNEL_CACHE"
#: Our compiler flags, after the interpreter's own (sysconfig CFLAGS, CCSHARED):
#: no contraction into FMA, so that C and Python agree bit for bit; no debug
#: information (it only slows the build of a big generated module).
CFLAGS = ("-O2", "-ffp-contract=off", "-g0")
#: After CFLAGS for the cold kernels' translation unit (:attr:`.kernels.Kernel.cold`):
#: no optimisation, which compiles a 7-joint arm's largest kernels in seconds,
#: not a minute (the same floats: no contraction either way, no fast-math).
COLD_CFLAGS = ("-O0",)


# ------------------------------------------------------------------ the key
@functools.lru_cache(maxsize=1)
def _generator_fingerprint() -> str:
    """A hash of everything besides the model that the generated module depends on:
    the package's Python sources (the kernels, the tracer), the C runtime, our
    flags and the interpreter's ABI (EXT_SUFFIX)."""
    h = hashlib.sha256()
    files = sorted(PACKAGE_DIR.glob("*.py")) + sorted(RUNTIME_DIR.glob("*.[ch]"))
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    import numpy
    h.update(repr((CFLAGS, COLD_CFLAGS, sysconfig.get_config_var("EXT_SUFFIX"), numpy.__version__,
                   _numpy_include())).encode())
    return h.hexdigest()


def _numpy_include() -> str:
    """numpy's C headers: the modules' array entry points (``a_<kernel>``) use
    numpy's C API, so a module is built against one numpy (its version is in the key)."""
    import numpy
    return numpy.get_include()


def model_key(model: Model) -> str:
    """The cache key of model's kernels: a hash of its content (every constant,
    exactly: repr of floats round-trips) and of the generator (see above)."""
    text = _generator_fingerprint() + repr(model)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


# ---------------------------------------------------------------- the source
def _c_string(text: str) -> str:
    import json
    return json.dumps(text)


def c_module_source(model: Model, name: str, key: str, label: str = "a model") -> str:
    """The C source of extension module ``name`` with every one-state kernel of
    model (those that refuse it, the regressor of an arm with motors, left out),
    the runtime's tape, ``SOURCES`` (kernel name -> its Python twin's source)
    and ``KEY``: :func:`c_module_sources`' two translation units as one."""
    main, cold = c_module_sources(model, name, key, label)
    return cold + "\n" + main


def c_module_sources(model: Model, name: str, key: str, label: str = "a model") -> tuple[str, str]:
    """(main, cold): the C of extension module ``name`` in two translation units,
    compiled separately: the cold kernels' bodies (:attr:`.kernels.Kernel.cold`,
    compiled with :data:`COLD_CFLAGS`), and everything else (the other bodies,
    every entry point, the method table, the init function)."""
    banner = (f"/* Generated by rrp3_description.ckernels for {label} (key {key}).\n"
              " * Built, never committed: changing the model or the generator changes the key. */\n")
    parts = [banner + '#include "rrp3_arrays.h"\n']
    cold = [banner + "/* The cold kernels' bodies (compiled without optimisation). */\n"
            '#include "rrp3_kernels.h"\n']
    methods, sources = [], []
    for kname, k in KERNELS.items():
        for w in (None, 3, 6):
            if w is not None and not k.wrench:
                continue
            try:
                t = trace_kernel(model, kname, w)
            except RobotDescriptionError:       # a kernel that refuses this model (the regressor, motors)
                continue
            if k.cold:
                cold.append(emit_c_body(t, k.shape(model.n), shared=True))
                parts.append(emit_c_entry(t, shared=True))
            else:
                parts.append(emit_c(t, k.shape(model.n)))
            for prefix in ("", "a_"):
                methods.append(f'    {{"{prefix}{t.name}", (PyCFunction)(void (*)(void))'
                               f'{prefix or "k_"}{t.name}, METH_FASTCALL, NULL}},')
            sources.append((t.name, emit(t)))
    methods.append('    {"tape", (PyCFunction)(void (*)(void))rrp3_tape, METH_FASTCALL, NULL},')
    parts.append("static PyMethodDef methods[] = {\n" + "\n".join(methods)
                 + "\n    {NULL, NULL, 0, NULL}\n};\n")
    parts.append(f'static struct PyModuleDef module = {{PyModuleDef_HEAD_INIT, "{name}", '
                 f'{_c_string(f"The generated kernels of {label}, in C (rrp3_description.ckernels).")}, '
                 '-1, methods};\n')
    init = [f"PyMODINIT_FUNC PyInit_{name}(void)", "{",
            "    PyObject *m = PyModule_Create(&module), *src = PyDict_New(), *s;",
            "    import_array();",
            "    if (m == NULL || src == NULL) return NULL;"]
    for tname, text in sources:
        init.append(f"    s = PyUnicode_FromString({_c_string(text)});")
        init.append(f'    if (s == NULL || PyDict_SetItemString(src, "{tname}", s) < 0) return NULL;')
        init.append("    Py_DECREF(s);")
    init += ['    if (PyModule_AddObject(m, "SOURCES", src) < 0) return NULL;',
             f'    if (PyModule_AddStringConstant(m, "KEY", "{key}") < 0) return NULL;',
             "    return m;", "}"]
    parts.append("\n".join(init) + "\n")
    return "\n".join(parts), "\n".join(cold)


# ------------------------------------------------------------------ compiling
def _toolchain() -> tuple[list[str], list[str]]:
    """(compile command, link command) as distutils would make them: the
    interpreter's CC, CFLAGS, CCSHARED and LDSHARED (sysconfig), ``$CC`` and
    ``$LDSHARED`` overriding them."""
    cfg = sysconfig.get_config_var
    cc0 = cfg("CC") or "cc"
    cc = os.environ.get("CC", cc0)
    ldshared = os.environ.get("LDSHARED") or cfg("LDSHARED") or f"{cc0} -shared"
    if "LDSHARED" not in os.environ and "CC" in os.environ and ldshared.startswith(cc0):
        ldshared = cc + ldshared[len(cc0):]
    flags = shlex.split(cfg("CFLAGS") or "") + shlex.split(cfg("CCSHARED") or "") + list(CFLAGS)
    includes = ["-I", sysconfig.get_paths()["include"], "-I", _numpy_include(), "-I", str(RUNTIME_DIR)]
    return shlex.split(cc) + flags + includes, shlex.split(ldshared)


def compile_module(model: Model, name: str, out_dir: str | os.PathLike, label: str = "a model",
                   keep_source: bool = False) -> Path:
    """Generate and compile model's kernels into ``out_dir/<name><EXT_SUFFIX>``
    (with the generated ``<name>.c`` beside it if ``keep_source``); its path.

    Raises OSError (no compiler) or subprocess.CalledProcessError (a failed
    compile, its output in the message) and leaves no partial module."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    key = model_key(model)
    compile_cmd, link_cmd = _toolchain()
    target = out_dir / f"{name}{sysconfig.get_config_var('EXT_SUFFIX')}"
    with tempfile.TemporaryDirectory(prefix=f".{name}-", dir=out_dir) as tmp:
        gen, gen_cold = Path(tmp) / f"{name}.c", Path(tmp) / f"{name}_cold.c"
        main, cold = c_module_sources(model, name, key, label)
        gen.write_text(main)
        gen_cold.write_text(cold)
        units = [(gen, ()), (gen_cold, COLD_CFLAGS)] + [(RUNTIME_DIR / s, ()) for s in RUNTIME_SOURCES]
        objects = [str(Path(tmp) / f"{src.stem}.o") for src, _ in units]
        _run_all([compile_cmd + list(extra) + ["-c", str(src), "-o", obj]
                  for (src, extra), obj in zip(units, objects)])
        so = Path(tmp) / target.name
        _run(link_cmd + objects + ["-o", str(so)])
        if keep_source:
            os.replace(gen, out_dir / gen.name)
            os.replace(gen_cold, out_dir / gen_cold.name)
        os.replace(so, target)
    return target


def _run(cmd: list[str]) -> None:
    _run_all([cmd])


def _run_all(cmds: list[list[str]]) -> None:
    """Run the commands at once (the translation units compile in parallel); the
    first failure as a CalledProcessError with its output, after all have ended."""
    procs = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True) for c in cmds]
    outs = [p.communicate()[0] for p in procs]
    for cmd, p, out in zip(cmds, procs, outs):
        if p.returncode != 0:
            raise subprocess.CalledProcessError(p.returncode, cmd, out)


# -------------------------------------------------------------------- the cache
def cache_root() -> Path:
    """Where compiled kernels are cached: $RRP3_KERNEL_CACHE, else
    $XDG_CACHE_HOME/rrp3/kernels, else ~/.cache/rrp3/kernels."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rrp3" / "kernels"


def _module_file(key: str) -> str:
    return f"_k_{key}{sysconfig.get_config_var('EXT_SUFFIX')}"


def _cached_path(key: str) -> Path:
    return cache_root() / key / _module_file(key)


def _shipped_path(key: str) -> Path:
    return PACKAGE_DIR / SHIPPED_DIR / _module_file(key)


def build_shipped(model: Model, out_dir: str | os.PathLike, label: str = "a model") -> Path:
    """A shipped robot's module ``out_dir/_k_<key><EXT_SUFFIX>`` (setup.py, into the
    package's :data:`SHIPPED_DIR`), so that the installed package finds it by the
    model's key with no compiler and no cache: a copy of the cached module of that
    key when there is one, else built into the cache first (:func:`compiled`'s
    build: a reinstall with the same model and generator compiles nothing), or,
    if the cache cannot be written, compiled straight into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    key = model_key(model)
    target = out_dir / _module_file(key)
    cached = _cached_path(key)
    if not cached.exists():
        try:
            cache_root().mkdir(parents=True, exist_ok=True)
            writable = os.access(cache_root(), os.W_OK)
        except OSError:
            writable = False
        if not writable:
            return compile_module(model, f"_k_{key}", out_dir, label=label)
        cached = _build_into_cache(model, key)
    tmp = out_dir / f".{target.name}.tmp"
    shutil.copyfile(cached, tmp)
    os.replace(tmp, target)
    return target


def _build_into_cache(model: Model, key: str) -> Path:
    """Compile into a fresh directory beside the entries, then rename it to
    <key> in one step; if another process got there first, keep theirs."""
    root = cache_root()
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".build-{key}-", dir=root))
    try:
        compile_module(model, f"_k_{key}", tmp, label=f"the model of key {key}", keep_source=True)
        try:
            os.rename(tmp, root / key)
        except OSError:
            if not _cached_path(key).exists():      # not a lost race: a real failure
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return _cached_path(key)


def _load(path: Path, name: str) -> ModuleType:
    loader = importlib.machinery.ExtensionFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, path, loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


# ------------------------------------------------------------------ loading
@functools.lru_cache(maxsize=1)
def _shipped() -> ModuleType | None:
    try:
        return importlib.import_module(f"{__package__}.{SHIPPED}")
    except ImportError:
        return None


_modules: dict[str, ModuleType | None] = {}      # key -> its module, or None (a build failed)


def compiled(model: Model, build: bool = True) -> ModuleType | None:
    """The compiled kernel module of model: shipped, cached, or (``build``)
    built into the cache now; None if there is none (then a warning was
    logged if a build failed)."""
    key = model_key(model)
    if key in _modules:
        return _modules[key]
    shipped = _shipped()
    if shipped is not None and getattr(shipped, "KEY", None) == key:
        _modules[key] = shipped
        return shipped
    path = _shipped_path(key)
    if not path.exists():
        path = _cached_path(key)
    if not path.exists():
        if not build:
            return None
        try:
            path = _build_into_cache(model, key)
        except (OSError, subprocess.CalledProcessError) as e:
            log.warning("could not build the C kernels of %s (key %s) in %s: %s; running them on the "
                        "tape interpreter or as generated Python instead (the same numbers, slower)",
                        _label(model), key, cache_root(), _reason(e))
            _modules[key] = None
            return None
    try:
        module = _load(path, f"rrp3_description._k_{key}")
    except ImportError as e:
        log.warning("could not load the cached C kernels %s: %s; running them on the tape "
                    "interpreter or as generated Python instead", path, e)
        module = None
    _modules[key] = module
    return module


def _label(model: Model) -> str:
    return f"a {model.n}-joint model"


def _reason(e: BaseException) -> str:
    """One line on why a build failed: the command and its last line of output."""
    if isinstance(e, subprocess.CalledProcessError):
        lines = (e.output or "").strip().splitlines()
        return f"{e.cmd[0]} exited with status {e.returncode}" + (f": {lines[-1]}" if lines else "")
    return str(e)


def _runtime() -> ModuleType | None:
    """A loaded module with the tape interpreter (every generated module has it)."""
    shipped = _shipped()
    if shipped is not None:
        return shipped
    return next((m for m in _modules.values() if m is not None), None)


def c_twin(model: Model, name: str, source: str, build: bool = True,
           prefix: str = "") -> Callable[..., tuple] | None:
    """The compiled C function of kernel ``name`` whose Python twin's source is
    ``source``: from model's own module, else from the shipped one when the
    kernel does not depend on what differs (the regressor of a payload copy).
    ``prefix="a_"``: its array entry point instead (see :func:`array_kernel`)."""
    for module in (compiled(model, build), _shipped()):
        if module is not None and module.SOURCES.get(name) == source:
            return getattr(module, prefix + name)
    return None


def tape_kernel(t: Traced) -> Callable[..., tuple] | None:
    """Kernel t (one state) run by the C runtime's tape interpreter: the
    generated Python's operations in C, its results bit for bit (tested);
    None if no module with the runtime is loaded."""
    runtime = _runtime()
    if runtime is None:
        return None
    fn = functools.partial(runtime.tape, *tape_program(t))
    fn.source = emit(t)
    return fn


@functools.lru_cache(maxsize=512)
def _traced(m: Model, name: str, wrench: int | None) -> tuple[Traced, str]:
    """Kernel ``name`` traced on m, and its generated Python (one state)."""
    t = trace_kernel(m, name, wrench)
    return t, emit(t)


@functools.lru_cache(maxsize=512)
def specialised(m: Model, name: str, wrench: int | None = None, vector: bool = False,
                build: bool = True) -> Callable[..., tuple]:
    """The generated kernel ``name`` for model m: ``fn(*groups) -> tuple`` of output components.

    One state: its compiled C twin (see :func:`compiled`; ``build``: compile
    model's module now if it is neither shipped nor cached), else the same
    operations on the tape interpreter, else the generated Python; the
    results are the same bit for bit. Arrays of states: the generated numpy
    code. Cached per (model, kernel, wrench, variant): robots with equal
    models share it.
    """
    t, source = _traced(m, name, wrench)
    if not vector:
        fast = c_twin(m, t.name, source, build) or tape_kernel(t)
        if fast is not None:
            return fast
    return compile_kernel(t, vector)


@functools.lru_cache(maxsize=512)
def array_kernel(m: Model, name: str, wrench: int | None = None,
                 build: bool = True) -> Callable[..., object] | None:
    """The array entry point of model m's compiled kernel ``name``: ``fn(*groups)``
    of numpy float64 arrays (one state: 1-D, C-contiguous, each of its group's
    size) returning a new float64 array of the kernel's shape
    (:data:`.kernels.KERNELS`), or None for any other argument (then the caller
    takes its general path). The same C body as the tuple function
    :func:`specialised` returns, so the same floats bit for bit. None when the
    model has no compiled module (no compiler; a per-run copy not cached): the
    tape and the generated Python have no array entry point."""
    t, source = _traced(m, name, wrench)
    return c_twin(m, t.name, source, build, prefix="a_")
