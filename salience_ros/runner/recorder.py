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
The runner's own rclpy node.

Records the graph's outputs as they arrive, counts them, and watches the ROS graph.

:class:`Recorder` subscribes (raw bytes) to :data:`graph.RECORDED` and ``/clock``, counts what
arrives per topic, writes every recorded message at once into an mcap bag (:class:`BagStream`:
its chunks are flushed to the file every half second, so a killed runner leaves a recording
cut short that ``salience-ros bag info`` and the replay still read; :meth:`Recorder.close` writes
the footer and ``metadata.yaml``), and tells when nodes are up: :func:`graph_missing` lists what
the ROS graph still lacks of a set of :class:`~salience_ros.runner.graph.GraphNode` (the node,
each of its publishers and subscriptions), :meth:`Recorder.wait_for_nodes` waits until nothing is
missing and the recorder's subscriptions are matched to their publishers, and
:meth:`Recorder.other_nodes` names the nodes another graph already has on the domain.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
import os
from pathlib import Path
import threading
import time

from . import graph
from .supervisor import ManagedProcess


class GraphError(RuntimeError):
    """Nodes did not come up: one exited, or the graph stayed incomplete."""


class NodeExited(GraphError):
    """A node exited while the graph came up: ``label``, its exit ``code`` and output ``lines``."""

    def __init__(self, label: str, code: int | None, lines: list[str], tail: str) -> None:
        super().__init__(f'{label} node did not start (exit {code}):\n{tail}')
        self.label, self.code, self.lines = label, code, lines

    @property
    def reason(self) -> str:
        """
        Return the node's last error line without its log prefix, else ''.

        The prefix: ``cannot start: ...``.
        """
        errors = [line for line in self.lines if '[ERROR]' in line]
        return (
            errors[-1].rsplit(']: ', 1)[-1].strip().removeprefix('cannot start: ')
            if errors
            else ''
        )


def graph_missing(node, specs: Sequence[graph.GraphNode]) -> list[str]:
    """
    Return what the ROS graph, as ``node`` (an rclpy Node) sees it, lacks of ``specs``.

    Empty when all are up.
    """
    present = {name for name, _ in node.get_node_names_and_namespaces()}
    missing = []
    for spec in specs:
        if spec.name not in present:
            missing.append(spec.name)
            continue
        for kind, topics, info in (
            ('publisher', spec.publishes, node.get_publishers_info_by_topic),
            ('subscription', spec.subscribes, node.get_subscriptions_info_by_topic),
        ):
            missing += [
                f'{spec.name} {kind} on {topic}'
                for topic in topics
                if not any(endpoint.node_name == spec.name for endpoint in info(topic))
            ]
    return missing


def wait_for_nodes(
    node,
    specs: Sequence[graph.GraphNode],
    processes: dict[str, ManagedProcess],
    *,
    timeout: float,
    extra=lambda: [],
    check: Callable[[], None] = lambda: None,
) -> None:
    """
    Wait until ``graph_missing(node, specs)`` and ``extra()`` are empty.

    Then mark ``processes`` ready.

    ``processes``: node name -> its process, watched so that one exiting ends the wait
    (:class:`NodeExited`); ``check()`` is called on every round (it may raise to stop waiting).
    Raises GraphError (what is missing) after ``timeout`` s.
    """
    deadline = time.monotonic() + timeout
    while True:
        check()
        for spec in specs:
            process = processes.get(spec.name)
            if process is not None and not process.running():
                code = process.wait(timeout=5.0)
                raise NodeExited(spec.label, code, list(process.lines), process.tail())
        missing = graph_missing(node, specs) + list(extra())
        if not missing:
            break
        if time.monotonic() > deadline:
            raise GraphError(
                f'nodes not up after {timeout:g} s; missing in the ROS graph: {", ".join(missing)}'
            )
        time.sleep(0.05)
    for process in processes.values():
        process.ready = True


