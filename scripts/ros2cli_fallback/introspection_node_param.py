# Copyright 2025 ABSMC maintainers
# Licensed under the Apache License, Version 2.0.
"""The node and param verbs of the fallback `ros2`: node list and info; param list, get,
set, describe and dump (through the nodes' parameter services).

Beside ros2_introspection.py (the graph node these verbs share).
"""

import array
import sys

from ros2_introspection import (absolute_node_name, GraphNode, has_node, SERVICE_TIMEOUT_S,
                                split_node_name, VerbError)
import yaml


# --- node ------------------------------------------------------------------------------
def node_list(args):
    with GraphNode(args.spin_time) as graph:
        names = graph.node_names(args.all)
    if args.count_nodes:
        print(len(names))
    else:
        for name in names:
            print(name)
    return 0


def _print_names_and_types(items, include_hidden):
    lines = [f'    {name}: {", ".join(types)}' for name, types in sorted(items)
             if include_hidden or not any(p.startswith('_') for p in name.split('/'))]
    print(*lines, sep='\n')


def node_info(args):
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        full = absolute_node_name(args.node_name)
        if not graph.wait_for_node(full, 0.0):
            raise VerbError(f"Unable to find node '{args.node_name}'")
        namespace, name = split_node_name(full)
        node = graph.node
        print(full)
        hidden = args.include_hidden
        sections = (
            ('Subscribers', node.get_subscriber_names_and_types_by_node),
            ('Publishers', node.get_publisher_names_and_types_by_node),
            ('Service Servers', node.get_service_names_and_types_by_node),
            ('Service Clients', node.get_client_names_and_types_by_node),
        )
        for title, query in sections:
            print(f'  {title}:')
            _print_names_and_types(query(name, namespace), hidden)
        # Actions: rclpy offers no action graph query without rclpy.action's extension;
        # this graph has none, and the sections keep ros2cli's layout.
        for title in ('Action Servers', 'Action Clients'):
            print(f'  {title}:')
            print()
    return 0


# --- param -----------------------------------------------------------------------------
PARAMETER_TYPES = {0: 'not set', 1: 'boolean', 2: 'integer', 3: 'double', 4: 'string',
                   5: 'byte array', 6: 'boolean array', 7: 'integer array',
                   8: 'double array', 9: 'string array'}
GET_LABELS = {1: ('Boolean value is:', 'bool_value'),
              2: ('Integer value is:', 'integer_value'),
              3: ('Double value is:', 'double_value'),
              4: ('String value is:', 'string_value'),
              5: ('Byte values are:', 'byte_array_value'),
              6: ('Boolean values are:', 'bool_array_value'),
              7: ('Integer values are:', 'integer_array_value'),
              8: ('Double values are:', 'double_array_value'),
              9: ('String values are:', 'string_array_value')}


def _call(graph, srv_type, node_name, service, request):
    client = graph.node.create_client(srv_type, f'{node_name}/{service}')
    try:
        if not client.wait_for_service(timeout_sec=SERVICE_TIMEOUT_S):
            raise VerbError(f"Could not reach service '{node_name}/{service}'")
        future = client.call_async(request)
        graph.spin_until(future, SERVICE_TIMEOUT_S)
        if not future.done():
            raise VerbError(f"Service '{node_name}/{service}' did not answer within "
                            f'{SERVICE_TIMEOUT_S} s')
        return future.result()
    finally:
        graph.node.destroy_client(client)


def _list_names(graph, node_name, prefixes=()):
    from rcl_interfaces.srv import ListParameters
    request = ListParameters.Request(prefixes=list(prefixes))
    return sorted(_call(graph, ListParameters, node_name, 'list_parameters', request)
                  .result.names)


def _get_values(graph, node_name, names):
    from rcl_interfaces.srv import GetParameters
    return _call(graph, GetParameters, node_name, 'get_parameters',
                 GetParameters.Request(names=list(names))).values


def _describe(graph, node_name, names):
    from rcl_interfaces.srv import DescribeParameters
    return _call(graph, DescribeParameters, node_name, 'describe_parameters',
                 DescribeParameters.Request(names=list(names))).descriptors


