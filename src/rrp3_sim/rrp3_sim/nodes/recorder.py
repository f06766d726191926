"""The recorder node: the suite's topics into a rosbag2 bag (MCAP or sqlite3).

Writes the CDR bytes as the raw subscription takes them (no re-serialisation,
nothing trimmed: what ``ros2 bag record`` stores), with each message's
log time = its simulation time: the header stamp, the Clock's time, or for a
Float64MultiArray the stamp of its lockstep tag (else the latest /clock).
A message repeating the previous stamp on its topic (the simulator re-sends
its first state until a controller answers) is written once. The bag is
what rosbag2 Jazzy writes (see rrp3_sim.bag): each topic with its
publishers' QoS, log times in order across topics (a reorder window of
reorder_window s), CRCs, optional zstd/lz4 chunk compression.

It takes messages in bursts (everything pending on a topic at once, not one
per executor wake-up), says every 5 s how far behind the publishers it is
(now minus the source timestamp of the latest message taken), and warns when
that exceeds 1 s. On SIGINT or SIGTERM it keeps taking until it has every
message published before the signal (each topic has reached the signal, or
stays quiet for 0.3 s; DRAIN_MAX_S at most, with progress), writes none
published after it, closes the bag (readable, ending at the signal) and
reports received versus written counts. It refuses to overwrite an existing
bag unless overwrite:=true.
"""
from __future__ import annotations

import json
import math
import struct
import sys
import time
from pathlib import Path
from typing import Optional

from rrp3_ros import interfaces as itf
from rrp3_ros import settings as st
from rrp3_ros.lifecycle import final_log, install_stop_signals, stop_requested
from rrp3_ros.messages import message_class
from rrp3_ros.naming import resolved, suite_node, suite_topics_of
from rrp3_ros.parameters import ValidatedParameters, print_help_if_asked
from rrp3_ros.spin import ControlSpin
from rrp3_ros.validation import ParameterValueError

from ..bag import QOS_RETRY_S, BagError, BagWriter, stamp_reader, typestore
from ..processes import RECORDER_DRAIN_MAX_S as DRAIN_MAX_S
from ..settings import recorder_cross_check, recorder_schema

#: After a stop signal a topic that stays quiet this long (wall seconds)
#: counts as drained; the whole drain takes DRAIN_MAX_S at most.
DRAIN_QUIET_S = 0.3
#: Lag (wall seconds behind the publishers) above which the recorder warns.
LAG_WARN_S = 1.0
PROGRESS_S = 5.0

def rosbags_qos(q):
    """An rclpy QoSProfile as rosbags' Qos (what rrp3_sim.bag serialises)."""
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)

    def time_of(d):
        sec, nsec = divmod(d.nanoseconds, 1_000_000_000)
        return QosTime(sec, nsec)
    return Qos(QosHistory[q.history.name], q.depth, QosReliability[q.reliability.name],
               QosDurability[q.durability.name], time_of(q.deadline), time_of(q.lifespan),
               QosLiveliness[q.liveliness.name], time_of(q.liveliness_lease_duration),
               bool(q.avoid_ros_namespace_conventions))


