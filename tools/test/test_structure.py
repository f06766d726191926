"""The structure of the source tree, checked from the sources:

* no import circles among a package's modules (imports inside functions
  count: a circle hidden behind a lazy import is still a circle);
* the packages depend one way: rrp3_description (the model) <- rrp3_ros (the
  shared ROS layer) <- rrp3_controllers <- rrp3_sim;
* no library module imports a node module, and rrp3_sim takes only the
  controllers' library (laws, core, settings, trajectory), not their node;
* only the ROS-facing modules import rclpy or message packages;
* no name-mangled private attribute of another library (``obj._Class__x``);
* no generated file tracked by git.

Self-contained (standard library and pytest only) so that it can check any
package of the workspace: add its directory to PACKAGE_DIRS. Lazy imports of
other distributions (rclpy, optional dependencies) are not edges of the graph,
which holds only a package's own modules; imports under ``if TYPE_CHECKING:``
are not run and do not count.
"""
from __future__ import annotations

import ast
import fnmatch
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
#: The Python packages (directories with __init__.py), in the order they may
#: depend on each other: each imports only those before it.
LAYERS = ["rrp3_description", "rrp3_ros", "rrp3_controllers", "rrp3_sim"]
PACKAGE_DIRS = [REPO / "src" / name / name for name in LAYERS]
#: The node modules (what `ros2 run` starts): no other module imports them.
NODE_MODULES = ("rrp3_controllers.node", "rrp3_sim.nodes")
#: What rrp3_sim may take from rrp3_controllers: the library, not the node.
CONTROLLER_LIBRARY = ("rrp3_controllers", "rrp3_controllers.laws", "rrp3_controllers.core",
                      "rrp3_controllers.settings", "rrp3_controllers.trajectory")
#: The ROS-facing modules: the only ones that import rclpy or message packages.
ROS_MODULES = ("rrp3_ros.background", "rrp3_ros.lifecycle", "rrp3_ros.messages", "rrp3_ros.naming",
               "rrp3_ros.parameters", "rrp3_ros.publishing", "rrp3_ros.spin", "rrp3_controllers.node",
               "rrp3_sim.nodes", "rrp3_sim.experiment")
ROS_DISTRIBUTIONS = ("rclpy", "rcl_interfaces", "rosgraph_msgs", "sensor_msgs", "std_msgs",
                     "geometry_msgs", "trajectory_msgs", "rrp3_msgs", "builtin_interfaces")
#: Files that the build generates: never tracked (git ls-files).
GENERATED = [
    "src/rrp3_description/rrp3_description/_ckernels*.c",
    "src/rrp3_description/urdf/rrp3.urdf",   # the packaged robot's (other URDFs there are shipped arms)
    "*.so",
    "*.o",
    "*.pyc",
]


