"""Declare a package's parameter specs on an rclpy node, with descriptors (ROS side).

The values are first checked by :func:`absmc_common.parameters.validate`, the same check the
offline runner makes, so an unknown, mistyped or out-of-range value is refused at start-up
with one message naming it, before anything runs.
"""

import sys

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter

from absmc_common import graph
from absmc_common.parameters import ParameterError, short_repr, validate

_TYPES = {
    'bool': Parameter.Type.BOOL,
    'integer': Parameter.Type.INTEGER,
    'double': Parameter.Type.DOUBLE,
    'string': Parameter.Type.STRING,
    'double_array': Parameter.Type.DOUBLE_ARRAY,
    'integer_array': Parameter.Type.INTEGER_ARRAY,
    'string_array': Parameter.Type.STRING_ARRAY,
}

# Parameters that rclpy itself declares or interprets.
_BUILTIN_PREFIXES = ('use_sim_time', 'start_type_description_service', 'qos_overrides.')


def _descriptor(param):
    descriptor = ParameterDescriptor(
        name=param.name, type=_TYPES[param.kind].value, description=param.full_description,
        read_only=not param.dynamic)
    if param.kind == 'double' and (param.low is not None or param.high is not None):
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=-sys.float_info.max if param.low is None else float(param.low),
            to_value=sys.float_info.max if param.high is None else float(param.high))]
    elif param.kind == 'integer' and (param.low is not None or param.high is not None):
        descriptor.integer_range = [IntegerRange(
            from_value=-2**63 if param.low is None else int(param.low),
            to_value=2**63 - 1 if param.high is None else int(param.high))]
    return descriptor


def declare_parameters(node, specs):
    """Declare specs on node and return their validated values.

    Parameters
    ----------
    node : rclpy.node.Node
        A node created without automatic declaration of overrides.
    specs : sequence of absmc_common.parameters.Param
        Everything the node accepts.

    Returns
    -------
    dict
        Dotted name -> validated value.

    Raises
    ------
    ParameterError
        For an unknown parameter in the node's overrides, a wrong type or a value out of
        range; the message names the node and the parameter.
    """
    where = f'{node.get_name()}: '
    kinds = {param.name: param.kind for param in specs}
    overrides = {}
    for name, parameter in node._parameter_overrides.items():
        if name.startswith(_BUILTIN_PREFIXES):
            continue
        value = parameter.value
        # rcl cannot type an empty YAML list and hands it over unset: an empty array.
        if value is None and kinds.get(name, '').endswith('_array'):
            value = []
        overrides[name] = value
    values = validate(specs, overrides, where)
    for param in specs:
        value = values[param.name]
        if isinstance(value, list) and not value:
            # An empty list has no type of its own; declare the type, keep the value.
            node.declare_parameter(param.name, _TYPES[param.kind], _descriptor(param),
                                   ignore_override=True)
            continue
        node.declare_parameter(param.name, value, _descriptor(param), ignore_override=True)
    return values


# Keeps the start-up values and 99 changes for a subscriber that comes late (the recorder).
_CHANGES_QOS_DEPTH = 100


