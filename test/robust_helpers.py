"""Helpers shared by the robustness tests (real bags, broken input, corrupt bags, kills, soak).

Every ROS process of these tests gets ``ros_env`` (own ROS_DOMAIN_ID + the localhost Fast DDS
profile) from conftest; the in-process nodes live on ``rclpy_context``.
"""
from __future__ import annotations

import time
import uuid

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.VOLATILE)


def dds_padded(raw: bytes) -> bytes:
    """``raw`` as a DDS reader delivers it: zero-padded to a multiple of 4 bytes."""
    return raw + b"\0" * (-len(raw) % 4)


def error_lines(output: str) -> list[str]:
    return [line for line in output.splitlines() if "[ERROR]" in line]


class RawCollector:
    """Raw-bytes subscriptions in this process: ``received[topic]`` is the list of payloads."""

    def __init__(self, context, topics: dict[str, type], qos: QoSProfile = DEEP) -> None:
        self.node = Node(f"collector_{uuid.uuid4().hex[:8]}", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.received: dict[str, list[bytes]] = {t: [] for t in topics}
        for topic, cls in topics.items():
            self.node.create_subscription(cls, topic, self.received[topic].append, qos, raw=True)

    def spin_until(self, done, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)
            if done():
                for _ in range(10):  # drain what is already queued
                    self.executor.spin_once(timeout_sec=0.005)
                return True
        return bool(done())

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def endpoint_gids(node, *, subscriptions_on: str = "", publishers_on: str = "") -> set[bytes]:
    """GIDs of the subscriptions / publishers the graph shows on the given topics."""
    gids = set()
    if subscriptions_on:
        gids |= {bytes(i.endpoint_gid) for i in node.get_subscriptions_info_by_topic(subscriptions_on)}
    if publishers_on:
        gids |= {bytes(i.endpoint_gid) for i in node.get_publishers_info_by_topic(publishers_on)}
    return gids


def wait_for_restarted_node(spin_until, node, old: set[bytes], *, subscriptions_on: str, publishers_on: str,
                            timeout: float = 20.0) -> None:
    """After a SIGKILL the dead node's endpoints linger until their lease ends, so a subscription
    count says nothing: wait until endpoints *not* in ``old`` appear on both topics, then a moment
    for the matching."""
    def fresh() -> bool:
        subs = endpoint_gids(node, subscriptions_on=subscriptions_on) - old
        pubs = endpoint_gids(node, publishers_on=publishers_on) - old
        return bool(subs) and bool(pubs)
    assert spin_until(fresh, timeout), "restarted node not discovered"
    deadline = time.monotonic() + 0.5
    spin_until(lambda: time.monotonic() > deadline, 1.0)
