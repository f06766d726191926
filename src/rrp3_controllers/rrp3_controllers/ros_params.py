"""Node parameters: declared from the packaged defaults YAML, validated when set.

The thin ROS layer shared by the suite's nodes. A node lists its parameters as
ParamSpec (name, description, read-only or not); their defaults come from the
package's ``config/<node>.yaml`` (the one place they are written). Every value,
at start and on every later set, goes through the node's ``build`` function,
which turns the whole parameter set into the node's settings or raises
ParameterValueError; a rejected set is answered with that reason and changes
nothing.
"""
from __future__ import annotations

import signal
import sys
import textwrap
import time
from dataclasses import dataclass
from typing import Callable, Generic, Iterable, Optional, TypeVar

from .validation import ParameterValueError

T = TypeVar('T')

#: Parameters that rclpy itself declares or that the ROS tooling sets.
_BUILTIN = ('use_sim_time', 'start_type_description_service')


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of a node."""

    name: str
    description: str
    read_only: bool = False


def help_text(executable: str, summary: str, defaults: dict,
              specs: Iterable[ParamSpec], topics: str) -> str:
    """The text of ``<executable> --help``."""
    lines = [f'usage: {executable} [--help] [--ros-args -p NAME:=VALUE ... '
             f'--params-file FILE]', '', summary, '', 'parameters (default):']
    for s in specs:
        ro = ' [read-only]' if s.read_only else ''
        lines.append(f'  {s.name} ({defaults[s.name]!r}){ro}')
        lines.extend(textwrap.wrap(s.description, 74, initial_indent='      ',
                                   subsequent_indent='      '))
    lines += ['', topics.rstrip(), '']
    return '\n'.join(lines)


def print_help_if_asked(argv: list[str], text: Callable[[], str]) -> None:
    """Print text() and exit 0 when -h/--help comes before any --ros-args."""
    args = argv[1:]
    if '--ros-args' in args:
        args = args[:args.index('--ros-args')]
    if '-h' in args or '--help' in args:
        sys.stdout.write(text())
        raise SystemExit(0)


def _as_declared(param, declared):
    """param with an integer (array) value taken as the double (array) a
    parameter declared a double (array) wants, as `ros2 param set /n x 3000`
    and params files with `3000` or `[1, 2, 3]` give; else param as it is."""
    from rclpy.parameter import Parameter
    T = Parameter.Type
    if declared == T.DOUBLE and param.type_ == T.INTEGER:
        return Parameter(param.name, T.DOUBLE, float(param.value))
    if declared == T.DOUBLE_ARRAY and param.type_ == T.INTEGER_ARRAY:
        return Parameter(param.name, T.DOUBLE_ARRAY, [float(x) for x in param.value])
    return param


class ValidatedParameters(Generic[T]):
    """Declares a node's parameters and keeps its settings valid.

    Each parameter is declared with the type of its default (an integer given
    for a double is taken as that double, and the parameter stays a double;
    another type is refused). build(values) -> settings must raise
    ParameterValueError for an invalid set. on_change(settings) is called
    after an accepted runtime change.
    """

    def __init__(self, node, defaults: dict, specs: Iterable[ParamSpec],
                 build: Callable[[dict], T],
                 on_change: Optional[Callable[[T], None]] = None) -> None:
        from rcl_interfaces.msg import ParameterDescriptor

        self._node = node
        self._specs = {s.name: s for s in specs}
        missing = set(self._specs) - set(defaults)
        if missing:
            raise KeyError(f'no default for parameters {sorted(missing)}')
        from rclpy.parameter import Parameter

        self._build = build
        self._on_change = on_change
        self._types = {n: Parameter.Type.from_parameter_value(defaults[n]) for n in self._specs}
        overrides = getattr(node, '_parameter_overrides', {}) or {}
        for name, spec in self._specs.items():
            value = defaults[name]
            if name in overrides:       # --ros-args -p / --params-file
                given = _as_declared(overrides[name], self._types[name])
                if given.type_ != self._types[name]:
                    raise ParameterValueError(
                        f'{name} must be of type {self._types[name].name.lower()} (as its '
                        f'default {defaults[name]!r}), got {given.value!r}')
                value = given.value
            node.declare_parameter(name, value, ParameterDescriptor(
                description=spec.description, read_only=spec.read_only),
                ignore_override=True)
        node.add_pre_set_parameters_callback(self._pre_set)
        self._warn_unknown()
        self.values = {n: node.get_parameter(n).value for n in self._specs}
        self.settings: T = build(dict(self.values))   # may raise ParameterValueError
        node.add_on_set_parameters_callback(self._on_set)

    def _warn_unknown(self) -> None:
        overrides = getattr(self._node, '_parameter_overrides', {}) or {}
        for name in overrides:
            if name not in self._specs and name not in _BUILTIN and not name.startswith('qos_overrides.'):
                self._node.get_logger().warning(
                    f'ignoring unknown parameter "{name}"; valid ones: '
                    + ', '.join(sorted(self._specs)))

    def _pre_set(self, params):
        return [_as_declared(p, self._types.get(p.name)) for p in params]

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult

        candidate = dict(self.values)
        for p in params:
            if p.name not in self._specs:
                continue
            candidate[p.name] = p.value
        try:
            settings = self._build(candidate)
        except ParameterValueError as e:
            self._node.get_logger().warning(f'parameter change rejected: {e}')
            return SetParametersResult(successful=False, reason=str(e))
        self.values, self.settings = candidate, settings
        if self._on_change is not None:
            self._on_change(settings)
        return SetParametersResult(successful=True)


#: How long a node waits after SIGINT/SIGTERM for its reliable subscribers to
#: acknowledge what it published: Fast DDS repairs what a slow subscriber
#: missed at the writer's next heartbeat (3 s by default, 50 ms under the
#: runner's profile), plus a margin.
SIGNAL_FLUSH_S = 3.5


def flush_publishers(publishers, timeout_s: float) -> None:
    """Wait, timeout_s in all at most, until every reliable subscriber of
    these publishers acknowledged what they published."""
    from rclpy.duration import Duration
    end = time.monotonic() + timeout_s
    for pub in publishers:
        pub.wait_for_all_acked(Duration(seconds=max(end - time.monotonic(), 0.0)))


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f'signal {signum}')


def run_node(make_node: Callable[[], object], spin: Callable[[object], None],
             args=None) -> int:
    """rclpy.init, make the node, spin it; a clean exit on Ctrl-C or SIGTERM.

    The signals raise KeyboardInterrupt in the spin loop while the context is
    still up (rclpy's own handler would shut it down first), so that a node
    with a ``flush(timeout_s)`` hands its last messages over to its reliable
    subscribers (a recorder) before it goes, SIGNAL_FLUSH_S at most. A second
    signal skips the flush.
    ``spin`` must wake up now and then (spin_once with a timeout) for the
    signal to be seen. An invalid parameter at start is printed with its
    reason and gives exit status 2.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _interrupt)
    node = None
    code = 0
    try:
        node = make_node()
        spin(node)
    except ParameterValueError as e:
        print(f'[ERROR] invalid parameter: {e}', file=sys.stderr, flush=True)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            try:
                flush = getattr(node, 'flush', None)
                if flush is not None and rclpy.ok():
                    flush(SIGNAL_FLUSH_S)
            except KeyboardInterrupt:
                pass
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


def spin_until_shutdown(node, period_s: float = 0.1) -> None:
    """Spin node until the context shuts down, waking every period_s at the
    latest (so that run_node's signal handling is seen)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    while rclpy.ok():
        ex.spin_once(timeout_sec=period_s)


def final_log(name: str, text: str) -> None:
    """Log a node's closing summary, also after Ctrl-C shut its context down.

    The node's logger would try to publish on /rosout through the dead
    context, so this prints, in the format of the console log.
    """
    print(f'[INFO] [{time.time():.9f}] [{name}]: {text}', file=sys.stderr, flush=True)
