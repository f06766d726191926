"""CDR (XCDR1, little endian) of many messages of one fixed layout at once.

The fast run (fast.py) writes its bag without rclpy. Within one run every
message of a topic has the same layout: the same strings (joint names,
frame_id, law name) and the same sequence lengths; only numbers change. A
:class:`Layout` is that layout as a numpy structured dtype, with each
field's offset aligned as CDR wants (to its size, relative to the end of the
4-byte encapsulation header); :meth:`Layout.encode` packs N messages from
their columns in one pass. The parity test reads the result back with the
``mcap`` library and compares it with what the ROS nodes published.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

#: The encapsulation header of little-endian plain CDR.
CDR_LE = b'\x00\x01\x00\x00'


class Layout:
    """Fields of one message, in order; strings and sequence lengths fixed."""

    def __init__(self) -> None:
        self._names: list[str] = []
        self._formats: list = []
        self._offsets: list[int] = []
        self._consts: dict[str, object] = {}
        self._pos = 0                       # offset in the CDR body (after the header)
        self._field('encapsulation', 'V4', 1, CDR_LE, header=True)

    def _field(self, name: str, fmt, align: int, const=None, header: bool = False) -> None:
        if name in self._names:
            raise ValueError(f'field {name!r} twice')
        if not header:
            self._pos += -self._pos % align
        self._names.append(name)
        self._formats.append(fmt)
        self._offsets.append(self._pos + (0 if header else 4))
        self._pos += np.dtype(fmt).itemsize - (4 if header else 0)
        if const is not None:
            self._consts[name] = const

    # -- primitive fields (a value per message, or a constant) -------------
    def uint8(self, name: str, const=None) -> 'Layout':
        self._field(name, 'u1', 1, const)
        return self

    def uint32(self, name: str, const=None) -> 'Layout':
        self._field(name, '<u4', 4, const)
        return self

    def float64(self, name: str, n: int = 1) -> 'Layout':
        """n float64 values (a fixed array, or the elements of a sequence)."""
        self._field(name, ('<f8', (n,)) if n > 1 else '<f8', 8)
        return self

    def time(self, name: str) -> 'Layout':
        """builtin_interfaces/Time: int32 sec, uint32 nanosec."""
        self._field(f'{name}.sec', '<i4', 4)
        self._field(f'{name}.nanosec', '<u4', 4)
        return self

    def string(self, name: str, text: str) -> 'Layout':
        """A constant string: its length (with the NUL) and its bytes."""
        data = text.encode('utf-8') + b'\x00'
        self.uint32(f'{name}.length', len(data))
        self._field(name, f'V{len(data)}', 1, data)
        return self

    def string_of_length(self, name: str, length: int) -> 'Layout':
        """A string of `length` UTF-8 bytes whose text changes per message."""
        self.uint32(f'{name}.length', length + 1)
        self._field(name, f'S{length + 1}', 1)
        return self

    def strings(self, name: str, texts: Sequence[str]) -> 'Layout':
        self.uint32(f'{name}.count', len(texts))
        for i, t in enumerate(texts):
            self.string(f'{name}.{i}', t)
        return self

    def float64_sequence(self, name: str, n: int) -> 'Layout':
        if n < 1:
            raise ValueError(f'{name}: a sequence of {n} elements has no fixed layout here')
        self.uint32(f'{name}.count', n)
        return self.float64(name, n)

    def header(self, frame_id: str) -> 'Layout':
        """std_msgs/Header with a constant frame_id; the stamp is field 'stamp'."""
        return self.time('stamp').string('frame_id', frame_id)

    # -- encoding ----------------------------------------------------------
    @property
    def dtype(self) -> np.dtype:
        return np.dtype({'names': self._names, 'formats': self._formats,
                         'offsets': self._offsets, 'itemsize': 4 + self._pos})

    def encode(self, columns: dict) -> list[bytes]:
        """One CDR buffer per message; columns: field name -> N values (or N x n)."""
        return messages(self.encode_rows(columns))

    def encode_rows(self, columns: dict) -> np.ndarray:
        """The N messages of encode() as an N x size uint8 array (row i: message i's CDR)."""
        sizes = {len(v) for v in columns.values()}
        if len(sizes) != 1:
            raise ValueError(f'columns of different lengths {sorted(sizes)}')
        n = sizes.pop()
        missing = set(self._names) - set(self._consts) - set(columns)
        if missing:
            raise ValueError(f'no values for {sorted(missing)}')
        dt = self.dtype
        rec = np.zeros(n, dtype=dt)
        for k, c in self._consts.items():
            rec[k] = np.frombuffer(c, dtype=dt.fields[k][0])[0] if isinstance(c, bytes) else c
        for k, col in columns.items():
            rec[k] = col
        return rec.view(np.uint8).reshape(n, dt.itemsize)


def messages(rows: np.ndarray) -> list[bytes]:
    """The rows of an N x size uint8 array (Layout.encode_rows) as N bytes objects:
    a void view's tolist() (no slicing per message)."""
    return np.frombuffer(rows.tobytes(), dtype=f'V{rows.shape[1]}').tolist() if len(rows) else []
