"""Launch files: right for a real Jazzy, checked as far as this machine allows."""
import ast
import importlib.util
import re
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1]
SRC = PKG.parent
LAUNCH = sorted((PKG / 'launch').glob('*.launch.py'))


def console_scripts(package: str) -> set:
    text = (SRC / package / 'setup.py').read_text()
    return set(re.findall(r"'([\w-]+) = [\w.]+:\w+'", text))


def node_calls(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == 'Node':
            kw = {k.arg: k.value for k in node.keywords}
            yield kw['package'].value, kw['executable'].value


def test_launch_files_start_executables_that_exist():
    assert {p.name for p in LAUNCH} == {'sim.launch.py', 'experiment.launch.py'}
    seen = set()
    for path in LAUNCH:
        for package, exe in node_calls(path):
            seen.add((package, exe))
            if package.startswith('rrp3_'):
                assert exe in console_scripts(package), (path.name, package, exe)
    assert ('rrp3_sim', 'simulator') in seen and ('rrp3_controllers', 'controller') in seen
    assert ('rrp3_sim', 'recorder') in seen
    assert ('robot_state_publisher', 'robot_state_publisher') in seen


def test_launch_arguments_are_the_documented_ones():
    text = (PKG / 'launch' / 'experiment.launch.py').read_text()
    args = set(re.findall(r"DeclareLaunchArgument\('(\w+)'", text))
    assert {'controller', 'params_file', 'use_sim_time', 'rviz'} <= args
    readme = (SRC.parent / 'README.md').read_text()
    for a in args:
        assert f'{a}:=' in readme, a


def test_launch_files_load_with_launch_ros():
    pytest.importorskip(
        'launch_ros', reason='launch_ros is not installable from PyPI on this machine; '
        'the launch files load only in a real ROS 2 Jazzy (e.g. the Docker image)')
    from launch import LaunchDescription
    from launch_ros.actions import Node
    for path in LAUNCH:
        spec = importlib.util.spec_from_file_location(path.stem.replace('.', '_'), path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        ld = mod.generate_launch_description()
        assert isinstance(ld, LaunchDescription)
        assert any(isinstance(e, Node) for e in ld.entities)
