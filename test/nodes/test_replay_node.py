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
End-to-end tests of the replay node: real child processes over (localhost) DDS.

The replay node runs as ``python -m salience_ros.nodes.replay_node`` in a child
process with its own domain id (``ros_env``); the pytest process subscribes with
rclpy on the same domain (``rclpy_context``) and checks that every message
arrives, in order, byte-identical, and that /clock follows bag time.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import uuid

import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from salience_ros.commands import replay
from salience_ros.io.bags import jazzy_typestore, open_bag, write_bag
from support.paths import REPO_ROOT
from support.ros import dds_padded, spin_until

TYPESTORE = jazzy_typestore()
STRING = 'std_msgs/msg/String'
IMAGE = 'sensor_msgs/msg/Image'
T0 = 1_700_000_000_000_000_000  # bag start, ns since epoch
NODE = [sys.executable, '-m', 'salience_ros.nodes.replay_node']
#: ``salience-ros replay``: its options become the node's parameters
CLI = [sys.executable, '-m', 'salience_ros.cli', 'replay']
READY = r'opened bag'


def string_messages(
    topic: str, count: int, period_ns: int, offset_ns: int = 0, prefix: str = 'msg'
) -> list[tuple[str, str, int, bytes]]:
    cls = TYPESTORE.types[STRING]
    out = []
    for i in range(count):
        text = f'{prefix} {i} ' + 'x' * (i % 7)  # varying lengths -> varying CDR padding
        raw = bytes(TYPESTORE.serialize_cdr(cls(data=text), STRING))
        out.append((topic, STRING, T0 + offset_ns + i * period_ns, raw))
    return out


def image_messages(
    topic: str, count: int, hz: float, width: int = 640, height: int = 480
) -> list[tuple[str, str, int, bytes]]:
    types = TYPESTORE.types
    rng = np.random.default_rng(7)
    base = rng.integers(0, 255, size=(height, width, 3), dtype=np.uint8)
    out = []
    for i in range(count):
        stamp = T0 + int(round(i * 1e9 / hz))
        pixels = np.roll(base, i, axis=1).copy()
        pixels[0, 0] = (i & 0xFF, (i >> 8) & 0xFF, 0xAB)
        msg = types[IMAGE](
            header=types['std_msgs/msg/Header'](
                stamp=types['builtin_interfaces/msg/Time'](
                    sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000
                ),
                frame_id='camera',
            ),
            height=height,
            width=width,
            encoding='rgb8',
            is_bigendian=0,
            step=width * 3,
            data=pixels.reshape(-1),
        )
        out.append((topic, IMAGE, stamp, bytes(TYPESTORE.serialize_cdr(msg, IMAGE))))
    return out


class Collector:
    """Subscribes (raw bytes) to topics in this process and records arrivals."""

    def __init__(self, context, topics: dict[str, type], clock: bool = True) -> None:
        self.node = Node(f'collector_{uuid.uuid4().hex[:8]}', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1000,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        )
        self.received: dict[str, list[tuple[float, bytes]]] = {t: [] for t in topics}
        for topic, cls in topics.items():
            self.node.create_subscription(
                cls,
                topic,
                lambda raw, t=topic: self.received[t].append((time.monotonic(), raw)),
                qos,
                raw=True,
            )
        self.clock: list[int] = []
        if clock:
            from rosgraph_msgs.msg import Clock

            self.node.create_subscription(
                Clock,
                '/clock',
                lambda m: self.clock.append(m.clock.sec * 1_000_000_000 + m.clock.nanosec),
                qos,
            )

    def payloads(self, topic: str) -> list[bytes]:
        return [raw for _, raw in self.received[topic]]

    def spin_until(self, done, timeout: float) -> None:
        if not spin_until(self.executor, done, timeout, period=0.02, drain=20):
            raise AssertionError(
                'timed out; received: '
                + ', '.join(f'{t}: {len(v)}' for t, v in self.received.items())
            )

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def msg_class(name: str):
    from sensor_msgs.msg import Image
    from std_msgs.msg import String

    return {STRING: String, IMAGE: Image}[name]


def run_replay_and_collect(
    processes, ros_env, rclpy_context, args, topics, expected_counts, timeout=30.0, command=NODE
):
    """Subscribe first, start the replay node (``command``), collect until it exits."""
    collector = Collector(rclpy_context, {t: msg_class(c) for t, c in topics.items()})
    try:
        node = processes.start(command + list(args), env=ros_env, ready=READY)
        collector.spin_until(
            lambda: (
                node.returncode is not None
                and all(len(collector.received[t]) >= n for t, n in expected_counts.items())
            ),
            timeout,
        )
        assert node.wait(10) == 0, node.output
        return collector, node
    finally:
        collector.close()


