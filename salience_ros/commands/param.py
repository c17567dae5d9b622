# Copyright 2026 The salience_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
``salience-ros param list|get|set``.

A running node's parameters, as ``ros2 param`` shows and sets them.

The same verbs, arguments and output as ``ros2 param`` of a full ROS 2 install: ``list`` prints
the names sorted with a two-space indent, ``get`` prints ``Double value is: 1.0``, ``Double values
are: array('d', [...])`` and so on, ``set`` reads VALUE as YAML (``3`` an integer, ``3.0`` a
double, ``[0.0, 1.0]`` a double array) and prints ``Set parameter successful`` or ``Setting
parameter failed: <the node's reason>`` (then exit 1). A node that is not found: one line, exit 1.
"""

from __future__ import annotations

import sys

from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import DescribeParameters
from rclpy.parameter import get_parameter_value

from .graph_client import add_spin_time, ClientNode, graph_command, seconds_argument

HELP = "list, get and set a running node's parameters (as 'ros2 param')"
DESCRIPTION = (
    "A running node's parameters, with the verbs, arguments and output of 'ros2 param'. The node "
    "is looked for on this shell's ROS_DOMAIN_ID."
)

#: ParameterType -> (ros2 param get's label, the ParameterValue field holding the value).
_GET_LABELS = {
    ParameterType.PARAMETER_BOOL: ('Boolean value is:', 'bool_value'),
    ParameterType.PARAMETER_INTEGER: ('Integer value is:', 'integer_value'),
    ParameterType.PARAMETER_DOUBLE: ('Double value is:', 'double_value'),
    ParameterType.PARAMETER_STRING: ('String value is:', 'string_value'),
    ParameterType.PARAMETER_BYTE_ARRAY: ('Byte values are:', 'byte_array_value'),
    ParameterType.PARAMETER_BOOL_ARRAY: ('Boolean values are:', 'bool_array_value'),
    ParameterType.PARAMETER_INTEGER_ARRAY: ('Integer values are:', 'integer_array_value'),
    ParameterType.PARAMETER_DOUBLE_ARRAY: ('Double values are:', 'double_array_value'),
    ParameterType.PARAMETER_STRING_ARRAY: ('String values are:', 'string_array_value'),
}
#: ParameterType -> the words of ``ros2 param list --param-type``.
TYPE_NAMES = {
    ParameterType.PARAMETER_BOOL: 'boolean',
    ParameterType.PARAMETER_INTEGER: 'integer',
    ParameterType.PARAMETER_DOUBLE: 'double',
    ParameterType.PARAMETER_STRING: 'string',
    ParameterType.PARAMETER_BYTE_ARRAY: 'byte array',
    ParameterType.PARAMETER_BOOL_ARRAY: 'boolean array',
    ParameterType.PARAMETER_INTEGER_ARRAY: 'integer array',
    ParameterType.PARAMETER_DOUBLE_ARRAY: 'double array',
    ParameterType.PARAMETER_STRING_ARRAY: 'string array',
    ParameterType.PARAMETER_NOT_SET: 'not set',
}


def add_node_timeout(parser) -> None:
    """``--timeout N``: how long ``ros2 param get/set`` wait for the node to be discovered."""
    parser.add_argument(
        '--timeout',
        type=seconds_argument,
        default=2.0,
        metavar='N',
        help='wait for N seconds until node becomes available (default %(default)g sec)',
    )


def add_arguments(parser) -> None:
    verbs = parser.add_subparsers(dest='verb', metavar='VERB', required=True)
    lister = verbs.add_parser(
        'list',
        help='output a list of available parameters',
        description='The parameter names of a node (of every node without NODE), sorted.',
    )
    lister.add_argument(
        'node_name', nargs='?', metavar='NODE', help='name of the ROS node (default: every node)'
    )
    lister.add_argument(
        '--param-type', action='store_true', help='print parameter types with parameter names'
    )
    add_spin_time(lister, 2.0, 'the node(s)')
    getter = verbs.add_parser(
        'get', help='get parameter', description="Print a parameter's value and type."
    )
    getter.add_argument('node_name', metavar='NODE', help='name of the ROS node')
    getter.add_argument('parameter_name', metavar='NAME', help='name of the parameter')
    getter.add_argument('--hide-type', action='store_true', help='hide the type information')
    add_node_timeout(getter)
    setter = verbs.add_parser(
        'set',
        help='set parameter',
        description="Set a parameter; VALUE is YAML, as 'ros2 param set' reads it: 3 is an "
        "integer, 3.0 a double, '[0.0, 1.0]' a double array, true a boolean.",
    )
    setter.add_argument('node_name', metavar='NODE', help='name of the ROS node')
    setter.add_argument('parameter_name', metavar='NAME', help='name of the parameter')
    setter.add_argument('value', metavar='VALUE', help='value of the parameter (YAML)')
    add_node_timeout(setter)


def value_line(value, *, hide_type: bool = False) -> str:
    """Return a ``ParameterValue`` as ``ros2 param get`` prints it."""
    if value.type == ParameterType.PARAMETER_NOT_SET:
        return 'None' if hide_type else 'Parameter not set.'
    if value.type not in _GET_LABELS:
        raise ValueError(f"Unknown parameter type '{value.type}'")
    label, field = _GET_LABELS[value.type]
    data = getattr(value, field)
    return str(data) if hide_type else f'{label} {data}'


def report_set_result(result) -> int:
    """Print a ``SetParametersResult`` as ``ros2 param set`` does; 0 when accepted, else 1."""
    if result.successful:
        print('Set parameter successful' + (f': {result.reason}' if result.reason else ''))
        return 0
    print(
        'Setting parameter failed' + (f': {result.reason}' if result.reason else ''),
        file=sys.stderr,
    )
    return 1


def _list(args) -> int:
    with ClientNode(args) as client:
        if args.node_name:
            nodes = [client.wait_for_node(args.node_name, args.spin_time)]
        else:
            client.spin_until(lambda: False, args.spin_time)
            nodes = sorted(client.node_names())
        for node in nodes:
            names = client.list_parameters(node)
            types = {}
            if args.param_type and names:
                described = client.call(
                    DescribeParameters,
                    f'{node}/describe_parameters',
                    DescribeParameters.Request(names=names),
                )
                types = {
                    d.name: TYPE_NAMES.get(d.type, str(d.type)) for d in described.descriptors
                }
            if not args.node_name:
                print(f'{node}:')
            for name in names:
                print(
                    f'  {name} (type: {types.get(name, "not set")})'
                    if args.param_type
                    else f'  {name}'
                )
    return 0


def _get(args) -> int:
    with ClientNode(args) as client:
        node = client.wait_for_node(args.node_name, args.timeout)
        (value,) = client.get_parameters(node, [args.parameter_name])
    print(value_line(value, hide_type=args.hide_type))
    return 0


def _set(args) -> int:
    value = get_parameter_value(args.value)
    with ClientNode(args) as client:
        node = client.wait_for_node(args.node_name, args.timeout)
        result = client.set_parameter(node, args.parameter_name, value)
    return report_set_result(result)


@graph_command
def main(args) -> int:
    return {'list': _list, 'get': _get, 'set': _set}[args.verb](args)
