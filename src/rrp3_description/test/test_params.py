"""The loader: the packaged file, immutability, the angle grammar, and clear errors."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rrp3_description import RobotDescriptionError, load_params, load_robot
from rrp3_description.angles import parse_angle


def test_packaged_file_loads_the_card_values():
    p = load_params(load_robot().params.source)
    assert [j.name for j in p.joints] == ["joint1", "joint2", "joint3"]
    assert [j.type for j in p.joints] == ["revolute", "prismatic", "revolute"]
    assert p.joints[0].dh.alpha == pytest.approx(math.pi / 2)
    assert p.joints[2].dh.theta == pytest.approx(-math.pi / 2)
    assert p.joints[0].limits.lower == pytest.approx(-math.pi)
    np.testing.assert_array_equal(p.gravity, [0.0, 0.0, -9.81])
    assert p.joints[1].link.inertia.ixx == 0.01515


def test_params_are_frozen_and_arrays_read_only():
    p = load_robot().params
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.name = "x"
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.joints[0].link.mass = 1.0
    with pytest.raises(ValueError):
        p.gravity[2] = 0.0
    with pytest.raises(ValueError):
        p.joints[0].link.com[0] = 0.0
    assert isinstance(p.joints, tuple)


@pytest.mark.parametrize("text, value", [
    ("pi", math.pi), ("-pi", -math.pi), ("pi/2", math.pi / 2), ("-pi/2", -math.pi / 2),
    ("3*pi/4", 3 * math.pi / 4), (" 2 * pi ", 2 * math.pi), ("+pi/3", math.pi / 3), (0.5, 0.5), (-1, -1.0),
])
def test_angle_grammar_accepts(text, value):
    assert parse_angle(text) == pytest.approx(value, abs=1e-15)


@pytest.mark.parametrize("text", ["PI", "pi*2", "2pi", "pi/0", "pi/2.5", "__import__('os')", "1+pi", "0.5", "", "e", True, None])
def test_angle_grammar_rejects(text):
    with pytest.raises(ValueError):
        parse_angle(text)


def _set(data, path, value):
    """Set (or delete, value=DELETE) the element at a dotted path like 'joints[1].link.mass'."""
    keys = []
    for part in path.split("."):
        if "[" in part:
            name, idx = part[:-1].split("[")
            keys += [name, int(idx)]
        else:
            keys.append(part)
    node = data
    for k in keys[:-1]:
        node = node[k]
    if value is DELETE:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value


DELETE = object()
NOT_PD = {"ixx": 0.1, "iyy": 0.1, "izz": 0.1, "ixy": 0.2, "ixz": 0.0, "iyz": 0.0}
TRIANGLE = {"ixx": 0.01, "iyy": 0.01, "izz": 0.05, "ixy": 0.0, "ixz": 0.0, "iyz": 0.0}


@pytest.mark.parametrize("field, value, reported, expected", [
    ("joints[1].link.mass", -2.0, "joints[1].link.mass", "positive"),
    ("joints[0].link.mass", 0.0, "joints[0].link.mass", "positive"),
    ("joints[2].link.inertia", NOT_PD, "joints[2].link.inertia", "positive definite"),
    ("joints[1].link.inertia", TRIANGLE, "joints[1].link.inertia", "triangle inequality"),
    ("joints[0].link.com", [0.1, 0.0], "joints[0].link.com", "3 numbers"),
    ("gravity", [0.0, -9.81], "gravity", "3 numbers"),
    ("joints[1].limits.lower", 0.5, "joints[1].limits.lower", "lower <= upper"),
    ("joints[0].dh.alpha", "pi|2", "joints[0].dh.alpha", "an angle"),
    ("joints[2].limits.upper", "two pi", "joints[2].limits.upper", "an angle"),
    ("joints[1].link.mass", DELETE, "joints[1].link.mass", "missing"),
    ("ee_dh", DELETE, "ee_dh", "missing"),
    ("joints[0].type", "spherical", "joints[0].type", "'revolute' or 'prismatic'"),
    ("joints[0].limits.effort", 0.0, "joints[0].limits.effort", "positive"),
    ("joints[2].limits.velocity", -1.0, "joints[2].limits.velocity", "positive"),
    ("joints[1].friction.viscous", -0.1, "joints[1].friction.viscous", "non-negative"),
    ("joints[2].motor.rotor_inertia", -1e-5, "joints[2].motor.rotor_inertia", "non-negative"),
    ("joints[0].motor.gear_ratio", -3.0, "joints[0].motor.gear_ratio", "non-negative"),
    ("joints[0].link.com", [0.1, float("nan"), 0.0], "joints[0].link.com[1]", "finite"),
    ("base_dh.d", float("inf"), "base_dh.d", "finite"),
    ("joints[1].link.mass", "2 kg", "joints[1].link.mass", "a number"),
    ("joints[0].dh.alfa", 0.0, "joints[0].dh.alfa", "no such key"),
    ("joints[1].name", "joint1", "joints[1].name", "unique"),
])
def test_bad_yaml_names_file_field_and_expectation(packaged_data, write_yaml, field, value, reported, expected):
    data = packaged_data
    _set(data, field, value)
    path = write_yaml(data, "bad_robot.yaml")
    with pytest.raises(RobotDescriptionError) as info:
        load_params(path)
    msg = str(info.value)
    assert str(path) in msg
    assert f"{reported}:" in msg
    assert expected in msg
    assert isinstance(info.value, ValueError)


def test_motor_and_friction_blocks_are_optional(packaged_data, write_yaml):
    data = packaged_data
    del data["joints"][0]["motor"]
    del data["joints"][2]["friction"]
    p = load_params(write_yaml(data))
    assert p.joints[0].motor.gear_ratio == 0.0 and p.joints[2].friction.coulomb == 0.0


def test_robot_yaml_parses_to_the_same_tree_with_libyaml_and_pure_python():
    """load_params parses with libyaml when PyYAML has it: the packaged robot
    and every fixture robot give the tree (every float bit for bit) that the
    pure-Python loader gives."""
    from pathlib import Path

    import yaml
    from rrp3_description import params as P
    from rrp3_description.paths import packaged_robot_yaml
    assert P.YAML_LOADER is getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    files = [packaged_robot_yaml(), *sorted((Path(__file__).parent / "fixtures").glob("*.yaml"))]
    assert len(files) == 3
    for f in files:
        text = f.read_text(encoding="utf-8")
        pure = yaml.load(text, Loader=yaml.SafeLoader)
        assert isinstance(pure, dict) and pure["joints"], f
        assert repr(yaml.load(text, Loader=P.YAML_LOADER)) == repr(pure), f


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(RobotDescriptionError, match="cannot read"):
        load_params(tmp_path / "absent.yaml")
    bad = tmp_path / "broken.yaml"
    bad.write_text("joints: [\n")
    with pytest.raises(RobotDescriptionError, match="broken.yaml: not valid YAML"):
        load_params(bad)
    bad.write_text("- just\n- a list\n")
    with pytest.raises(RobotDescriptionError, match="a mapping"):
        load_params(bad)
