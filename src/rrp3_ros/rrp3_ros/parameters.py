"""A node's parameters in rclpy: declared from its schema, kept valid, documented.

ValidatedParameters declares every parameter of a schema (rrp3_ros.settings)
with its type, default, description, read-only flag and validation text (the
descriptor's ``additional_constraints``), takes the values given at start
(``--ros-args -p``, ``--params-file``) and every later set through the same
checks (rrp3_ros.settings.build: the schema's entries, then the node's own
cross-checks). A refused set is answered with the reason and changes nothing.
``--help`` and ``--print-params`` (a params file of the defaults) are
answered before rclpy starts (print_help_if_asked).

The parameters rclpy itself handles (``use_sim_time``, ...) are left to it:
setting them at run time is safe (rrp3_ros.spin.ControlSpin rebuilds its
wait set when rclpy replaces the /clock subscription).
"""
from __future__ import annotations

import sys
from typing import Callable, Generic, Optional, TypeVar

from . import settings as st
from .validation import ParameterValueError

T = TypeVar('T')

#: Parameters that rclpy itself declares or that the ROS tooling sets.
BUILTIN = ('use_sim_time', 'start_type_description_service')

#: The rclpy Parameter.Type name of each schema type.
_ROS_TYPES = {'bool': 'BOOL', 'int': 'INTEGER', 'double': 'DOUBLE', 'string': 'STRING',
              'bool_array': 'BOOL_ARRAY', 'int_array': 'INTEGER_ARRAY',
              'double_array': 'DOUBLE_ARRAY', 'string_array': 'STRING_ARRAY'}


def ros_type(p: st.Param):
    """The rclpy Parameter.Type of a schema entry."""
    from rclpy.parameter import Parameter
    return Parameter.Type[_ROS_TYPES[p.type]]


def descriptor(p: st.Param):
    """The ParameterDescriptor of a schema entry, as the node declares it."""
    from rcl_interfaces.msg import ParameterDescriptor
    return ParameterDescriptor(name=p.name, type=ros_type(p).value, description=p.description,
                               additional_constraints=p.constraints(), read_only=p.read_only)


def given_value(node, p: st.Param):
    """The value of p at start: the one given (-p, a params file, the node's
    parameter_overrides), else its default. Declared dynamically typed, so
    that rclpy applies an override of any type, read, and undeclared again:
    the node then declares it with its type. rclpy gives an empty list
    (``-p x:=[]``, ``x: []`` in a params file) no type: for a numeric or bool
    array it is the empty array (the schema then checks its size), as it is
    for any array whose default is []; for another string array
    ParameterValueError (``[""]`` means none there)."""
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.parameter import Parameter
    param = node.declare_parameter(p.name, p.default, ParameterDescriptor(dynamic_typing=True))
    node.undeclare_parameter(p.name)
    if param.type_ == Parameter.Type.NOT_SET:
        if p.type in ('bool_array', 'int_array', 'double_array') or (
                p.type.endswith('_array') and p.default == []):
            return []           # an empty list (a params file's `[]`): the schema checks it
        raise ParameterValueError(
            f'{p.name} must be of type {p.type}, got no value (ROS 2 gives an empty list [] no '
            'type' + (': [""] for none' if p.type == 'string_array' else '') + ')')
    return param.value


