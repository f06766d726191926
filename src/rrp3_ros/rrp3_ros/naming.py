"""The suite's nodes in a namespace: how they are created and how they name
their topics fully (README, "Interfaces"). rclpy is imported inside.

Topic names (rrp3_ros.interfaces) are relative: ``--ros-args -r __ns:=/arm1``
moves every topic of a node under ``/arm1``. suite_node creates a node with
the local remap rule itf.CLOCK_REMAP, so that its TimeSource (use_sim_time)
follows the clock of its own namespace.
"""
from __future__ import annotations

from . import interfaces as itf
from .validation import ParameterValueError


def suite_node(name: str, **kwargs):
    """An rclpy Node of the suite: ``Node(name, **kwargs)`` with the
    command line's arguments (namespace, parameters, remaps) and the local
    rule ``/clock:=clock``: ``/clock`` with no namespace, ``/arm1/clock`` in
    ``/arm1``. Being local, that rule wins over a global remap of ``/clock``;
    a node follows another simulator's clock by running in its namespace."""
    from rclpy.node import Node
    return Node(name, cli_args=list(itf.CLOCK_REMAP), **kwargs)


def resolved(node, name: str, what: str = 'topics') -> str:
    """``name`` as ``node`` resolves it (its namespace, its name for ``~``,
    its remap rules); ParameterValueError naming ``what`` for an invalid name."""
    try:
        return node.resolve_topic_name(name)
    except Exception as e:  # noqa: BLE001 - rclpy raises its own types for invalid names
        raise ParameterValueError(f'{what}: {name!r} is not a valid topic name ({e})') from None


def suite_topics_of(node) -> dict:
    """The suite's topics as ``node`` resolves them, with their types
    (``/arm1/joint_states``, ... for a node in ``/arm1``)."""
    return {resolved(node, t): typename for t, typename in itf.SUITE_TYPES.items()}
