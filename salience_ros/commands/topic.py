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
``salience-ros topic list|echo``.

The graph's topics and their messages, as ``ros2 topic`` shows them.

``list`` prints the topic names sorted (``-t`` adds the types in brackets, ``-c`` only counts
them). ``echo TOPIC`` prints each message in the ``ros2 topic echo`` YAML layout (fields in
message order, arrays and strings cut after ``--truncate-length`` items with ``'...'``), each
followed by a ``---`` line; ``--once`` stops after the first, ``--count N`` after N, else Ctrl-C
ends it (exit 0). The type is the graph's (waiting up to ``--spin-time`` s for the topic and a
publisher to appear; a topic that never appears is one line and exit 1), and the QoS is matched
to the publishers as ``ros2 topic echo`` does: reliable when all of them are, transient local
when all of them are, so the latched ``/salience/mask`` shows the mask in force at once.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from rclpy.expand_topic_name import expand_topic_name
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    qos_profile_sensor_data,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
from rclpy.validate_full_topic_name import validate_full_topic_name
import yaml

from .graph_client import add_spin_time, ClientNode, graph_command, GraphError

HELP = "list the graph's topics, print a topic's messages (as 'ros2 topic')"
DESCRIPTION = (
    "The graph's topics and their messages, with the verbs, arguments and output of 'ros2 topic', "
    'on '
    "this shell's ROS_DOMAIN_ID."
)
#: Arrays, bytes and strings longer than this are cut (``ros2 topic echo``'s default).
DEFAULT_TRUNCATE_LENGTH = 128


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be an integer >= 1, got {text!r}')
    return value


def _length(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError('value must be non-negative integer')
    return value


def add_arguments(parser) -> None:
    verbs = parser.add_subparsers(dest='verb', metavar='VERB', required=True)
    lister = verbs.add_parser(
        'list',
        help='output a list of available topics',
        description='The topics of the graph, sorted by name.',
    )
    lister.add_argument(
        '-t', '--show-types', action='store_true', help='additionally show the topic type'
    )
    lister.add_argument(
        '-c',
        '--count-topics',
        action='store_true',
        help='only display the number of topics discovered',
    )
    lister.add_argument(
        '--include-hidden-topics', action='store_true', help='consider hidden topics as well'
    )
    add_spin_time(lister, 1.0, 'the graph')
    echo = verbs.add_parser(
        'echo',
        help='output messages from a topic',
        description="Print a topic's messages in YAML, each followed by a '---' line.",
    )
    echo.add_argument(
        'topic_name',
        metavar='TOPIC',
        help="name of the ROS topic to listen to (e.g. '/place_match')",
    )
    echo.add_argument(
        'message_type',
        nargs='?',
        metavar='TYPE',
        help="type of the ROS message (e.g. 'geometry_msgs/msg/PointStamped'; default: the "
        "graph's)",
    )
    stop = echo.add_mutually_exclusive_group()
    stop.add_argument(
        '--once', action='store_true', help='print the first message received and then exit'
    )
    stop.add_argument('--count', type=_count, metavar='N', help='print N messages and then exit')
    echo.add_argument(
        '--full-length',
        '-f',
        action='store_true',
        help='output all elements of arrays, bytes and strings (default: cut after '
        '--truncate-length)',
    )
    echo.add_argument(
        '--truncate-length',
        '-l',
        type=_length,
        default=DEFAULT_TRUNCATE_LENGTH,
        metavar='N',
        help='the length to truncate arrays, bytes and strings to (default: %(default)s)',
    )
    echo.add_argument(
        '--qos-depth', type=_count, metavar='N', help='queue size of the subscription (default 5)'
    )
    echo.add_argument(
        '--qos-reliability',
        choices=('reliable', 'best_effort'),
        help='default: reliable when every publisher is',
    )
    echo.add_argument(
        '--qos-durability',
        choices=('transient_local', 'volatile'),
        help='default: transient_local when every publisher is',
    )
    add_spin_time(echo, 5.0, 'the topic and its publishers')


# -- messages as YAML --------------------------------------------------------
def _plain(value, limit: int | None):
    """
    Return a message field as plain Python data for YAML.

    Nested messages as dicts, arrays as lists.
    """
    if isinstance(value, bytes):
        text = ''.join(chr(c) for c in value)
        return text[:limit] + '...' if limit is not None and len(text) > limit else text
    if isinstance(value, str):
        return value[:limit] + '...' if limit is not None and len(value) > limit else value
    if isinstance(value, (bool, int, float)):
        return value
    if hasattr(value, 'item') and not hasattr(value, '__len__'):  # a numpy scalar
        return value.item()
    if hasattr(value, 'get_fields_and_field_types'):
        return message_to_dict(value, limit)
    items = list(value)  # array.array, numpy array, list, tuple
    if limit is not None and len(items) > limit:
        return [_plain(v, limit) for v in items[:limit]] + ['...']
    return [_plain(v, limit) for v in items]


def message_to_dict(message, truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH) -> dict:
    """
    Return a message as a dict of its fields in message order.

    What ``ros2 topic echo`` dumps.
    """
    return {
        name: _plain(getattr(message, name), truncate_length)
        for name in message.get_fields_and_field_types()
    }


def message_to_yaml(message, truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH) -> str:
    """
    Return a message in the ``ros2 topic echo`` YAML layout.

    Block style, fields in message order.
    """
    return yaml.dump(
        message_to_dict(message, truncate_length),
        allow_unicode=True,
        width=sys.maxsize,
        sort_keys=False,
        default_flow_style=False,
    )


# -- helpers -----------------------------------------------------------------
def full_topic_name(name: str) -> str:
    """
    ``name`` expanded as a topic of a node in ``/`` (``place_match`` -> ``/place_match``).

    ValueError naming it when it is not a valid topic name.
    """
    try:
        expanded = expand_topic_name(name, 'salience_ros_cli', '/')
        validate_full_topic_name(expanded)
    # rclpy's name exceptions have no common ValueError base.
    except Exception as error:  # noqa: BLE001
        reason = ' '.join(
            word for word in str(error).split() if word != '^'
        )  # rclpy points at the spot
        raise ValueError(f'TOPIC {name!r} is not a valid topic name: {reason}') from None
    return expanded


def message_class(type_name: str):
    """
    Return the Python class of ``pkg/msg/Name`` (or ``pkg/Name``).

    ValueError naming it when it is not installed.
    """
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"message type {type_name!r} is not 'package/msg/Name'")
    try:
        return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
    except (ImportError, AttributeError):
        raise ValueError(
            f'message type {type_name!r} is not installed in this environment'
        ) from None