class RecorderNode:
    def __init__(self) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        self.node = suite_node(itf.RECORDER_NODE)
        self.log = self.node.get_logger()
        self.params = ValidatedParameters(self.node, recorder_schema(), recorder_cross_check)
        s = self.params.settings
        # The topics as the node resolves them: a relative one (the default
        # list is the suite's, relative) in the recorder's namespace.
        self.suite = suite_topics_of(self.node)
        self.clock_topic = resolved(self.node, itf.CLOCK)
        topics = list(dict.fromkeys(resolved(self.node, t) for t in s['topics']))
        try:
            self.bag = BagWriter(Path(s['bag']), s['storage'], s['overwrite'], s['compression'],
                                 s['reorder_window_ns'], qos_of=self.offered_qos)
        except BagError as e:
            raise ParameterValueError(f'bag: {e}') from None
        self.path = Path(s['bag'])
        self.received: dict = {}
        self.duplicates: dict = {}
        self.failed: dict = {}
        self.clock_ns = 0
        self._last: dict = {}
        self.after_stop: dict = {}
        self.stop_ns: Optional[int] = None      # wall time of the stop signal (source clock)
        self.source_ns: dict = {}               # source timestamp of the latest message per topic
        self.taken_at: dict = {}                # monotonic time it was taken
        self.lag_ns = 0                         # of the latest message taken
        self.max_lag_ns = 0
        # Deep reliable history: the recorder wants every message (the nodes'
        # expected_subscribers make a run wait until it is matched).
        qos = QoSProfile(depth=itf.PUBLISHER_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        for topic in topics:
            typename = self._typename(topic)
            if typename is None:
                continue
            self.bag.add_topic(topic, typename)
            self.received[topic] = self.duplicates[topic] = self.failed[topic] = 0
            self.after_stop[topic] = 0
            self._subscribe(topic, typename, qos)
        self.log.info(f'recording {", ".join(self.received)} to {self.path} ({s["storage"]})')

    def offered_qos(self, topic: str) -> list:
        """The QoS profiles of the topic's publishers now on the graph, as rosbags' Qos
        (none if the graph cannot be asked any more: the bag still closes)."""
        try:
            infos = self.node.get_publishers_info_by_topic(topic)
        except Exception as e:  # noqa: BLE001 - e.g. the context already shut down
            self.log.warning(f'{topic}: publishers\' QoS unknown ({e}); recorded without')
            return []
        return [rosbags_qos(i.qos_profile) for i in infos]

    def _typename(self, topic: str):
        if topic in self.suite:
            return self.suite[topic]
        end = time.monotonic() + 5.0      # another topic: learn its type from the graph
        while time.monotonic() < end:
            for name, types in self.node.get_topic_names_and_types():
                if name == topic and types:
                    if types[0] not in typestore().fielddefs:
                        self.log.error(f'{topic}: type {types[0]} unknown to the typestore; '
                                       'not recorded')
                        return None
                    return types[0]
            time.sleep(0.1)
        self.log.error(f'{topic}: no publisher seen within 5 s, its type is unknown; not recorded')
        return None

    def _subscribe(self, topic: str, typename: str, qos) -> None:
        """A raw subscription whose callback takes everything pending on the
        topic at once: the executor wakes once per burst, not once per message."""
        handle = self._handler(topic, typename)
        cls = message_class(typename)
        sub = None

        def burst(raw, info) -> None:
            handle(raw, info)
            take = sub.handle.take_message
            while (got := take(cls, True)) is not None:
                handle(*got)
        sub = self.node.create_subscription(cls, topic, burst, qos, raw=True)

    def _handler(self, topic: str, typename: str):
        stamp_of = stamp_reader(typename)
        is_clock = topic == self.clock_topic

        def handle(raw, info) -> None:
            src = info['source_timestamp']
            now = time.time_ns()
            self.source_ns[topic] = src
            self.taken_at[topic] = time.monotonic()
            self.lag_ns = now - src
            if self.lag_ns > self.max_lag_ns:
                self.max_lag_ns = self.lag_ns
            if self.stop_ns is not None and src > self.stop_ns:
                self.after_stop[topic] += 1          # published after the signal: not ours
                return
            self.received[topic] += 1
            try:
                own = stamp_of(raw)
            except (struct.error, UnicodeDecodeError):
                own = None
            if own is None:
                t = self.clock_ns
            else:
                t = own
                if is_clock:
                    self.clock_ns = own
                if self._last.get(topic) == own:
                    self.duplicates[topic] += 1      # a re-sent message: keep one copy
                    return
                self._last[topic] = own
            try:
                self.bag.write(topic, t, raw)
            except Exception as e:  # noqa: BLE001 - count, say why, keep recording
                self.failed[topic] += 1
                self.log.error(f'{topic}: message not written: {e}')
        return handle

    def progress(self) -> str:
        return (f'recorder: {sum(self.bag.written.values())} messages written, '
                f'{self.lag_ns * 1e-9:.3f} s behind the publishers (max {self.max_lag_ns * 1e-9:.3f} s)')

    def drained(self, now: float) -> bool:
        """After the stop: every topic has reached the signal or is quiet."""
        return all(self.source_ns.get(t, 0) > self.stop_ns or
                   now - self.taken_at.get(t, -math.inf) >= DRAIN_QUIET_S for t in self.received)

    def stats(self) -> dict:
        return {'bag': str(self.path), 'received': dict(self.received),
                'written': dict(self.bag.written), 'duplicates_skipped': dict(self.duplicates),
                'late': dict(self.bag.late),
                'failed': dict(self.failed), 'after_stop': dict(self.after_stop),
                'max_lag_s': self.max_lag_ns * 1e-9,
                'qos_unknown': self.bag.topics_without_qos(),
                'lost': sum(self.failed.values())}

    def close(self) -> None:
        self.bag.close()
        st = self.stats()
        if st['qos_unknown']:
            # Every message is in the bag; only the metadata lacks the QoS.
            self.log.warning(
                f'offered QoS unknown for {", ".join(st["qos_unknown"])}: their publishers were '
                'never on the graph while the recorder asked (the graph can lag behind the '
                'messages on a busy machine, and a short run be over first); recorded with '
                'empty offered_qos_profiles (ros2 bag play then uses its default QoS for them)')
        f = self.params.settings['stats_file']
        if f:
            Path(f).write_text(json.dumps(st, indent=2))
        final_log(self.node.get_name(),
                  f'recorder: closed {self.path}: received {sum(st["received"].values())}, '
                  f'written {sum(st["written"].values())}, duplicates skipped '
                  f'{sum(st["duplicates_skipped"].values())}, failed {st["lost"]}, published '
                  f'after the stop {sum(st["after_stop"].values())}, max lag '
                  f'{st["max_lag_s"]:.3f} s '
                  f'({", ".join(f"{k}: {n}" for k, n in st["written"].items())})')

    def destroy_node(self) -> None:
        self.node.destroy_node()


def _help() -> str:
    return st.help_text('recorder', __doc__.split('\n\n')[0].strip(), recorder_schema(),
                        'topics: subscribes to the recorded topics (raw CDR)\n')


def main(args=None) -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    argv = sys.argv if args is None else args
    print_help_if_asked(argv, _help, lambda _variant: st.defaults_file(recorder_schema()))
    # A signal only asks the loop to stop, so that the bag is drained and
    # closed before the context goes away.
    install_stop_signals(args)
    rec = None
    code = 0
    try:
        rec = RecorderNode()
        ex = SingleThreadedExecutor()
        ex.add_node(rec.node)
        # The recorded topics on ControlSpin's wait set: README, "Interfaces".
        spin = ControlSpin(rec.node, ex)
        last_report = last_qos = time.monotonic()
        while not stop_requested():
            spin.spin_once(QOS_RETRY_S)
            now = time.monotonic()
            if now - last_qos >= QOS_RETRY_S:       # the graph may lag behind the messages
                last_qos = now
                rec.bag.ask_missing_qos()
            if now - last_report >= PROGRESS_S:
                last_report = now
                if rec.lag_ns > LAG_WARN_S * 1e9:
                    rec.log.warning(rec.progress() + ': falling behind')
                else:
                    rec.log.info(rec.progress())
        rec.stop_ns = time.time_ns()
        # Drain: everything published before the signal (DRAIN_MAX_S at most).
        start = last_report = time.monotonic()
        while not rec.drained(time.monotonic()):
            now = time.monotonic()
            if now - start > DRAIN_MAX_S:
                rec.log.error(f'stopping after {DRAIN_MAX_S:g} s of draining: ' + rec.progress())
                break
            if now - last_report >= 1.0:
                last_report = now
                rec.log.info('draining after the stop signal: ' + rec.progress())
            spin.spin_once(0.05)
            rec.bag.ask_missing_qos()
    except ParameterValueError as e:
        print(f'[ERROR] invalid parameter: {e}', file=sys.stderr, flush=True)
        code = 2
    finally:
        if rec is not None:
            rec.close()
            rec.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
