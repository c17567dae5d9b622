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
``salience-ros mask get|set NODE``.

A running SeqSLAM node's region mask (its ``mask`` parameter).

``get`` prints the ``mask_rows`` x ``mask_cols`` weights one row per line, top row first, as a
YAML list of rows (so ``mask get NODE > m.yaml`` is a file ``mask set NODE --file m.yaml`` reads
back). ``set`` reads the weights from ``--file`` (``.npy``, or YAML: a list or a mapping with
``mask``, as the node's ``mask_file`` parameter) or a comma list ``W,W,...`` and always sends
them as doubles (a DOUBLE_ARRAY, never an integer array: ``1,0`` is ``[1.0, 0.0]``); the node
checks them and its answer is printed as ``param set`` prints it (exit 1 when it refuses).
"""

from __future__ import annotations

from rcl_interfaces.msg import ParameterType, ParameterValue

from .graph_client import ClientNode, graph_command, GraphError
from .param import add_node_timeout, report_set_result
from ..io.parameters import mask_from_file

HELP = "get or set a running SeqSLAM node's region mask"
DESCRIPTION = (
    "Print a running SeqSLAM node's region mask (mask_rows x mask_cols weights), or set it from a "
    ".npy/.yaml file or a comma list; the node's accept or reject reason is printed."
)


def add_arguments(parser) -> None:
    verbs = parser.add_subparsers(dest='verb', metavar='VERB', required=True)
    getter = verbs.add_parser(
        'get',
        help='print the mask in force, one row per line',
        description="Print the node's mask as a YAML list of rows (top row first).",
    )
    getter.add_argument(
        'node_name',
        metavar='NODE',
        help='name of the SeqSLAM node, e.g. /seqslam_node or /robot1/seqslam_node',
    )
    add_node_timeout(getter)
    setter = verbs.add_parser(
        'set',
        help='set the mask from a file or a comma list',
        description='Send new region weights (row-major, mask_rows*mask_cols of them) to '
        'the node as doubles; the node keeps its old mask when it refuses.',
    )
    setter.add_argument(
        'node_name',
        metavar='NODE',
        help='name of the SeqSLAM node, e.g. /seqslam_node or /robot1/seqslam_node',
    )
    source = setter.add_mutually_exclusive_group(required=True)
    source.add_argument(
        'weights', nargs='?', metavar='W,W,...', help='the weights, row-major, comma separated'
    )
    source.add_argument('--file', metavar='MASK', help='weights from a .npy or .yaml file')
    add_node_timeout(setter)


def parse_weights(text: str) -> list[float]:
    """``'1,0.5, 0'`` -> ``[1.0, 0.5, 0.0]``; ValueError naming the item that is not a number."""
    weights = []
    for k, item in enumerate(text.split(',')):
        try:
            weights.append(float(item))
        except ValueError:
            raise ValueError(f'W,W,...: item {k + 1} ({item.strip()!r}) is not a number') from None
    return weights


def format_mask(weights, *, rows: int, cols: int, node: str) -> str:
    """
    Return the mask as a YAML list of ``rows`` rows of ``cols`` weights.

    Exact: Python's shortest repr.
    """
    lines = [f'# {node} mask: {rows} x {cols} region weights, top row first']
    for r in range(rows):
        lines.append(
            '- [' + ', '.join(repr(float(w)) for w in weights[r * cols:(r + 1) * cols]) + ']'
        )
    return '\n'.join(lines)


def _get(args) -> int:
    with ClientNode(args) as client:
        node = client.wait_for_node(args.node_name, args.timeout)
        mask, rows, cols = client.get_parameters(node, ['mask', 'mask_rows', 'mask_cols'])
    if (mask.type, rows.type, cols.type) != (
        ParameterType.PARAMETER_DOUBLE_ARRAY,
        ParameterType.PARAMETER_INTEGER,
        ParameterType.PARAMETER_INTEGER,
    ):
        raise GraphError(
            f'{node} has no region mask (mask, mask_rows, mask_cols are not doubles, int, int)'
        )
    weights = list(mask.double_array_value)
    if len(weights) != rows.integer_value * cols.integer_value:
        raise GraphError(
            f'{node}: mask has {len(weights)} weights but mask_rows x mask_cols is '
            f'{rows.integer_value} x {cols.integer_value}'
        )
    print(format_mask(weights, rows=rows.integer_value, cols=cols.integer_value, node=node))
    return 0


def _set(args) -> int:
    weights = [
        float(w) for w in (mask_from_file(args.file) if args.file else parse_weights(args.weights))
    ]
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=weights)
    with ClientNode(args) as client:
        node = client.wait_for_node(args.node_name, args.timeout)
        result = client.set_parameter(node, 'mask', value)
    return report_set_result(result)


@graph_command
def main(args) -> int:
    return {'get': _get, 'set': _set}[args.verb](args)
