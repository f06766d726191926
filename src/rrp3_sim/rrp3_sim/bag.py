"""Writing and reading rosbag2 bags with rosbags (pure Python, no rclpy).

The recorder writes the CDR bytes it receives as they are; the analysis reads
them back. Types come from rosbags' ROS 2 Jazzy typestore, plus rrp3_msgs
registered from its installed .msg files.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Optional

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}

#: The type of each of the suite's topics (the recorder's defaults).
SUITE_TOPICS = {
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/ft_sensor/wrench': 'geometry_msgs/msg/WrenchStamped',
    '/effort_controller/commands': 'std_msgs/msg/Float64MultiArray',
    '/controller/state': 'rrp3_msgs/msg/ControllerState',
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/ee_pose': 'geometry_msgs/msg/PoseStamped',
}


class BagError(RuntimeError):
    """A bag is missing, empty, corrupt or would be overwritten; the message says which."""


_TYPESTORE = None


def typestore():
    """The Jazzy typestore with rrp3_msgs registered (built once)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rrp3_description.resources import share_file
        ts = get_typestore(Stores.ROS2_JAZZY)
        types = {}
        for name in ('ControllerState',):
            text = share_file('rrp3_msgs', 'msg', f'{name}.msg').read_text()
            types.update(get_types_from_msg(text, f'rrp3_msgs/msg/{name}'))
        ts.register(types)
        _TYPESTORE = ts
    return _TYPESTORE


def cdr_length(typename: str, raw: bytes) -> int:
    """The length of the CDR message in raw, without trailing padding.

    rclpy pads some messages (a JointState with an empty effort, say) beyond
    what rosbags accepts on reading ("CDR message size mismatch").
    """
    ts = typestore()
    md = ts.get_msgdef(typename)
    _, pos = md.deserialize_cdr_le(memoryview(raw)[4:], 0, md.cls, ts)
    return 4 + pos


@dataclass
class BagWriter:
    """A rosbag2 bag being written: one connection per topic, counts per topic."""

    path: Path
    storage: str = 'mcap'
    overwrite: bool = False
    written: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        if self.storage not in STORAGES:
            raise BagError(f'storage must be one of {", ".join(STORAGES)}, got {self.storage!r}')
        if self.path.exists():
            if not self.overwrite:
                raise BagError(f'{self.path} exists; refusing to overwrite it '
                               '(pass overwrite:=true, or choose another path)')
            import shutil
            shutil.rmtree(self.path) if self.path.is_dir() else self.path.unlink()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[self.storage])
        self._writer.open()
        self._conns: dict = {}
        self._trim: dict = {}

    def add_topic(self, topic: str, typename: str) -> None:
        self._conns[topic] = self._writer.add_connection(topic, typename, typestore=typestore())
        self._trim[topic] = None        # unknown until the first message
        self.written[topic] = 0

    def write(self, topic: str, t_ns: int, raw: bytes) -> None:
        conn = self._conns[topic]
        trim = self._trim[topic]
        if trim is None:
            n = cdr_length(conn.msgtype, raw)
            trim = self._trim[topic] = n + 3 < len(raw)
        if trim:
            raw = bytes(raw[:cdr_length(conn.msgtype, raw)])
        self._writer.write(conn, int(t_ns), raw)
        self.written[topic] += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None


@dataclass(frozen=True)
class BagData:
    """The messages of a bag: topic -> list of (log time [ns], message)."""

    path: Path
    topics: dict
    types: dict

    def count(self, topic: str) -> int:
        return len(self.topics.get(topic, ()))


def find_bag(path: Path) -> Path:
    """The bag directory at path, or inside path (an experiment's output dir)."""
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag or directory')
    if (path / 'metadata.yaml').exists():
        return path
    inner = sorted(p.parent for p in path.glob('*/metadata.yaml'))
    if len(inner) == 1:
        return inner[0]
    if not inner:
        raise BagError(f'{path}: not a rosbag2 bag (no metadata.yaml) and holds none')
    raise BagError(f'{path}: holds several bags ({", ".join(p.name for p in inner)}); name one')


def read_bag(path: Path, topics: Optional[Iterable[str]] = None) -> BagData:
    """Read (and deserialize) a bag; BagError with the reason when it can't be read."""
    bag = find_bag(path)
    ts = typestore()
    out: dict = {}
    types: dict = {}
    try:
        with Reader(bag) as reader:
            conns = [c for c in reader.connections if topics is None or c.topic in set(topics)]
            for c in conns:
                out.setdefault(c.topic, [])
                types[c.topic] = c.msgtype
            if reader.message_count == 0:
                raise BagError(f'{bag}: the bag is empty (no messages)')
            for conn, t, raw in reader.messages(connections=conns):
                out[conn.topic].append((t, ts.deserialize_cdr(raw, conn.msgtype)))
    except BagError:
        raise
    except Exception as e:        # rosbags raises several kinds for a damaged file
        raise BagError(f'{bag}: cannot read the bag ({type(e).__name__}: {e})') from None
    return BagData(bag, out, types)