@pytest.mark.ros
@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_replay_every_message_in_order_byte_identical_with_clock(
    tmp_path, storage, processes, ros_env, rclpy_context
):
    msgs = sorted(
        string_messages('/chatter', 40, 20_000_000)
        + string_messages('/other', 20, 40_000_000, offset_ns=5_000_000, prefix='o'),
        key=lambda m: m[2],
    )
    bag = write_bag(tmp_path / f'bag_{storage}', msgs, storage=storage)
    expected = {t: [m[3] for m in msgs if m[0] == t] for t in ('/chatter', '/other')}
    first, last = msgs[0][2], msgs[-1][2]

    collector, node = run_replay_and_collect(
        processes,
        ros_env,
        rclpy_context,
        ['--ros-args', '-p', f'bag_path:={bag}', '-p', 'wait_for_subscribers:=10.0'],
        {'/chatter': STRING, '/other': STRING},
        {t: len(v) for t, v in expected.items()},
    )

    for topic, payloads in expected.items():
        got = collector.payloads(topic)
        assert len(got) == len(payloads), f'{topic}: lost messages'
        assert got == [dds_padded(p) for p in payloads], f'{topic}: payload mismatch/order'
    # recorded timing at rate 1: arrival span ~ bag span (0.78 s)
    times = [t for t, _ in collector.received['/chatter']]
    span = times[-1] - times[0]
    stamps = [m[2] for m in msgs if m[0] == '/chatter']
    bag_span = (stamps[-1] - stamps[0]) / 1e9
    assert abs(span - bag_span) < 0.15, (span, bag_span)
    # /clock follows bag time: monotonic, within the bag, ends at the last stamp,
    # ticking at >= ~100 Hz in between
    clock = collector.clock
    assert clock, 'no /clock received'
    assert clock == sorted(clock)
    assert first <= clock[0] and clock[-1] == last
    assert len(clock) >= 0.5 * 100 * (last - first) / 1e9 + len(msgs) * 0.5
    out = node.output
    assert 'waiting for subscribers on' in out
    assert 'done: 60 messages' in out and '/chatter: 40' in out and '/other: 20' in out


@pytest.mark.ros
def test_replay_cli_topics_filter_remap_rate_offset(tmp_path, processes, ros_env, rclpy_context):
    msgs = sorted(
        string_messages('/chatter', 30, 20_000_000)
        + string_messages('/other', 30, 20_000_000, offset_ns=1_000, prefix='o'),
        key=lambda m: m[2],
    )
    bag = write_bag(tmp_path / 'bag', msgs, storage='sqlite3')
    offset_s = 0.2  # skips /chatter 0..9
    expected = [m[3] for m in msgs if m[0] == '/chatter' and m[2] >= T0 + 200_000_000]
    assert len(expected) == 20
    collector, node = run_replay_and_collect(
        processes,
        ros_env,
        rclpy_context,
        [
            str(bag),
            '--rate',
            '2',
            '--topics',
            '/chatter',
            '--remap',
            '/chatter:=/remapped',
            '--start-offset',
            str(offset_s),
            '--no-clock',
            '--wait-for-subscribers',
            '10',
        ],
        {'/remapped': STRING, '/chatter': STRING, '/other': STRING},
        {'/remapped': len(expected)},
        command=CLI,
    )
    assert collector.payloads('/remapped') == [dds_padded(p) for p in expected]
    assert collector.received['/chatter'] == [] and collector.received['/other'] == []
    assert collector.clock == []
    times = [t for t, _ in collector.received['/remapped']]
    assert abs((times[-1] - times[0]) - 19 * 0.02 / 2) < 0.12  # rate 2 halves the 0.38 s
    assert 'publishing /chatter -> /remapped' in node.output


@pytest.mark.ros
def test_replay_image_bag_30hz_params_file(tmp_path, processes, ros_env, rclpy_context):
    """640x480 rgb8 at 30 Hz: every frame arrives intact (the 32 MiB SHM segment)."""
    frames = int(os.environ.get('SALIENCE_TEST_IMAGE_FRAMES', '45'))
    msgs = image_messages('/camera/image_raw', frames, 30.0)
    bag = write_bag(tmp_path / 'images', msgs, storage='mcap')
    collector, node = run_replay_and_collect(
        processes,
        ros_env,
        rclpy_context,
        [
            '--ros-args',
            '--params-file',
            str(REPO_ROOT / 'config' / 'replay_node.yaml'),
            '-p',
            f'bag_path:={bag}',
            '-p',
            'wait_for_subscribers:=10.0',
        ],
        {'/camera/image_raw': IMAGE},
        {'/camera/image_raw': frames},
        timeout=60,
    )
    got = collector.payloads('/camera/image_raw')
    assert len(got) == frames
    assert all(len(m[3]) % 4 == 0 for m in msgs)  # aligned: must be exactly identical
    assert got == [m[3] for m in msgs]
    times = [t for t, _ in collector.received['/camera/image_raw']]
    assert abs((times[-1] - times[0]) - (frames - 1) / 30.0) < 0.2


