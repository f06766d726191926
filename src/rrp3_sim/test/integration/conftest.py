"""Fixtures of the multi-process tests (the harness is in harness.py)."""
import signal
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from harness import HARD_TIMEOUT_S, HardTimeout, Ros  # noqa: E402


@pytest.fixture(autouse=True)
def hard_timeout(request):
    limit = getattr(request.node.get_closest_marker('timeout'), 'args', [HARD_TIMEOUT_S])[0]

    def expire(signum, frame):
        raise HardTimeout(f'{request.node.name} exceeded its hard timeout of {limit} s')

    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, limit)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@pytest.fixture
def ros(tmp_path):
    world = Ros(tmp_path)
    try:
        yield world
    finally:
        world.close()
        print(world.logs())     # shown by pytest when the test failed