def _modules(package_dir: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package (subpackages included)."""
    root = package_dir.parent
    out = {}
    for f in sorted(package_dir.rglob("*.py")):
        parts = list(f.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = f
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST):
    """The Import and ImportFrom nodes anywhere in tree (functions too), not under TYPE_CHECKING."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        stack.extend(ast.iter_child_nodes(node))


def import_graph(package_dir: Path) -> dict[str, set[str]]:
    """Module -> the modules of the same package it imports, at module level or
    inside functions. ``from .a import b`` is an edge to module ``a.b`` if that
    is a module, else to ``a``; the parent packages' __init__ that Python runs
    on the way are not edges (every module would then reach __init__)."""
    mods = _modules(package_dir)
    top = package_dir.name
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        base = name.split(".") if is_pkg else name.split(".")[:-1]
        for node in _imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                if node.level:
                    anchor = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                    prefix = ".".join(anchor + ([node.module] if node.module else []))
                else:
                    prefix = node.module or ""
                targets = [f"{prefix}.{a.name}" if f"{prefix}.{a.name}" in mods else prefix
                           for a in node.names]
            for t in targets:
                while t and t not in mods and t.startswith(top + "."):
                    t = t.rpartition(".")[0]             # import a.b.c of a module a.b
                if t in mods and t != name:
                    graph[name].add(t)
    return graph


def absolute_imports(package_dir: Path) -> dict[str, set[str]]:
    """Module -> every name it imports (module level or inside functions), as an
    absolute dotted name: ``from .a import b`` in package p gives ``p.a.b``,
    ``from x.y import z`` gives ``x.y.z``, ``import x.y`` gives ``x.y``."""
    mods = _modules(package_dir)
    out: dict[str, set[str]] = {}
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        base = name.split(".") if is_pkg else name.split(".")[:-1]
        names = out.setdefault(name, set())
        for node in _imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names.update(a.name for a in node.names)
                continue
            if node.level:
                anchor = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                prefix = ".".join(anchor + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            names.update(f"{prefix}.{a.name}" for a in node.names)
    return out


def _within(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def _all_imports():
    for d in PACKAGE_DIRS:
        for module, names in absolute_imports(d).items():
            yield d.name, module, names


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles: the strongly connected components of more than one
    module (Tarjan), each sorted, in sorted order."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def _path_within(graph: dict[str, set[str]], comp: list[str]) -> str:
    """One circle of the component, for the message: a -> b -> ... -> a."""
    start, members = comp[0], set(comp)
    path, seen = [start], {start}
    while True:
        nxt = sorted(w for w in graph[path[-1]] if w in members)
        back = [w for w in nxt if w == start]
        if back and len(path) > 1:
            return " -> ".join(path + [start])
        fresh = [w for w in nxt if w not in seen]
        if not fresh:
            return " -> ".join(path) + " -> ..."
        path.append(fresh[0])
        seen.add(fresh[0])


@pytest.mark.parametrize("package_dir", PACKAGE_DIRS, ids=lambda p: p.name)
def test_no_import_circles(package_dir):
    graph = import_graph(package_dir)
    assert len(graph) > 1 and any(graph.values()), f"{package_dir}: no modules or no imports found"
    found = cycles(graph)
    assert not found, "import circles (counting imports inside functions): " + "; ".join(
        _path_within(graph, c) for c in found)


def test_the_packages_depend_one_way():
    wrong = []
    for package, module, names in _all_imports():
        later = LAYERS[LAYERS.index(package) + 1:]
        wrong += [f"{module} imports {n}" for n in sorted(names) if _within(n, later)]
    assert not wrong, "imports against the layers " + " <- ".join(LAYERS) + ": " + "; ".join(wrong)


def test_no_library_module_imports_a_node_module():
    wrong = [f"{module} imports {n}" for _, module, names in _all_imports()
             if not _within(module, NODE_MODULES)
             for n in sorted(names) if _within(n, NODE_MODULES)]
    assert not wrong, "node modules imported by the library: " + "; ".join(wrong)


def test_rrp3_sim_takes_only_the_controllers_library():
    modules = _modules(REPO / "src" / "rrp3_controllers" / "rrp3_controllers")

    def module_of(name: str) -> str:      # rrp3_controllers.laws.LAWS -> rrp3_controllers.laws
        while name not in modules and "." in name:
            name = name.rpartition(".")[0]
        return name
    wrong = [f"{module} imports {n}" for package, module, names in _all_imports()
             if package == "rrp3_sim" for n in sorted(names)
             if _within(n, ["rrp3_controllers"]) and not (
                 module_of(n) in CONTROLLER_LIBRARY or _within(module_of(n), ["rrp3_controllers.laws"]))]
    assert not wrong, "rrp3_sim reaches past the controllers' library: " + "; ".join(wrong)


def test_only_the_ros_facing_modules_import_rclpy_or_messages():
    wrong = [f"{module} imports {n}" for _, module, names in _all_imports()
             if not _within(module, ROS_MODULES)
             for n in sorted(names) if _within(n.split(".")[0], ROS_DISTRIBUTIONS)]
    assert not wrong, "ROS imports outside the ROS-facing modules: " + "; ".join(wrong)


#: obj._Class__name: Python's name mangling, read from outside the class.
MANGLED = re.compile(r"\._[A-Za-z][A-Za-z0-9]*__[A-Za-z_]")


def test_no_name_mangled_private_attribute_anywhere():
    files = [f for top in ("src", "bench", "tools") for f in (REPO / top).rglob("*.py")
             if "node_modules" not in f.parts]
    assert len(files) > 50
    wrong = [f"{f.relative_to(REPO)}:{i}: {line.strip()}" for f in files
             for i, line in enumerate(f.read_text().splitlines(), 1) if MANGLED.search(line)
             and "MANGLED" not in line and "_Class__" not in line]
    assert not wrong, "name-mangled private attributes: " + "; ".join(wrong)


def test_the_structure_checks_can_fail(tmp_path):
    """The resolver sees relative, absolute and function-level imports as the checks read them."""
    pkg = tmp_path / "rrp3_ros"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from rrp3_sim.nodes import simulator\n"
                              "    import rclpy.node\nfrom . import b\n")
    (pkg / "b.py").write_text("x = 1\n")
    names = absolute_imports(pkg)["rrp3_ros.a"]
    assert names == {"rrp3_sim.nodes.simulator", "rclpy.node", "rrp3_ros.b"}
    assert _within("rrp3_sim.nodes.simulator", NODE_MODULES)
    assert _within("rrp3_sim.nodes.simulator", LAYERS[2:])
    assert MANGLED.search("w._Writer__chunk_builder") and not MANGLED.search("self.__x, a.__len__()")


def test_the_checker_finds_circles(tmp_path):
    """A circle through a function-level import, and one through `from . import x`, are found."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("from .b import g\n\ndef f():\n    return g()\n")
    (pkg / "b.py").write_text("import os\n\ndef g():\n    from .c import h\n    return h()\n")
    (pkg / "c.py").write_text("from pkg import a\nfrom typing import TYPE_CHECKING\n"
                              "if TYPE_CHECKING:\n    from .d import x\n\ndef h():\n    return 1\n")
    (pkg / "d.py").write_text("from .c import h\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "e.py").write_text("from .. import d\nfrom ..sub import f\n")
    (pkg / "sub" / "f.py").write_text("from .e import *\n")
    graph = import_graph(pkg)
    assert graph["pkg"] == {"pkg.a"} and graph["pkg.b"] == {"pkg.c"} and graph["pkg.c"] == {"pkg.a"}
    assert graph["pkg.sub.e"] == {"pkg.d", "pkg.sub.f"} and graph["pkg.sub.f"] == {"pkg.sub.e"}
    assert cycles(graph) == [["pkg.a", "pkg.b", "pkg.c"], ["pkg.sub.e", "pkg.sub.f"]]
    assert _path_within(graph, ["pkg.a", "pkg.b", "pkg.c"]) == "pkg.a -> pkg.b -> pkg.c -> pkg.a"


def _tracked_files() -> list[str] | None:
    """git ls-files of the repository, or None when this is not a git checkout."""
    try:
        r = subprocess.run(["git", "-C", str(REPO), "ls-files"], capture_output=True, text=True,
                           timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return r.stdout.splitlines() if r.returncode == 0 else None


def test_no_generated_file_is_tracked():
    files = _tracked_files()
    if files is None:
        pytest.skip("not a git checkout: nothing is tracked")
    assert "src/rrp3_description/config/robot.yaml" in files       # the listing is the repository's
    tracked = sorted(f for f in files if any(fnmatch.fnmatch(f, g) for g in GENERATED))
    assert not tracked, f"generated files tracked by git (the build makes them): {tracked}"
