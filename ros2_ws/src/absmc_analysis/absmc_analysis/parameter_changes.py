"""The parameter changes a run's bag recorded: what changed, on which node, from which sample.

The controller and observer nodes publish on absmc_common.graph.TOPIC_PARAMETER_CHANGES
(rcl_interfaces/msg/ParameterEvent; absmc_ros.ros_parameters.ParameterChanges): once at
start their settable parameters as ``new_parameters`` (stamp 0), then each accepted
``ros2 param set`` as ``changed_parameters`` stamped with t_k of the first sample computed
with the new value. The old value of a change is the node's previous value of that
parameter: from its start-up message, else from the change before; None when the bag has
neither (ROS-free).
"""

import math

from absmc_common.graph import TOPIC_PARAMETER_CHANGES
from absmc_common.timing import NS_PER_S

# rcl_interfaces/msg/ParameterType: the field of ParameterValue holding each type's value.
_VALUE_FIELDS = {1: 'bool_value', 2: 'integer_value', 3: 'double_value', 4: 'string_value',
                 5: 'byte_array_value', 6: 'bool_array_value', 7: 'integer_array_value',
                 8: 'double_array_value', 9: 'string_array_value'}


def parameter_value(value):
    """A decoded rcl_interfaces/msg/ParameterValue as a JSON value (None: not set)."""
    name = _VALUE_FIELDS.get(int(value.type))
    if name is None:
        return None
    field = getattr(value, name)
    if hasattr(field, 'tolist'):        # rosbags decodes number arrays as ndarray
        return field.tolist()
    if isinstance(field, (list, tuple)):
        return list(field)
    return field


def parameter_changes(data, sample_period):
    """The recorded changes, in the order they took effect.

    Parameters
    ----------
    data : absmc_analysis.bag_decode.BagData
        A bag read with TOPIC_PARAMETER_CHANGES among its topics.
    sample_period : float
        Ts in s, to name the sample of each change.

    Returns
    -------
    list of dict
        ``time`` (s, t_k of the first sample computed with the new value), ``sample`` (k),
        ``node``, ``name``, ``old`` and ``new`` (as the parameter file writes them; old is
        None when the bag does not say); empty when no change was recorded.
    """
    if TOPIC_PARAMETER_CHANGES not in data:
        return []
    events = []
    for index, message in enumerate(data[TOPIC_PARAMETER_CHANGES].messages or []):
        stamp_ns = int(message.stamp.sec) * NS_PER_S + int(message.stamp.nanosec)
        events.append((stamp_ns, index, message))
    events.sort(key=lambda event: event[:2])   # two nodes' messages interleave as received
    current = {}
    changes = []
    for stamp_ns, _, message in events:
        node = message.node
        for parameter in message.new_parameters:
            current[(node, parameter.name)] = parameter_value(parameter.value)
        for parameter in message.changed_parameters:
            new = parameter_value(parameter.value)
            changes.append({
                'time': stamp_ns / NS_PER_S,
                'sample': int(round(stamp_ns / (sample_period * NS_PER_S))),
                'node': node, 'name': parameter.name,
                'old': current.get((node, parameter.name)), 'new': new})
            current[(node, parameter.name)] = new
    return changes


def _short(value):
    if isinstance(value, float):
        return f'{value:.6g}' if math.isfinite(value) else str(value)
    if isinstance(value, list):
        return '[' + ', '.join(_short(item) for item in value) + ']'
    return '?' if value is None else str(value)


def format_changes(changes):
    """One line per change: ``t = 1.234 s (sample 1234) /node name: old -> new``."""
    return [f't = {change["time"]:.6g} s (sample {change["sample"]}) {change["node"]} '
            f'{change["name"]}: {_short(change["old"])} -> {_short(change["new"])}'
            for change in changes]
