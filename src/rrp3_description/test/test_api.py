"""The public API, the packaged-YAML lookup and the no-ROS rule."""
from __future__ import annotations

import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import rrp3_description
from rrp3_description import load_robot, paths

PKG = Path(__file__).resolve().parents[1]


def test_public_names():
    for name in ("load_robot", "UnreachableError", "RobotDescriptionError", "damped_least_squares", "Robot"):
        assert name in rrp3_description.__all__ and hasattr(rrp3_description, name)
    assert issubclass(rrp3_description.UnreachableError, ValueError)
    assert issubclass(rrp3_description.RobotDescriptionError, ValueError)


def test_robot_attributes(robot):
    assert robot.joint_names == ("joint1", "joint2", "joint3")
    np.testing.assert_allclose(robot.lower, [-np.pi, -0.3, -np.pi])
    np.testing.assert_allclose(robot.upper, [np.pi, 0.0, np.pi])
    np.testing.assert_allclose(robot.effort_limit, [60.0, 100.0, 30.0])
    np.testing.assert_allclose(robot.velocity_limit, [10.0, 2.0, 10.0])
    for a in (robot.lower, robot.upper, robot.effort_limit, robot.velocity_limit):
        assert a.shape == (3,) and not a.flags.writeable
    for method in ("fk", "frames", "ee_position", "ik", "jacobian", "analytical_jacobian", "jacobian_dot",
                   "analytical_jacobian_dot", "zyz", "mass_matrix", "coriolis_matrix", "gravity", "friction",
                   "kinetic_energy", "potential_energy", "total_energy", "inverse_dynamics", "forward_dynamics"):
        assert callable(getattr(robot, method))


def test_load_robot_default_is_the_packaged_yaml(robot):
    assert Path(robot.params.source) == paths.packaged_robot_yaml()
    assert load_robot(PKG / "config" / "robot.yaml").params.source.endswith("robot.yaml")


def _share(root: Path) -> Path:
    d = root / "config"
    d.mkdir(parents=True)
    (d / "robot.yaml").write_text((PKG / "config" / "robot.yaml").read_text())
    return d / "robot.yaml"


def test_lookup_order(tmp_path, monkeypatch):
    """ament share directory, then <sys.prefix>/share/rrp3_description, then the source tree."""
    ament = _share(tmp_path / "ament" / "share" / "rrp3_description")
    prefix = _share(tmp_path / "prefix" / "share" / "rrp3_description")
    source = _share(tmp_path / "src" / "rrp3_description")
    fake_ament = types.ModuleType("ament_index_python.packages")
    fake_ament.get_package_share_directory = lambda name: str(ament.parents[1])
    monkeypatch.setitem(sys.modules, "ament_index_python", types.ModuleType("ament_index_python"))
    monkeypatch.setitem(sys.modules, "ament_index_python.packages", fake_ament)
    monkeypatch.setattr(sys, "prefix", str(tmp_path / "prefix"))
    pkg = sys.modules["rrp3_description"]
    monkeypatch.setattr(pkg, "__file__", str(source.parents[1] / "rrp3_description" / "__init__.py"))
    assert paths.packaged_robot_yaml() == ament
    ament.unlink()
    assert paths.packaged_robot_yaml() == prefix
    monkeypatch.setitem(sys.modules, "ament_index_python.packages", None)      # not importable
    assert paths.packaged_robot_yaml() == prefix
    prefix.unlink()
    assert paths.packaged_robot_yaml() == source
    source.unlink()
    with pytest.raises(FileNotFoundError, match="looked in"):
        paths.packaged_robot_yaml()


def test_library_does_not_import_rclpy():
    code = "import sys, rrp3_description; rrp3_description.load_robot(); assert 'rclpy' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, env={"PYTHONPATH": str(PKG), "PATH": "/usr/bin:/bin"})
    for f in (PKG / "rrp3_description").glob("*.py"):
        assert "import rclpy" not in f.read_text(), f


def test_model_report_matches_the_report(capsys):
    from rrp3_description.model_report import main
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "DIFFERS" not in out and out.count(" ok") == 5
    assert "4.6117, -15.9957, 3.2947" in out


def test_with_friction_changes_only_friction(robot):
    import numpy as np
    r = robot.with_friction(viscous=[1.0, 2.0, 3.0])
    q, qd = np.array([0.1, -0.1, 0.2]), np.array([0.5, -1.0, 2.0])
    np.testing.assert_allclose(r.friction(qd), [0.5, -2.0, 6.0])
    np.testing.assert_allclose(r.mass_matrix(q), robot.mass_matrix(q))
    tau = np.zeros(3)
    np.testing.assert_allclose(r.inverse_dynamics(q, qd, tau) - robot.inverse_dynamics(q, qd, tau),
                               [0.5, -2.0, 6.0], atol=1e-12)
    with pytest.raises(ValueError, match="viscous"):
        robot.with_friction(viscous=[1.0, -2.0, 3.0])