def python_value(value):
    """The Python value of an rcl_interfaces/ParameterValue (None when not set)."""
    if value.type not in GET_LABELS:
        return None
    result = getattr(value, GET_LABELS[value.type][1])
    if isinstance(result, array.array) or type(result).__module__ == 'numpy':
        result = result.tolist()
    return list(result) if isinstance(result, (list, tuple)) else result


def _node_for_param(graph, args):
    full = absolute_node_name(args.node_name)
    if not graph.wait_for_node(full, getattr(args, 'timeout', 0.0)):
        raise VerbError('Node not found')
    return full


def param_list(args):
    with GraphNode(args.spin_time, has_node(args.node_name) if args.node_name else None) \
            as graph:
        if args.node_name:
            nodes = [_node_for_param(graph, args)]
        else:
            services = {n for n, _ in graph.node.get_service_names_and_types()}
            nodes = [n for n in graph.node_names(args.include_hidden_nodes)
                     if f'{n}/list_parameters' in services]
        for node_name in nodes:
            names = _list_names(graph, node_name, args.param_prefixes)
            if not args.node_name:
                print(f'{node_name}:')
            types = {}
            if args.param_type and names:
                types = {d.name: PARAMETER_TYPES.get(d.type, 'unknown')
                         for d in _describe(graph, node_name, names)}
            for name in names:
                print(f'  {name} (type: {types[name]})' if args.param_type else f'  {name}')
    return 0


def param_get(args):
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        node_name = _node_for_param(graph, args)
        values = _get_values(graph, node_name, [args.parameter_name])
    if not values:
        raise VerbError('Parameter not set')
    value = values[0]
    if value.type == 0:
        print('Parameter not set.')
        return 0
    label = GET_LABELS.get(value.type, (None,))[0]
    if label is None:
        raise VerbError(f"Unknown parameter type '{value.type}'")
    # Printed as rclpy holds it (array('d', [...]) for numbers), as ros2cli prints it.
    result = getattr(value, GET_LABELS[value.type][1])
    print(result if args.hide_type else f'{label} {result}')
    return 0


def param_set(args):
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import get_parameter_value
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        node_name = _node_for_param(graph, args)
        parameter = Parameter(name=args.parameter_name,
                              value=get_parameter_value(string_value=args.value))
        response = _call(graph, SetParameters, node_name, 'set_parameters',
                         SetParameters.Request(parameters=[parameter]))
    result = response.results[0]
    # As ros2cli: a refusal is reported on stderr, and the exit status stays 0.
    if result.successful:
        print('Set parameter successful' + (': ' + result.reason if result.reason else ''))
    else:
        print('Setting parameter failed' + (': ' + result.reason if result.reason else ''),
              file=sys.stderr)
    return 0


def param_describe(args):
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        node_name = _node_for_param(graph, args)
        descriptors = _describe(graph, node_name, args.parameter_names)
    for descriptor in descriptors:
        print('Parameter name:', descriptor.name)
        print('  Type:', PARAMETER_TYPES.get(descriptor.type, 'unknown'))
        if descriptor.description:
            print('  Description:', descriptor.description)
        print('  Constraints:')
        if descriptor.read_only:
            print('    Read only: true')
        ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
        if ranges:
            print('    Min value:', ranges[0].from_value)
            print('    Max value:', ranges[0].to_value)
            if ranges[0].step:
                print('    Step:', ranges[0].step)
        if descriptor.additional_constraints:
            print('    Additional constraints:', descriptor.additional_constraints)
    return 0


def param_dump(args):
    with GraphNode(args.spin_time, has_node(args.node_name)) as graph:
        node_name = _node_for_param(graph, args)
        names = _list_names(graph, node_name)
        values = _get_values(graph, node_name, names) if names else []
    parameters = {}
    for name, value in zip(names, values):
        # Dotted names nest, as ros2cli writes them (and as rcl reads them back).
        target = parameters
        *parents, leaf = name.split('.')
        for parent in parents:
            target = target.setdefault(parent, {})
        target[leaf] = python_value(value)
    print(yaml.dump({node_name: {'ros__parameters': parameters}}, default_flow_style=False))
    return 0