@pytest.mark.ros
def test_replay_loop_until_sigint(tmp_path, processes, ros_env, rclpy_context):
    msgs = string_messages('/chatter', 10, 10_000_000)
    bag = write_bag(tmp_path / 'bag', msgs)
    collector = Collector(rclpy_context, {'/chatter': msg_class(STRING)}, clock=False)
    try:
        node = processes.start(
            NODE
            + [
                '--ros-args',
                '-p',
                f'bag_path:={bag}',
                '-p',
                'loop:=true',
                '-p',
                'wait_for_subscribers:=10.0',
            ],
            env=ros_env,
            ready=READY,
        )
        collector.spin_until(lambda: len(collector.received['/chatter']) >= 25, 20)
        assert node.returncode is None  # still looping
        assert node.stop(timeout=10) == 0, node.output
    finally:
        collector.close()
    got = collector.payloads('/chatter')
    assert got[:25] == ([dds_padded(m[3]) for m in msgs] * 3)[:25]
    assert 'loop 1 done' in node.output and 'interrupted:' in node.output


def _error_lines(output: str) -> list[str]:
    return [line for line in output.splitlines() if line.strip()]


@pytest.mark.ros
@pytest.mark.parametrize(
    'params, expect',
    [
        (['-p', 'bag_path:=/nonexistent/bag'], ["'/nonexistent/bag'", 'no such file']),
        (['-p', 'bag_path:=/nonexistent/bag', '-p', 'rate:=0.0'], ['rate']),
    ],
)
def test_replay_bad_input_one_line_error(params, expect, processes, ros_env):
    node = processes.start(NODE + ['--ros-args', *params], env=ros_env)
    code = node.wait(20)
    lines = _error_lines(node.output)
    assert code != 0
    assert len(lines) == 1, node.output
    assert 'Traceback' not in node.output
    assert '[ERROR]' in lines[0]
    for word in expect:
        assert word in lines[0]


@pytest.mark.ros
def test_replay_unknown_topic_is_an_error(tmp_path, processes, ros_env):
    bag = write_bag(tmp_path / 'bag', string_messages('/chatter', 3, 1_000_000))
    node = processes.start(CLI + [str(bag), '--topics', '/nope'], env=ros_env)
    assert node.wait(20) == 2
    assert 'Traceback' not in node.output
    assert 'topics not in bag' in node.output and '/nope' in node.output


def _replay_args(argv, ros_args=()):
    parser = argparse.ArgumentParser()
    replay.add_arguments(parser)
    args = parser.parse_args(argv)
    args.ros_args = list(ros_args)
    return args


def test_replay_arguments_map_onto_parameters():
    args = replay.node_arguments(
        _replay_args(
            [
                'b',
                '--rate',
                '2',
                '--topics',
                '/a',
                '/b',
                '--remap',
                '/a:=/c',
                '--start-offset',
                '1.5',
                '--loop',
                '--no-clock',
                '--wait-for-subscribers',
                '3',
                '--qos-depth',
                '7',
            ]
        )
    )
    params = dict(a.split(':=', 1) for a in args[2::2])
    assert args[0] == '--ros-args' and set(args[1::2]) == {'-p'}
    assert params == {
        'bag_path': '"b"',
        'rate': '2.0',
        'start_offset': '1.5',
        'loop': 'true',
        'publish_clock': 'false',
        'wait_for_subscribers': '3.0',
        'qos_depth': '7',
        'topics': '["/a", "/b"]',
        'remap': '["/a:=/c"]',
    }
    # only what the user gave: the node's defaults (config/replay_node.yaml) hold for the rest
    assert replay.node_arguments(_replay_args(['b'])) == ['--ros-args', '-p', 'bag_path:="b"']
    # a trailing --ros-args section goes to the node unchanged
    assert replay.node_arguments(_replay_args(['b', '--loop'], ['-r', '/a:=/b'])) == [
        '--ros-args',
        '-p',
        'bag_path:="b"',
        '-p',
        'loop:=true',
        '-r',
        '/a:=/b',
    ]
    for bad in (
        ['b', '--rate', '0'],
        ['b', '--rate', 'nan'],
        ['b', '--start-offset', '-1'],
        ['b', '--qos-depth', '0'],
    ):
        with pytest.raises(SystemExit):
            _replay_args(bad)


def test_written_bag_reads_back(tmp_path):
    msgs = string_messages('/chatter', 5, 1_000_000)
    with open_bag(write_bag(tmp_path / 'b', msgs)) as bag:
        assert [tuple(m) for m in bag.messages()] == msgs


@pytest.mark.ros
def test_ros_serialized_payloads_replay_byte_identical(
    tmp_path, processes, ros_env, rclpy_context
):
    """Payloads as recorded from DDS (4-byte aligned) come out byte for byte."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    msgs = [
        (
            '/chatter',
            STRING,
            T0 + i * 5_000_000,
            dds_padded(bytes(serialize_message(String(data='y' * i)))),
        )
        for i in range(12)
    ]
    bag = write_bag(tmp_path / 'bag', msgs, storage='sqlite3')
    collector, _ = run_replay_and_collect(
        processes,
        ros_env,
        rclpy_context,
        [
            '--ros-args',
            '-p',
            f'bag_path:={bag}',
            '-p',
            'wait_for_subscribers:=10.0',
            '-p',
            'publish_clock:=false',
        ],
        {'/chatter': STRING},
        {'/chatter': len(msgs)},
    )
    assert collector.payloads('/chatter') == [m[3] for m in msgs]
