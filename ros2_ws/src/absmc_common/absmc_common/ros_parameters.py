"""Declare a package's parameter specs on an rclpy node, with descriptors (ROS side).

The values are first checked by :func:`absmc_common.parameters.validate`, the same check the
offline runner makes, so an unknown, mistyped or out-of-range value is refused at start-up
with one message naming it, before anything runs.
"""

import sys

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter

from absmc_common.parameters import ParameterError, validate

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


def accept_updates(node, specs, values, apply):
    """Let ``ros2 param set`` change the specs marked ``dynamic``, checked as at start-up.

    rclpy refuses the other specs itself (read-only) and a change of type. A dynamic value
    goes through :func:`absmc_common.parameters.validate` (the parameter file's messages),
    then ``apply(name, value)``, which may refuse it by raising ParameterError; a refusal's
    message is the reason ``ros2 param set`` prints. Called between two callbacks of the
    node's executor, so what ``apply`` changes holds from the next message on.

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
    """
    from rcl_interfaces.msg import SetParametersResult

    dynamic = {param.name for param in specs if param.dynamic}
    where = f'{node.get_name()}: '

    def on_set(parameters):
        # rclpy holds number arrays as array.array: as lists, the parameter file's form.
        changed = {p.name: p.value.tolist() if hasattr(p.value, 'tolist') else p.value
                   for p in parameters if p.name in dynamic}
        try:
            checked = validate(specs, changed, where) if changed else {}
            for name in changed:
                apply(name, checked[name])
        except ParameterError as error:
            return SetParametersResult(successful=False, reason=str(error))
        values.update({name: checked[name] for name in changed})
        return SetParametersResult(successful=True)
    node.add_on_set_parameters_callback(on_set)


__all__ = ['accept_updates', 'declare_parameters', 'ParameterError']