def matched_qos(node, topic: str, args) -> QoSProfile:
    """
    ``ros2 topic echo``'s choice.

    Sensor data QoS, reliable / transient local when every publisher is (the ``--qos-*`` options
    override).
    """
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=args.qos_depth or qos_profile_sensor_data.depth,
        reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )
    publishers = node.get_publishers_info_by_topic(topic)
    if publishers:
        reliable = sum(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
        latched = sum(
            p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers
        )
        if reliable == len(publishers):
            qos.reliability = ReliabilityPolicy.RELIABLE
        elif reliable:
            print(
                'Some, but not all, publishers are offering QoSReliabilityPolicy.RELIABLE. '
                'Falling back to '
                'QoSReliabilityPolicy.BEST_EFFORT as it will connect to all publishers',
                file=sys.stderr,
            )
        if latched == len(publishers):
            qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
        elif latched:
            print(
                'Some, but not all, publishers are offering QoSDurabilityPolicy.TRANSIENT_LOCAL. '
                'Falling back '
                'to QoSDurabilityPolicy.VOLATILE as it will connect to all publishers',
                file=sys.stderr,
            )
    if args.qos_reliability:
        qos.reliability = ReliabilityPolicy[args.qos_reliability.upper()]
    if args.qos_durability:
        qos.durability = DurabilityPolicy[args.qos_durability.upper()]
    return qos


# -- verbs -------------------------------------------------------------------
def _list(args) -> int:
    with ClientNode(args) as client:
        client.spin_until(lambda: False, args.spin_time)
        topics = sorted(
            (name, types)
            for name, types in client.node.get_topic_names_and_types()
            if args.include_hidden_topics or not topic_or_service_is_hidden(name)
        )
    if args.count_topics:
        print(len(topics))
    for name, types in [] if args.count_topics else topics:
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def _wait_for_publisher(client, topic: str, timeout: float) -> list[str]:
    """
    Return the types of ``topic`` once it has a publisher.

    After ``timeout`` s, once it is known at all.
    """

    def types() -> list[str]:
        return dict(client.node.get_topic_names_and_types()).get(topic, [])

    client.spin_until(lambda: types() and client.node.count_publishers(topic) > 0, timeout)
    return types()


def _echo(args) -> int:
    topic = full_topic_name(args.topic_name)
    given = message_class(args.message_type) if args.message_type else None
    limit = None if args.full_length else args.truncate_length
    wanted = 1 if args.once else args.count
    printed = 0

    def on_message(message) -> None:
        nonlocal printed
        if wanted is None or printed < wanted:
            print(message_to_yaml(message, limit), end='---\n', flush=True)
            printed += 1

    try:
        with ClientNode(args) as client:
            types = _wait_for_publisher(client, topic, args.spin_time)
            if given is None:
                if not types:
                    raise GraphError(
                        f'topic {topic} not found within {args.spin_time:g} s on ROS domain '
                        f"{client.domain} ('salience-ros topic list' shows the topics there are)"
                    )
                if len(types) > 1:
                    raise GraphError(
                        f"Cannot echo topic '{topic}', as it contains more than one type: "
                        f'[{", ".join(types)}]'
                    )
                try:
                    kind = message_class(types[0])
                except ValueError as error:
                    raise GraphError(str(error)) from None
            else:
                kind = given
            client.node.create_subscription(
                kind, topic, on_message, matched_qos(client.node, topic, args)
            )
            client.spin_until(lambda: wanted is not None and printed >= wanted, None)
    except KeyboardInterrupt:  # Ctrl-C is how an endless echo ends
        pass
    except BrokenPipeError:  # the reader went away (e.g. '| head'): stop quietly, also at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


@graph_command
def main(args) -> int:
    return {'list': _list, 'echo': _echo}[args.verb](args)
