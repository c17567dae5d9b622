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
This test process's side of the ROS graph: probes, raw collectors, spinning until a condition.

Every ROS process of the tests gets ``ros_env`` (own ROS_DOMAIN_ID + the localhost Fast DDS
profile) from conftest; the in-process nodes live on ``rclpy_context``.
"""

from __future__ import annotations

import time
import uuid

from builtin_interfaces.msg import Time
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

DEEP = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def spin_until(
    executor, condition, timeout: float, *, period: float = 0.01, drain: int = 0
) -> bool:
    """
    Spin ``executor`` until ``condition()`` holds or ``timeout`` s pass.

    Returns whether it holds.

    Each spin waits at most ``period`` s for work.  Once the condition holds, ``drain`` more spins
    take in what is already queued (so a message too many is seen, not left behind).
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            for _ in range(drain):
                executor.spin_once(timeout_sec=period)
            return True
        executor.spin_once(timeout_sec=period)
    return bool(condition())


def dds_padded(raw: bytes) -> bytes:
    """
    ``raw`` as a DDS reader delivers it: zero-padded to a multiple of 4 bytes.

    Fast DDS pads serialized payloads on the wire to 4-byte alignment; neither
    rosbags' ``serialize_cdr`` nor rclpy's ``serialize_message`` does, so an
    unaligned payload comes out with up to 3 trailing zero bytes.  Bags
    recorded by ``ros2 bag record`` store what DDS delivered (padded), so they
    replay byte-identical.
    """
    return raw + b'\0' * (-len(raw) % 4)


def stamp(k: int) -> Time:
    """Return the header stamp of test message ``k``: 2000 + k s and 500 ns."""
    return Time(sec=2000 + k, nanosec=500)


def error_lines(output: str) -> list[str]:
    return [line for line in output.splitlines() if '[ERROR]' in line]


class RawCollector:
    """Raw-bytes subscriptions in this process: ``received[topic]`` is the list of payloads."""

    def __init__(self, context, topics: dict[str, type], qos: QoSProfile = DEEP) -> None:
        self.node = Node(f'collector_{uuid.uuid4().hex[:8]}', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.received: dict[str, list[bytes]] = {t: [] for t in topics}
        for topic, cls in topics.items():
            self.node.create_subscription(cls, topic, self.received[topic].append, qos, raw=True)

    def spin_until(self, done, timeout: float) -> bool:
        return spin_until(self.executor, done, timeout, drain=10)

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def endpoint_gids(node, *, subscriptions_on: str = '', publishers_on: str = '') -> set[bytes]:
    """Return the GIDs of the subscriptions / publishers the graph shows on the given topics."""
    gids = set()
    if subscriptions_on:
        gids |= {
            bytes(i.endpoint_gid) for i in node.get_subscriptions_info_by_topic(subscriptions_on)
        }
    if publishers_on:
        gids |= {bytes(i.endpoint_gid) for i in node.get_publishers_info_by_topic(publishers_on)}
    return gids


def wait_for_restarted_node(
    spin_until,
    node,
    old: set[bytes],
    *,
    subscriptions_on: str,
    publishers_on: str,
    timeout: float = 20.0,
) -> None:
    """
    Wait until new endpoints appear on both topics, then a moment for the matching.

    After a SIGKILL the dead node's endpoints linger until their lease ends, so a subscription
    count says nothing: wait until endpoints *not* in ``old`` appear on both topics, then a moment
    for the matching.
    """

    def fresh() -> bool:
        subs = endpoint_gids(node, subscriptions_on=subscriptions_on) - old
        pubs = endpoint_gids(node, publishers_on=publishers_on) - old
        return bool(subs) and bool(pubs)

    assert spin_until(fresh, timeout), 'restarted node not discovered'
    deadline = time.monotonic() + 0.5
    spin_until(lambda: time.monotonic() > deadline, 1.0)


RELIABLE = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)


class Probe:
    """
    This test process's node.

    Publishers, recorders, service calls, spinning until a condition holds.
    """

    def __init__(self, context, name: str = 'probe') -> None:
        self.node = Node(name, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.received: dict[str, list] = {}

    def record(self, message_type, topic: str) -> list:
        self.received[topic] = []
        self.node.create_subscription(message_type, topic, self.received[topic].append, RELIABLE)
        return self.received[topic]

    def spin_until(self, condition, timeout: float = 20.0) -> bool:
        return spin_until(self.executor, condition, timeout)

    def connected(self, publisher, output: str) -> None:
        """
        Wait until ``publisher`` has a subscriber and ``output`` a publisher.

        Then let both sides settle.
        """
        assert self.spin_until(
            lambda: (
                publisher.get_subscription_count() >= 1 and self.node.count_publishers(output) >= 1
            ),
            30.0,
        )
        self.spin_until(lambda: False, 0.3)

    def publish_all(self, publisher, messages) -> None:
        for message in messages:
            publisher.publish(message)
            self.executor.spin_once(timeout_sec=0.004)

    def call(self, service_type, name: str, request):
        client = self.node.create_client(service_type, name)
        assert client.wait_for_service(timeout_sec=10.0), f'{name} not available'
        future = client.call_async(request)
        assert self.spin_until(future.done, 10.0), f'{name} did not answer'
        return future.result()
