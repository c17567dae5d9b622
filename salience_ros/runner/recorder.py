"""The runner's own rclpy node: records the graph's outputs, counts them, and watches the ROS graph.

:class:`Recorder` subscribes (raw bytes) to :data:`graph.RECORDED` and ``/clock``, counts what
arrives per topic, and tells when nodes are up: :func:`graph_missing` lists what the ROS graph
still lacks of a set of :class:`~salience_ros.runner.graph.GraphNode` (the node, each of its
publishers and subscriptions) and :meth:`Recorder.wait_for_nodes` waits until nothing is missing
and the recorder's subscriptions are matched to their publishers.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from . import graph
from .supervisor import ManagedProcess


class GraphError(RuntimeError):
    """Nodes did not come up: one exited, or the graph stayed incomplete."""


def graph_missing(node, specs: Sequence[graph.GraphNode]) -> list[str]:
    """What the ROS graph, as ``node`` (an rclpy Node) sees it, lacks of ``specs``; empty when all are up."""
    present = {name for name, _ in node.get_node_names_and_namespaces()}
    missing = []
    for spec in specs:
        if spec.name not in present:
            missing.append(spec.name)
            continue
        for kind, topics, info in (("publisher", spec.publishes, node.get_publishers_info_by_topic),
                                   ("subscription", spec.subscribes, node.get_subscriptions_info_by_topic)):
            missing += [f"{spec.name} {kind} on {topic}" for topic in topics
                        if not any(endpoint.node_name == spec.name for endpoint in info(topic))]
    return missing


def wait_for_nodes(node, specs: Sequence[graph.GraphNode], processes: dict[str, ManagedProcess], *,
                   timeout: float, extra=lambda: []) -> None:
    """Wait until ``graph_missing(node, specs)`` and ``extra()`` are empty; then mark ``processes`` ready.

    ``processes``: node name -> its process, watched so that one exiting ends the wait.
    Raises GraphError (with the process's last lines, or what is missing) otherwise.
    """
    deadline = time.monotonic() + timeout
    while True:
        for spec in specs:
            process = processes.get(spec.name)
            if process is not None and not process.running():
                process.wait(timeout=5.0)
                raise GraphError(f"{spec.label} node did not start:\n{process.tail()}")
        missing = graph_missing(node, specs) + list(extra())
        if not missing:
            break
        if time.monotonic() > deadline:
            raise GraphError(f"nodes not up after {timeout:g} s; missing in the ROS graph: {', '.join(missing)}")
        time.sleep(0.05)
    for process in processes.values():
        process.ready = True


@dataclass
class Recording:
    """Raw messages received over DDS: (topic, msgtype, receive time ns, bytes), in arrival order."""

    messages: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)
    clock_ns: int | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)

    def add(self, topic: str, raw: bytes) -> None:
        with self.lock:
            self.messages.append((topic, graph.RECORDED[topic], time.time_ns(), bytes(raw)))
            self.counts[topic] = self.counts.get(topic, 0) + 1

    def count(self, topic: str) -> int:
        with self.lock:
            return self.counts.get(topic, 0)

    def decoded(self, topic: str, message_type) -> list:
        """The messages of ``topic`` deserialised as ``message_type``, in arrival order."""
        from rclpy.serialization import deserialize_message
        with self.lock:
            raw = [m[3] for m in self.messages if m[0] == topic]
        return [deserialize_message(r, message_type) for r in raw]


class Recorder:
    """An rclpy context and node of this process, spinning in a thread, recording into :attr:`recording`.

    ``ground_truth``: also subscribe to ``/ground_truth/pose`` (discarding it): the replay waits
    for a subscriber on every topic it plays, and with the learner it plays the ground truth.
    """

    def __init__(self, *, domain_id: int, ground_truth: bool = False) -> None:
        import rclpy
        from geometry_msgs.msg import PointStamped, PoseStamped
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Float32MultiArray

        from ..nodes.toolkit import LATCHED, reliable

        self.recording = Recording()
        self._context = rclpy.Context()
        rclpy.init(context=self._context, domain_id=domain_id,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self._executor = self._thread = self.node = None
        try:
            self.node = Node("salience_recorder", context=self._context)
            queue = reliable(1000)
            self._subscriptions = {}
            for topic, qos, kind in ((graph.MATCH_TOPIC, queue, PointStamped),
                                     (graph.CANDIDATES_TOPIC, queue, PointStamped),
                                     (graph.MASK_TOPIC, LATCHED, Float32MultiArray)):
                self._subscriptions[topic] = self.node.create_subscription(
                    kind, topic, lambda raw, t=topic: self.recording.add(t, raw), qos, raw=True)
            if ground_truth:
                self.node.create_subscription(PoseStamped, graph.GROUND_TRUTH_TOPIC, lambda raw: None, queue, raw=True)
            self.node.create_subscription(Clock, graph.CLOCK_TOPIC, self._on_clock, reliable(10))
            self._executor = SingleThreadedExecutor(context=self._context)
            self._executor.add_node(self.node)
            self._thread = threading.Thread(target=self._executor.spin, name="recorder", daemon=True)
            self._thread.start()
        except BaseException:
            self.close()
            raise

    def _on_clock(self, message) -> None:
        self.recording.clock_ns = message.clock.sec * 1_000_000_000 + message.clock.nanosec

    def unmatched(self, specs: Sequence[graph.GraphNode]) -> list[str]:
        """The recorded topics published by ``specs`` whose subscription here has no matched publisher yet."""
        published = {topic for spec in specs for topic in spec.publishes}
        return [f"recorder subscription on {topic}" for topic, subscription in self._subscriptions.items()
                if topic in published and subscription.get_publisher_count() < 1]

    def wait_for_nodes(self, specs: Sequence[graph.GraphNode], processes: dict[str, ManagedProcess], *,
                       timeout: float = 60.0) -> None:
        """:func:`wait_for_nodes` through this node, until the recorded topics are matched too."""
        wait_for_nodes(self.node, specs, processes, timeout=timeout, extra=lambda: self.unmatched(specs))

    def close(self) -> None:
        """Stop spinning, destroy the node, shut the context down (a spin thread left behind aborts the
        interpreter at exit)."""
        import rclpy
        if self._executor is not None:
            self._executor.shutdown(timeout_sec=1.0)
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if self.node is not None:
            self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)
