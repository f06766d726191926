"""Bags: written with rosbags, read back, and the clear errors."""
import numpy as np
import pytest

from rrp3_sim.bag import BagError, BagWriter, cdr_length, read_bag, typestore


def _joint_state(ts, k, effort=True):
    JS = ts.types['sensor_msgs/msg/JointState']
    Header = ts.types['std_msgs/msg/Header']
    Time = ts.types['builtin_interfaces/msg/Time']
    return JS(Header(Time(k // 1000, (k % 1000) * 1_000_000), ''), ['joint1', 'joint2', 'joint3'],
              np.array([k * 1.0, 2.0, 3.0]), np.zeros(3), np.ones(3) if effort else np.zeros(0))


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_round_trip(tmp_path, storage):
    ts = typestore()
    w = BagWriter(tmp_path / 'b', storage)
    w.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    for k in range(50):
        w.write('/joint_states', k * 1_000_000, ts.serialize_cdr(_joint_state(ts, k), 'sensor_msgs/msg/JointState'))
    w.close()
    bag = read_bag(tmp_path / 'b')
    msgs = bag.topics['/joint_states']
    assert [t for t, _ in msgs] == [k * 1_000_000 for k in range(50)]
    assert [m.position[0] for _, m in msgs] == [float(k) for k in range(50)]


def test_rclpy_padding_is_trimmed(tmp_path):
    """rclpy pads a JointState with an empty effort beyond what rosbags reads."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    m = JointState(name=['a'], position=[1.0], velocity=[2.0])
    raw = serialize_message(m)
    assert cdr_length('sensor_msgs/msg/JointState', raw) < len(raw) - 3
    w = BagWriter(tmp_path / 'b')
    w.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    w.write('/joint_states', 0, raw)
    w.close()
    (t, back), = read_bag(tmp_path / 'b').topics['/joint_states']
    assert list(back.position) == [1.0] and list(back.effort) == []


def test_refuses_to_overwrite(tmp_path):
    (tmp_path / 'b').mkdir()
    with pytest.raises(BagError, match='refusing to overwrite'):
        BagWriter(tmp_path / 'b')
    BagWriter(tmp_path / 'b', overwrite=True).close()


def test_missing_empty_and_corrupt_bags(tmp_path):
    with pytest.raises(BagError, match='no such bag'):
        read_bag(tmp_path / 'nope')
    with pytest.raises(BagError, match='not a rosbag2 bag'):
        read_bag(tmp_path)
    w = BagWriter(tmp_path / 'empty')
    w.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    w.close()
    with pytest.raises(BagError, match='empty'):
        read_bag(tmp_path / 'empty')
    w = BagWriter(tmp_path / 'c')
    w.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
    ts = typestore()
    for k in range(100):
        w.write('/joint_states', k, ts.serialize_cdr(_joint_state(ts, k), 'sensor_msgs/msg/JointState'))
    w.close()
    (f,) = (tmp_path / 'c').glob('*.mcap')
    data = bytearray(f.read_bytes())
    f.write_bytes(bytes(data[:len(data) // 2]))
    with pytest.raises(BagError, match='cannot read the bag'):
        read_bag(tmp_path / 'c')
