"""The start guarantee (README, "Lockstep protocol"): expected_subscribers
parsed (pure) and the gate that holds a node's first message until they match."""
from __future__ import annotations

import time
from typing import Iterable

from .validation import ParameterValueError

def parse_expected_subscribers(name: str, entries, topics: Iterable[str]) -> dict[str, int]:
    """``['TOPIC=N', ...]`` -> {topic: N}; ``topics`` are the node's published
    ones, by their relative names (rrp3_ros.interfaces). An entry names one
    of them relative (``joint_states=2``) or as it is named with no namespace
    (``/joint_states=2``); either counts the subscribers matched by that
    publisher of the node, in whatever namespace the node runs."""
    topics = tuple(topics)
    out: dict[str, int] = {}
    for e in entries or ():          # [] arrives as None
        if e == '':
            continue
        topic, eq, count = str(e).partition('=')
        key = topic[1:] if topic.startswith('/') else topic
        if key not in topics:
            raise ParameterValueError(
                f'{name}: {e!r} names no topic this node publishes; valid: '
                f'{", ".join("/" + t for t in topics)} (entries are TOPIC=N; a topic relative, '
                'or as named with no namespace)')
        if not eq or not count.isdigit():
            raise ParameterValueError(f'{name}: {e!r} must be TOPIC=N with N an integer >= 0')
        out[key] = int(count)
    return out


class SubscriberGate:
    """The start guarantee (README, "Lockstep protocol"): a node publishes its
    first message only once each of its publishers has matched the
    subscribers it expects (``expected_subscribers``). Matching is the
    publisher's own count of matched readers, so a listener counted here
    receives everything published from then on (reliable, in order)."""

    def __init__(self, publishers: dict, expected: dict[str, int], log) -> None:
        self._checks = [(t, publishers[t], n) for t, n in expected.items() if n > 0]
        self._log = log
        self._since = time.monotonic()
        self._last_log = self._since
        self.open = not self._checks

    def missing(self) -> list[str]:
        return [f'{t} {c}/{n}' for t, pub, n in self._checks
                if (c := pub.get_subscription_count()) < n]

    def ready(self) -> bool:
        """True once every expected subscriber is matched (then stays true);
        says every 5 s what it still waits for."""
        if self.open:
            return True
        missing = self.missing()
        if not missing:
            self.open = True
            return True
        now = time.monotonic()
        if now - self._last_log >= 5.0:
            self._last_log = now
            self._log.info(f'waiting {now - self._since:.0f} s for the expected subscribers '
                           f'(expected_subscribers): {", ".join(missing)} matched')
        return False

