"""The isolation every rrp3 run gets by default (processes.isolated_env), and
how the suite's executables are found (processes.executable)."""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from rrp3_sim.processes import executable, isolated_env, lease_domain

NS = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def test_defaults_are_a_free_domain_localhost_discovery_and_the_packaged_profile():
    env, lease = isolated_env({'PATH': '/usr/bin'})
    try:
        other, other_lease = isolated_env({})
        try:   # two concurrent runs never share a domain
            assert other['ROS_DOMAIN_ID'] != env['ROS_DOMAIN_ID']
        finally:
            other_lease.release()
        assert 0 < int(env['ROS_DOMAIN_ID']) <= 101
        assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
        profile = Path(env['FASTRTPS_DEFAULT_PROFILES_FILE'])
        writer = ET.parse(profile).getroot().find('f:profiles/f:data_writer', NS)
        assert writer.get('is_default_profile') == 'true'
        hb = writer.find('f:times/f:heartbeatPeriod', NS)
        period = int(hb.find('f:sec', NS).text) + int(hb.find('f:nanosec', NS).text) * 1e-9
        assert period == 0.05
        part = ET.parse(profile).getroot().find('f:profiles/f:participant', NS)
        assert part.get('is_default_profile') == 'true'
        la = part.find('f:rtps/f:builtin/f:discovery_config/f:leaseAnnouncement', NS)
        assert int(la.find('f:sec', NS).text) + int(la.find('f:nanosec', NS).text) * 1e-9 == 0.25
        # Fast DDS itself takes the file: a node made with it says nothing of it.
        made = subprocess.run(
            [sys.executable, '-c', 'import rclpy; rclpy.init(); n = rclpy.create_node("p"); '
             'n.destroy_node(); rclpy.shutdown(); print("made")'],
            env={**os.environ, **env}, capture_output=True, text=True, timeout=60)
        assert made.stdout.strip() == 'made' and made.returncode == 0, made.stderr
        assert 'xml' not in made.stderr.lower() and 'error' not in made.stderr.lower(), made.stderr
    finally:
        lease.release()


def test_the_callers_choices_are_kept():
    mine = {'ROS_DOMAIN_ID': '42', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET',
            'FASTRTPS_DEFAULT_PROFILES_FILE': '/etc/my_profile.xml'}
    env, lease = isolated_env(dict(mine))
    assert lease is None
    assert {k: env[k] for k in mine} == mine
    env, lease = isolated_env({'ROS_DOMAIN_ID': '42', 'FASTDDS_DEFAULT_PROFILES_FILE': '/etc/p.xml'})
    assert 'FASTRTPS_DEFAULT_PROFILES_FILE' not in env


def test_a_released_domain_is_handed_out_again():
    with lease_domain(range(7, 5, -1)) as a:
        with lease_domain(range(7, 5, -1)) as b:
            assert (a.domain_id, b.domain_id) == (7, 6)
    with lease_domain(range(7, 5, -1)) as c:
        assert c.domain_id == 7


def _fake_colcon_prefix(root: Path, package: str, name: str) -> Path:
    """A colcon install's layout of one package: its ament index marker and lib/<pkg>/<exe>."""
    (root / 'share/ament_index/resource_index/packages').mkdir(parents=True)
    (root / 'share/ament_index/resource_index/packages' / package).write_text('')
    exe = root / 'lib' / package / name
    exe.parent.mkdir(parents=True)
    exe.write_text('#!/bin/sh\n')
    exe.chmod(0o755)
    return exe


def test_executables_are_found_in_a_colcon_install_through_the_ament_index(tmp_path, monkeypatch):
    exe = _fake_colcon_prefix(tmp_path / 'install' / 'rrp3_sim', 'rrp3_sim', 'recorder')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path / 'install' / 'rrp3_sim'))
    monkeypatch.setenv('PATH', '/nonexistent')
    assert executable('recorder') == str(exe)
    # controller lives in rrp3_controllers, which this prefix does not hold:
    # found beside the interpreter (the venv), never through PATH.
    assert executable('controller') == str(Path(sys.executable).parent / 'controller')


def test_without_an_index_the_venv_is_used_and_a_missing_executable_names_where_it_looked(
        monkeypatch, tmp_path):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    assert executable('simulator') == str(Path(sys.executable).parent / 'simulator')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    with pytest.raises(FileNotFoundError, match=r"'no_such_exe'.*looked at: .*no_such_exe"):
        executable('no_such_exe', 'rrp3_sim')
