"""The isolation every rrp3 run gets by default (processes.isolated_env)."""
import xml.etree.ElementTree as ET
from pathlib import Path

from rrp3_sim.processes import isolated_env, lease_domain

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