class ValidatedParameters(Generic[T]):
    """Declares a node's parameters from a schema and keeps its settings valid.

    ``cross_check(values) ->
    settings`` is the node's own check of a whole parameter set (raises
    ParameterValueError); ``on_change(settings)`` is called after an accepted
    runtime change. ``values``: the current parameter values; ``settings``:
    what cross_check made of them.
    """

    def __init__(self, node, schema: st.Schema, cross_check: Callable[[dict], T],
                 on_change: Optional[Callable[[T], None]] = None) -> None:
        self._node = node
        self.schema = schema
        self._cross_check = cross_check
        self._on_change = on_change
        self._types = {n: ros_type(p) for n, p in schema.params.items()}
        values = {name: st.typed(name, p.type, given_value(node, p))   # a wrong type: exit 2
                  for name, p in schema.params.items()}
        self._warn_unknown()
        for name, p in schema.params.items():
            if values[name] == [] and p.type.endswith('_array') and not p.read_only:
                # rclpy types an empty list as a byte array: declare the type, then set []
                # (so that a later set of a typed list is accepted). A read-only one cannot
                # be set after its declaration: it stays [] as rclpy types it (a byte array).
                from rclpy.parameter import Parameter
                node.declare_parameter(name, self._types[name], descriptor(p), ignore_override=True)
                node.set_parameters([Parameter(name, self._types[name], [])])
            else:
                node.declare_parameter(name, values[name], descriptor(p), ignore_override=True)
        node.add_pre_set_parameters_callback(self._pre_set)
        self.values = {n: node.get_parameter(n).value for n in schema.params}
        self.values = {n: st.typed(n, schema.params[n].type, v) for n, v in self.values.items()}
        self.settings: T = st.build(schema, self.values, cross_check)   # may raise
        node.add_on_set_parameters_callback(self._on_set)

    def _warn_unknown(self) -> None:
        """A warning for each name given on the command line or in a params
        file that the node does not declare (it is ignored)."""
        from rclpy.parameter import Parameter
        node = self._node
        for name in sorted(node.handle.get_parameters(Parameter)):
            if name in BUILTIN or name.startswith('qos_overrides.') or name in self.schema:
                continue
            node.get_logger().warning(
                f'ignoring unknown parameter "{name}"; valid ones: '
                + ', '.join(sorted(self.schema.params)))

    def _pre_set(self, params):
        """An integer (array) set for a double (array) becomes that double."""
        from rclpy.parameter import Parameter
        out = []
        for p in params:
            declared = self._types.get(p.name)
            if declared == Parameter.Type.DOUBLE and p.type_ == Parameter.Type.INTEGER:
                p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            elif (declared == Parameter.Type.DOUBLE_ARRAY
                  and p.type_ == Parameter.Type.INTEGER_ARRAY):
                p = Parameter(p.name, Parameter.Type.DOUBLE_ARRAY, [float(x) for x in p.value])
            out.append(p)
        return out

    def _on_set(self, params):
        from rcl_interfaces.msg import SetParametersResult

        candidate = dict(self.values)
        for p in params:
            if p.name in self.schema:
                candidate[p.name] = p.value
        try:
            settings = st.build(self.schema, candidate, self._cross_check)
        except ParameterValueError as e:
            self._node.get_logger().warning(f'parameter change rejected: {e}')
            return SetParametersResult(successful=False, reason=str(e))
        self.values = {n: st.typed(n, self.schema.params[n].type, v) for n, v in candidate.items()}
        self.settings = settings
        if self._on_change is not None:
            self._on_change(settings)
        return SetParametersResult(successful=True)


def print_help_if_asked(argv: list[str], text: Callable[[], str],
                        params: Optional[Callable[[Optional[str]], str]] = None) -> None:
    """Before any --ros-args: -h/--help prints text() and exits 0;
    --print-params [NAME] prints params(NAME) (a params file of the defaults;
    NAME: a variant such as the controller's law) and exits 0."""
    args = argv[1:]
    if '--ros-args' in args:
        args = args[:args.index('--ros-args')]
    if '-h' in args or '--help' in args:
        sys.stdout.write(text())
        raise SystemExit(0)
    if params is not None and '--print-params' in args:
        i = args.index('--print-params')
        which = args[i + 1] if i + 1 < len(args) and not args[i + 1].startswith('-') else None
        try:
            sys.stdout.write(params(which))
        except ParameterValueError as e:
            print(f'[ERROR] {e}', file=sys.stderr, flush=True)
            raise SystemExit(2)
        raise SystemExit(0)
