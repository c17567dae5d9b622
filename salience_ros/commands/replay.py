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
``salience-ros replay BAG [options] [--ros-args ...]``: run the replay node on a bag.

The options become the node's parameters (:func:`node_arguments`); only the options given are
passed, so the node's defaults (``config/replay_node.yaml``) hold for the rest. Arguments after
``--ros-args`` (``args.ros_args``) go to the node unchanged, e.g. ``--ros-args -r /a:=/b``.
"""

from __future__ import annotations

import argparse
import json

from ..io.parameters import default_parameters
from ..nodes import replay_node

HELP = 'play a rosbag2 bag (mcap or db3) as recorded, with /clock'
DESCRIPTION = (
    'Replay a rosbag2 bag (mcap or sqlite3) with its recorded timing. Arguments after --ros-args '
    'go to the replay node unchanged.'
)


def _number(text: str, *, kind=float, positive: bool = False):
    try:
        value = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'invalid {kind.__name__} value: {text!r}') from None
    if positive and not value > 0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {value}')
    if not positive and not value >= 0:
        raise argparse.ArgumentTypeError(f'must be >= 0, got {value}')
    return value


def _positive(text: str) -> float:
    return _number(text, positive=True)


def _non_negative(text: str) -> float:
    return _number(text)


def _depth(text: str) -> int:
    return _number(text, kind=int, positive=True)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the options of ``salience-ros replay``.

    Every default is the node's (None here = not given).
    """
    d = default_parameters(replay_node.NAME)
    parser.add_argument('bag', metavar='BAG', help='bag directory or .mcap/.db3 file')
    parser.add_argument(
        '--rate',
        type=_positive,
        help=f'speed factor, > 0 (default {d["rate"]}; 1.0 = recorded timing)',
    )
    parser.add_argument('--topics', nargs='+', metavar='T', help='topics to play (default: all)')
    parser.add_argument('--remap', nargs='+', metavar='FROM:=TO', help='publish topic FROM on TO')
    parser.add_argument(
        '--start-offset',
        type=_non_negative,
        metavar='S',
        help='skip the first S seconds of the bag',
    )
    parser.add_argument('--loop', action='store_true', default=None, help='play again and again')
    parser.add_argument(
        '--no-clock', action='store_true', default=None, help='do not publish /clock'
    )
    parser.add_argument(
        '--wait-for-subscribers',
        type=_non_negative,
        metavar='SEC',
        help='wait up to SEC s for a subscriber on every topic before starting',
    )
    parser.add_argument(
        '--qos-depth',
        type=_depth,
        metavar='N',
        help=f'keep-last depth of the reliable publishers (default {d["qos_depth"]})',
    )


def _float_text(value: float) -> str:
    text = repr(float(value))
    return text if any(c in text for c in '.einf') else text + '.0'


def node_arguments(args: argparse.Namespace) -> list[str]:
    """
    Return the replay node's ``--ros-args -p name:=value ...`` for the options given.

    Then ``args.ros_args``.
    """
    params = [f'bag_path:={json.dumps(args.bag)}']
    if args.rate is not None:
        params.append(f'rate:={_float_text(args.rate)}')
    if args.start_offset is not None:
        params.append(f'start_offset:={_float_text(args.start_offset)}')
    if args.loop:
        params.append('loop:=true')
    if args.no_clock:
        params.append('publish_clock:=false')
    if args.wait_for_subscribers is not None:
        params.append(f'wait_for_subscribers:={_float_text(args.wait_for_subscribers)}')
    if args.qos_depth is not None:
        params.append(f'qos_depth:={args.qos_depth}')
    if args.topics:
        params.append(f'topics:={json.dumps(args.topics)}')
    if args.remap:
        params.append(f'remap:={json.dumps(args.remap)}')
    extra = list(getattr(args, 'ros_args', None) or [])
    if extra[:1] == ['--ros-args']:
        extra = extra[1:]
    return ['--ros-args', *(item for param in params for item in ('-p', param)), *extra]


def main(args: argparse.Namespace) -> int:
    """Run the replay node in this process; its exit code (0 done or interrupted, 2 bad input)."""
    return replay_node.main([replay_node.NAME, *node_arguments(args)])
