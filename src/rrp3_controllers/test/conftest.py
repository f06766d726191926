"""Shared fixtures of the law tests: the robot and the laws' default parameters.

(The closed-loop tests of the laws against the plant live in rrp3_sim's
test/laws/, since the plant is rrp3_sim's: no test here imports a package
that depends on this one.)
"""
import pytest

from rrp3_controllers.laws import LAWS
from rrp3_controllers.node import node_defaults
from rrp3_description import load_robot


@pytest.fixture(scope='session')
def robot():
    return load_robot()


@pytest.fixture(scope='session')
def defaults():
    """defaults(law) -> the node's default parameters of that law (the installed YAMLs)."""
    return lambda name: {p: node_defaults(name)[p] for p in LAWS[name].parameters}