class BagStream:
    """
    An mcap bag written as messages arrive (rosbags' writer), opened at the first message.

    :meth:`flush` ends the chunk in progress and hands it to the file, so what was flushed
    survives a SIGKILL (a file without footer, read up to its cut); :meth:`close` writes the
    footer and ``metadata.yaml``. Thread-safe.
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.count = 0
        self._writer = None
        self._connections: dict[str, object] = {}
        self._lock = threading.Lock()
        self._closed = False
        #: the first write error (the disk full, the folder gone): writing stops, the run reports
        #: it
        self.error: str = ''

    def write(self, topic: str, msgtype: str, stamp_ns: int, raw: bytes) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        from ..io.bags import jazzy_typestore

        with self._lock:
            if self._closed:
                return
            try:
                if self._writer is None:
                    self._typestore = jazzy_typestore()
                    self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
                    self._writer.open()
                connection = self._connections.get(topic)
                if connection is None:
                    connection = self._connections[topic] = self._writer.add_connection(
                        topic, msgtype, typestore=self._typestore
                    )
                self._writer.write(connection, stamp_ns, raw)
                self.count += 1
            # In the spin thread: keep it, the run reports it.
            except Exception as error:  # noqa: BLE001
                self.error = self.error or f'{type(error).__name__}: {error}'
                self._closed = True

    def flush(self) -> None:
        with self._lock:
            storage = getattr(self._writer, 'storage', None)
            if storage is None or self._closed:
                return
            try:
                if storage.chunk.bio.tell():  # rosbags' mcap writer: the chunk in progress
                    storage.close_chunk()
                storage.bio.flush()
            except Exception as error:  # noqa: BLE001 - as in write()
                self.error = self.error or f'{type(error).__name__}: {error}'

    def close(self) -> bool:
        """Finalise the bag (footer, metadata.yaml); False when nothing was written (no bag)."""
        with self._lock:
            self._closed = True
            writer, self._writer = self._writer, None
            if writer is None:
                return False
            try:
                writer.close()
            # As in write(); what was flushed stays readable.
            except Exception as error:  # noqa: BLE001
                self.error = self.error or f'{type(error).__name__}: {error}'
            return True


@dataclass
class Recording:
    """
    Raw messages received over DDS.

    (topic, msgtype, receive time ns, bytes), in arrival order, also written to ``stream`` (a
    :class:`BagStream`) as they arrive.
    """

    messages: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)
    clock_ns: int | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)
    stream: BagStream | None = None

    def add(self, topic: str, raw: bytes) -> None:
        message = (topic, graph.RECORDED[topic], time.time_ns(), bytes(raw))
        with self.lock:
            self.messages.append(message)
            self.counts[topic] = self.counts.get(topic, 0) + 1
        if self.stream is not None:
            self.stream.write(*message)

    def count(self, topic: str) -> int:
        with self.lock:
            return self.counts.get(topic, 0)

    def decoded(self, topic: str, message_type) -> list:
        """Return the messages of ``topic`` deserialised as ``message_type``, in arrival order."""
        from rclpy.serialization import deserialize_message

        with self.lock:
            raw = [m[3] for m in self.messages if m[0] == topic]
        return [deserialize_message(r, message_type) for r in raw]


class Recorder:
    """
    An rclpy context and node of this process, spinning in a thread.

    After :meth:`record`, recording into :attr:`recording` (and, with ``output_bag``, into that
    mcap bag as messages arrive).

    It never subscribes to the topics the replay plays for the nodes (images, ground truth): the
    replay waits for one subscriber on each, and that one must be the node that needs every message
    (the learner its first pose too), not this recorder. Subscribing only in :meth:`record` lets
    :meth:`other_nodes` look at the domain first without recording another graph's messages.
    """

    #: Seconds between flushes of the recording to its file.
    FLUSH_PERIOD = 0.5

    def __init__(
        self, *, domain_id: int, output_bag: Path | None = None, record: bool = True
    ) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.recording = Recording(
            stream=BagStream(output_bag) if output_bag is not None else None
        )
        self._subscriptions = {}
        self._context = rclpy.Context()
        # args: none of this process's command line (a '-p x:=y' there is for seqslam_node)
        rclpy.init(
            args=['salience-ros'],
            context=self._context,
            domain_id=domain_id,
            signal_handler_options=rclpy.signals.SignalHandlerOptions.NO,
        )
        self._executor = self._thread = self.node = None
        try:
            self.node = Node(f'salience_recorder_{os.getpid()}', context=self._context)
            self._executor = SingleThreadedExecutor(context=self._context)
            self._executor.add_node(self.node)
            self._thread = threading.Thread(
                target=self._executor.spin, name='recorder', daemon=True
            )
            self._thread.start()
            if record:
                self.record()
        except BaseException:
            self.close()
            raise

    def record(self) -> None:
        """Subscribe to the recorded topics and ``/clock`` (once)."""
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PointStamped, PoseWithCovarianceStamped
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import Float32MultiArray
        from visualization_msgs.msg import MarkerArray

        from ..nodes.toolkit import LATCHED, reliable

        if self._subscriptions:
            return
        queue = reliable(1000)
        for topic, qos, kind in (
            (graph.MATCH_TOPIC, queue, PointStamped),
            (graph.CANDIDATES_TOPIC, queue, PointStamped),
            (graph.MASK_TOPIC, LATCHED, Float32MultiArray),
            (graph.MATCH_POSE_TOPIC, queue, PoseWithCovarianceStamped),
            (graph.MATCH_MARKERS_TOPIC, LATCHED, MarkerArray),
            (graph.DIAGNOSTICS_TOPIC, queue, DiagnosticArray),
        ):
            self._subscriptions[topic] = self.node.create_subscription(
                kind, topic, lambda raw, t=topic: self.recording.add(t, raw), qos, raw=True
            )
        self.node.create_subscription(Clock, graph.CLOCK_TOPIC, self._on_clock, reliable(10))
        if self.recording.stream is not None:
            self.node.create_timer(self.FLUSH_PERIOD, self.recording.stream.flush)

    def _on_clock(self, message) -> None:
        self.recording.clock_ns = message.clock.sec * 1_000_000_000 + message.clock.nanosec

    def other_nodes(
        self, *, settle: float = 1.5, check: Callable[[], None] = lambda: None
    ) -> list[str]:
        """
        Return the nodes of the ROS graph on this domain other than this recorder.

        Watched for ``settle`` s (discovery of the participants already there); returns as soon as
        one shows up.
        """
        own = self.node.get_name()
        deadline = time.monotonic() + settle
        while True:
            check()
            # hidden nodes (a leading _) are tools attached to a graph: salience-ros topic/param,
            # ros2's daemon
            others = sorted(
                {
                    f'{namespace.rstrip("/")}/{name}'
                    for name, namespace in self.node.get_node_names_and_namespaces()
                    if name != own and not name.startswith('_')
                }
            )
            if others or time.monotonic() >= deadline:
                return others
            time.sleep(0.05)

    def call_trigger(self, service: str, *, timeout: float = 10.0) -> str | None:
        """
        Call the ``std_srvs/Trigger`` ``service`` (the spin thread serves the answer).

        None when it succeeded, else why not (its message, or that it is absent or silent).
        """
        from std_srvs.srv import Trigger

        client = self.node.create_client(Trigger, service)
        try:
            if not client.wait_for_service(timeout_sec=timeout):
                return f'{service} not available'
            future = client.call_async(Trigger.Request())
            deadline = time.monotonic() + timeout
            while not future.done():
                if time.monotonic() > deadline:
                    return f'{service} did not answer within {timeout:g} s'
                time.sleep(0.02)
            response = future.result()
            return (
                None
                if response is not None and response.success
                else getattr(response, 'message', 'failed')
            )
        finally:
            self.node.destroy_client(client)

    def unmatched(self, specs: Sequence[graph.GraphNode]) -> list[str]:
        """
        Return the recorded topics published by ``specs`` not yet matched here.

        Those whose subscription here has no matched publisher yet.
        """
        published = {topic for spec in specs for topic in spec.publishes}
        return [
            f'recorder subscription on {topic}'
            for topic, subscription in self._subscriptions.items()
            if topic in published and subscription.get_publisher_count() < 1
        ]

    def wait_for_nodes(
        self,
        specs: Sequence[graph.GraphNode],
        processes: dict[str, ManagedProcess],
        *,
        timeout: float = 60.0,
        check: Callable[[], None] = lambda: None,
    ) -> None:
        """:func:`wait_for_nodes` through this node, until the recorded topics are matched too."""
        wait_for_nodes(
            self.node,
            specs,
            processes,
            timeout=timeout,
            extra=lambda: self.unmatched(specs),
            check=check,
        )

    def close(self) -> bool:
        """
        Stop spinning, destroy the node, shut the context down, then finalise the bag.

        A spin thread left behind aborts the interpreter at exit. Returns whether a bag was
        written.
        """
        import rclpy

        if self._executor is not None:
            self._executor.shutdown(timeout_sec=1.0)
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            if self._thread.is_alive():  # still inside a wait: shutting the context down wakes it
                rclpy.try_shutdown(context=self._context)
                self._thread.join(timeout=5.0)
        if self.node is not None:
            self.node.destroy_node()
            self.node = None
        rclpy.try_shutdown(context=self._context)
        stream = self.recording.stream
        return stream.close() if stream is not None else False