class ParameterChanges:
    """A node's accepted parameter changes, published with the sample they first apply to.

    On graph.TOPIC_PARAMETER_CHANGES (rcl_interfaces/msg/ParameterEvent, transient local):
    at construction the current values of the dynamic specs as ``new_parameters`` (stamp
    0), then, from :meth:`publish`, the changes accepted since the last sample as
    ``changed_parameters``, stamped with t_k of the first sample computed with them. rclpy's
    own /parameter_events stamps the node's clock at the time of the set, which may be one
    sample off the one the change first applies to, and lacks the old value.

    Parameters
    ----------
    node : rclpy.node.Node
        The node whose parameters were declared by :func:`declare_parameters`.
    specs : sequence of absmc_common.parameters.Param
        The node's specs.
    values : dict
        Their validated values at start.
    settable : callable, optional
        ``settable(name)``: whether the running node takes changes of that dynamic spec
        (those of the plugin that runs); default: every dynamic spec.
    """

    def __init__(self, node, specs, values, settable=None):
        from rcl_interfaces.msg import ParameterEvent
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        self._node = node
        self._event = ParameterEvent
        self._kinds = {param.name: param.kind for param in specs}
        self.pending = {}
        namespace = node.get_namespace().rstrip('/')
        self.node_name = f'{namespace}/{node.get_name()}'
        self._publisher = node.create_publisher(
            ParameterEvent, graph.TOPIC_PARAMETER_CHANGES, QoSProfile(
                history=HistoryPolicy.KEEP_LAST, depth=_CHANGES_QOS_DEPTH,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._publisher.publish(self._message(0, new_parameters=[
            self._parameter(param.name, values[param.name]) for param in specs
            if param.dynamic and (settable is None or settable(param.name))]))

    def _parameter(self, name, value):
        return Parameter(name, _TYPES[self._kinds[name]], value).to_parameter_msg()

    def _message(self, stamp_ns, **lists):
        from builtin_interfaces.msg import Time
        message = self._event(node=self.node_name, **lists)
        message.stamp = Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
        return message

    def add(self, name, old, new):
        """Note an accepted change (validated values); a second one before a sample wins."""
        first = self.pending.get(name, (old, new))[0]
        self.pending[name] = (first, new)

    def publish(self, sample, stamp_ns):
        """Publish and log the pending changes: sample k (stamp t_k in ns) was computed with them.

        Call after the step of that sample, only when :attr:`pending` is not empty.
        """
        changes, self.pending = self.pending, {}
        # set and set back between two samples: no change
        changes = {name: pair for name, pair in changes.items() if pair[0] != pair[1]}
        if not changes:
            return
        self._publisher.publish(self._message(stamp_ns, changed_parameters=[
            self._parameter(name, new) for name, (_, new) in changes.items()]))
        for name, (old, new) in changes.items():
            self._node.get_logger().info(
                f'{name} = {short_repr(new)} from sample {sample} on (ros2 param set; was '
                f'{short_repr(old)})')


def accept_updates(node, specs, values, apply, changes=None):
    """Let ``ros2 param set`` change the specs marked ``dynamic``, checked as at start-up.

    rclpy refuses the other specs itself (read-only) and a change of type. A dynamic value
    goes through :func:`absmc_common.parameters.validate` (the parameter file's messages),
    then ``apply(name, value)``, which may refuse it by raising ParameterError; a refusal's
    message is the reason ``ros2 param set`` prints. Called between two callbacks of the
    node's executor, so what ``apply`` changes holds from the next message on; an accepted
    change is noted in ``changes`` (:class:`ParameterChanges`), which the node publishes
    with the next sample it computes.

    Parameters
    ----------
    node : rclpy.node.Node
        The node whose parameters were declared by :func:`declare_parameters`.
    specs : sequence of absmc_common.parameters.Param
        The same specs.
    values : dict
        Their validated values (updated in place as changes are accepted).
    apply : callable
        ``apply(name, value)`` with the validated value.
    changes : ParameterChanges, optional
        Where accepted changes are noted.
    """
    from rcl_interfaces.msg import SetParametersResult

    dynamic = {param.name for param in specs if param.dynamic}
    where = f'{node.get_name()}: '

    def on_set(parameters):
        # rclpy holds number arrays as array.array: as lists, the parameter file's form.
        changed = {p.name: p.value.tolist() if hasattr(p.value, 'tolist') else p.value
                   for p in parameters if p.name in dynamic}
        applied = []
        try:
            checked = validate(specs, changed, where) if changed else {}
            for name in changed:
                apply(name, checked[name])
                applied.append(name)
        except ParameterError as error:
            # an atomic set of several refused as a whole: the ones applied are undone
            for name in reversed(applied):
                apply(name, values[name])
            return SetParametersResult(successful=False, reason=str(error))
        for name in changed:
            if changes is not None and checked[name] != values[name]:
                changes.add(name, values[name], checked[name])
            values[name] = checked[name]
        return SetParametersResult(successful=True)
    node.add_on_set_parameters_callback(on_set)


__all__ = ['accept_updates', 'declare_parameters', 'ParameterChanges', 'ParameterError']
