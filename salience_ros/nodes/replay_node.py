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

r"""
Replay node: a rosbag2 bag (mcap or sqlite3) published as its recorded CDR bytes.

    python -m salience_ros.nodes.replay_node --ros-args -p bag_path:=/data/run1 \
        -p rate:=2.0 -p "topics:=['/camera/image_raw']" -p "remap:=['/camera/image_raw:=/image']"

(``salience-ros replay BAG --rate 2 ...`` translates its options into these parameters.)
Parameters, all read-only, defaults in ``config/replay_node.yaml``: ``bag_path`` (a bag directory
with metadata.yaml, a single .mcap/.db3 file, or a directory without metadata.yaml holding one
storage file or the parts ``<name>_N`` of one split bag, read as ``ros2 bag reindex`` would),
``rate`` (speed factor), ``topics`` (empty = all), ``remap`` (``from:=to``), ``start_offset`` (s
skipped), ``loop``, ``publish_clock`` (rosgraph_msgs/Clock on /clock with the bag time, at every
message and at 100 Hz wall time in between), ``wait_for_subscribers`` (s to wait before the first
message until every data topic has a subscriber, then 0.5 s of /clock at the bag's start for the
subscribers' side of the match; 0 = no wait), ``qos_depth`` (publishers are
reliable, keep-last, volatile).

Namespaces: in ``/`` the topics are published as recorded (``/camera/image_raw``); a namespaced
replay (``-r __ns:=/robot1``) publishes them in its namespace (``/robot1/camera/image_raw``), a
``remap`` target as given; ``/clock`` stays global. ``/diagnostics``: progress every second.

Timing: message *i* is published at ``t0 + (stamp_i - stamp_0) / rate`` on a monotonic clock
(absolute deadlines, so lateness never accumulates). Exit codes: 0 done (or interrupted), 2 bad
parameters / unreadable bag (one error line).  A bag that becomes unreadable part-way (damaged
chunk or page) is a partial replay: every message before the damage is published and acknowledged,
then one error line and exit 2. An mcap file cut short (no valid footer: a killed recording) is
replayed the same way up to the cut (a warning at the start says how many complete messages
survived); cut before its first complete message, it is refused.
"""

from __future__ import annotations

# First: a Ctrl-C during the imports below ends the process quietly.
from .stopping import quiet_imports

quiet_imports(__name__)

from collections import Counter  # noqa: E402, I100
from collections.abc import Sequence  # noqa: E402
import importlib  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
from typing import Any  # noqa: E402

from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from . import declarations  # noqa: E402
from .toolkit import declare_parameters, final_log, NodeDiagnostics, reliable, run  # noqa: E402
from ..io.bags import BagError, BagReader  # noqa: E402

NAME = 'replay_node'
CLOCK_TOPIC = '/clock'
CLOCK_PERIOD_S = 0.01  #: Wall-clock period of /clock messages between bag messages (s): 100 Hz.
PROGRESS_PERIOD_S = 1.0  #: Minimum wall time between progress lines (s).
#: Seconds played as /clock alone once every topic has a subscriber, before the first message.
MATCH_SETTLE_S = 0.5
#: How long to wait at the end for reliable subscribers to acknowledge (s).
FINAL_ACK_TIMEOUT_S = 5.0


class ReplayError(ValueError):
    """Invalid replay configuration (bad parameter, unknown topic, ...)."""


def import_message_class(msgtype: str) -> Any:
    """
    Return the Python class of ``pkg/msg/Name`` (also ``pkg/srv/Name_Event`` etc.).

    :raises ReplayError: if the name is malformed or the package is not installed.
    """
    parts = msgtype.split('/')
    if len(parts) == 2:  # ROS 1 style 'pkg/Name'
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ReplayError(f'malformed message type {msgtype!r} (expected pkg/msg/Name)')
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f'{pkg}.{kind}')
        return getattr(module, name)
    except (ImportError, AttributeError) as exc:
        raise ReplayError(f'message type {msgtype} is not available here ({exc})') from None


def parse_remaps(entries: Sequence[str]) -> dict[str, str]:
    """
    Parse ``['from:=to', ...]`` into a dict.

    :raises ReplayError: on a malformed entry or a duplicated source.
    """
    remaps: dict[str, str] = {}
    for entry in entries:
        if not entry.strip():
            continue  # [''] is how an empty list is written in a params file
        src, sep, dst = entry.partition(':=')
        src, dst = src.strip(), dst.strip()
        if not sep or not src or not dst:
            raise ReplayError(f"remap entry {entry!r} is not of the form 'from:=to'")
        if src in remaps:
            raise ReplayError(f'topic {src} is remapped twice')
        remaps[src] = dst
    return remaps


class ReplayNode(Node):
    """
    Publish the messages of a bag with their recorded timing.

    Construction declares the parameters, opens the bag and creates one publisher per played
    topic (plus /clock); :meth:`play` then blocks until the bag is done (forever with ``loop``)
    and returns the per-output-topic message counts.

    :param kwargs: passed to :class:`rclpy.node.Node` (e.g. ``context``,
        ``parameter_overrides``, ``cli_args``).
    :raises ValueError: invalid parameter (ReplayError or the toolkit's one-line reason).
    :raises BagError: the bag cannot be read.
    """

    def __init__(self, node_name: str = NAME, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._bag: BagReader | None = None
        self._stop = threading.Event()
        self._state, self._bag_time_ns = 'starting', None  # (_done: set when play begins)
        try:
            self._read_parameters()
            self._open_bag()
            self._create_publishers()
            self.diagnostics = NodeDiagnostics(self, values=self._figures, state=self._status)
        except BaseException:
            self._close_bag()
            raise

    # -- setup ---------------------------------------------------------------
    def _read_parameters(self) -> None:
        values = declare_parameters(
            self, declarations.replay_node()
        )  # ranges: rate > 0, offsets >= 0, depth >= 1
        self.bag_path: str = (values['bag_path'] or '').strip()
        if not self.bag_path:
            raise ReplayError('parameter bag_path is empty; set -p bag_path:=<bag>')
        self.rate: float = float(values['rate'])
        self.start_offset_s: float = float(values['start_offset'])
        self.wait_for_subscribers_s: float = float(values['wait_for_subscribers'])
        self.qos_depth: int = int(values['qos_depth'])
        self.loop: bool = bool(values['loop'])
        self.publish_clock: bool = bool(values['publish_clock'])
        self.topic_filter: list[str] = [t.strip() for t in (values['topics'] or []) if t.strip()]
        self.remaps: dict[str, str] = parse_remaps(list(values['remap'] or []))

    def _open_bag(self) -> None:
        self._bag = BagReader(self.bag_path, reindex=True, recover=True)
        bag = self._bag
        for part, count in bag.salvaged_files:
            self.get_logger().warning(
                f'{part} was cut short (no valid mcap footer, e.g. a recording that was killed): '
                'replaying '
                f'the {count} complete messages read before the cut'
            )
        if bag.reindexed_files:
            self.get_logger().warning(
                f'{self.bag_path} has no metadata.yaml: reading its storage files directly as '
                f'one bag ({", ".join(p.name for p in bag.reindexed_files)})'
            )
        self.get_logger().info(
            f'opened bag {self.bag_path} ({bag.storage}): {bag.message_count} messages, '
            f'{len(bag.topics)} topics, {bag.duration_ns / 1e9:.3f} s'
        )
        for name, info in bag.topics.items():
            self.get_logger().info(f'  {name} [{info.msgtype}]: {info.count} messages')

        if self.topic_filter:
            missing = sorted(set(self.topic_filter) - set(bag.topics))
            if missing:
                raise ReplayError(
                    f'topics not in bag {self.bag_path}: {", ".join(missing)} '
                    f'(bag has: {", ".join(bag.topics) or "none"})'
                )
            selected = [t for t in bag.topics if t in set(self.topic_filter)]
        else:
            selected = list(bag.topics)
        unknown_remaps = sorted(set(self.remaps) - set(bag.topics))
        if unknown_remaps:
            raise ReplayError(f'remap source topic(s) not in bag: {", ".join(unknown_remaps)}')
        self.selected_topics: list[str] = selected
        bag_end_s = bag.duration_ns / 1e9
        if self.start_offset_s > 0 and bag.message_count and self.start_offset_s > bag_end_s:
            raise ReplayError(
                f'start_offset {self.start_offset_s} s is beyond the end of the bag '
                f'({bag_end_s:.3f} s)'
            )

    def _create_publishers(self) -> None:
        qos = reliable(self.qos_depth)
        self._publishers_by_topic: dict[str, Any] = {}
        self.output_topics: dict[str, str] = {}
        skipped: list[str] = []
        outputs_seen: dict[str, str] = {}
        for topic in self.selected_topics:
            msgtype = self._bag.topics[topic].msgtype
            out = self.remaps.get(topic, self.in_namespace(topic))
            if out in outputs_seen:
                raise ReplayError(
                    f'topics {outputs_seen[out]} and {topic} would both be published on {out}'
                )
            outputs_seen[out] = topic
            try:
                msg_class = import_message_class(msgtype)
            except ReplayError as exc:
                skipped.append(topic)
                self.get_logger().warning(f'skipping {topic}: {exc}')
                continue
            try:
                pub = self.create_publisher(msg_class, out, qos)
            except Exception as exc:  # invalid topic name etc.
                if not self.context.ok():
                    raise  # shut down by a signal during start-up
                raise ReplayError(
                    f'cannot publish {topic} on {out!r}: {" ".join(str(exc).split())}'
                ) from None
            self._publishers_by_topic[topic] = pub
            self.output_topics[topic] = pub.topic_name
            note = (
                f' -> {pub.topic_name}' if pub.topic_name != '/' + topic.removeprefix('/') else ''
            )
            self.get_logger().info(f'publishing {topic}{note} [{msgtype}]')
        if self.selected_topics and not self._publishers_by_topic:
            raise ReplayError(
                f'bag {self.bag_path!r}: none of its topics can be published here '
                f'(message types not installed): {", ".join(skipped)}'
            )
        self._clock_pub = None
        if self.publish_clock:
            self._clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, reliable(10))
        self.total_messages = sum(self._bag.topics[t].count for t in self._publishers_by_topic)

    def in_namespace(self, topic: str) -> str:
        """Return ``topic`` as published: as recorded in ``/``, else in the node's namespace."""
        return topic if self.get_namespace() == '/' else topic.lstrip('/')

    def _figures(self) -> dict:
        bag = self._bag
        if bag is None:
            return {'state': self._state}
        time_s = ''
        if self._bag_time_ns is not None:
            time_s = f'{(self._bag_time_ns - bag.start_ns) / 1e9:.2f}'
        done, total = getattr(self, '_done', 0), self.total_messages
        return {
            'state': self._state,
            'messages_published': done,
            'messages_total': total,
            'progress_percent': f'{100.0 * done / total if total else 100.0:.1f}',
            'bag_time_s': time_s,
            'bag_duration_s': f'{bag.duration_ns / 1e9:.2f}',
            'rate': self.rate,
            'loop': self.loop,
        }

    def _status(self) -> tuple[int, str]:
        levels = {
            'read error': DiagnosticStatus.ERROR,
            'waiting for subscribers': DiagnosticStatus.WARN,
        }
        return levels.get(self._state, DiagnosticStatus.OK), self._state

    # -- playback ------------------------------------------------------------
    def stop(self) -> None:
        """Ask :meth:`play` to return as soon as possible (thread-safe)."""
        self._stop.set()

    def _publish_clock(self, stamp_ns: int) -> None:
        if self._clock_pub is None:
            return
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(int(stamp_ns), 1_000_000_000)
        self._clock_pub.publish(msg)

    def _wait_for_subscribers(self) -> bool:
        pubs = self._publishers_by_topic
        timeout = self.wait_for_subscribers_s
        if timeout <= 0 or not pubs:
            return True
        names = ', '.join(p.topic_name for p in pubs.values())
        self.get_logger().info(f'waiting for subscribers on {names} (timeout {timeout:.1f} s)')
        deadline = time.monotonic() + timeout
        while not self._stop.is_set() and self.context.ok():
            lacking = [p.topic_name for p in pubs.values() if p.get_subscription_count() < 1]
            if not lacking:
                self.get_logger().info('all topics have subscribers')
                self._settle()
                return True
            if time.monotonic() >= deadline:
                self.get_logger().warning(
                    f'no subscriber on {", ".join(lacking)} after {timeout:.1f} s; starting anyway'
                )
                return False
            time.sleep(0.01)
        return False

    def _settle(self) -> None:
        """
        Wait MATCH_SETTLE_S more, /clock at the bag's start every 10 ms.

        A subscriber's side of a match lags the publisher's: a volatile reader loses what comes in
        between (seen: a learner's first three poses), and a sim-time node reads 0 until /clock.
        """
        start = self._bag.start_ns + int(round(self.start_offset_s * 1e9))
        deadline = time.monotonic() + MATCH_SETTLE_S
        while time.monotonic() < deadline and not self._stop.is_set() and self.context.ok():
            self._publish_clock(start)
            self._stop.wait(CLOCK_PERIOD_S)

    def _sleep_until(
        self, target_ns: int, clock_origin: tuple[int, int], next_stamp_ns: int
    ) -> None:
        """Sleep until ``target_ns`` (monotonic) publishing /clock every 10 ms."""
        real0, bag0 = clock_origin
        period_ns = int(CLOCK_PERIOD_S * 1e9)
        while (
            not self._stop.is_set() and self.context.ok()
        ):  # a signal's shutdown ends the wait too
            now = time.monotonic_ns()
            remaining = target_ns - now
            if remaining <= 0:
                return
            if self._clock_pub is not None:
                if now >= self._next_clock_ns:
                    bag_now = bag0 + int((now - real0) * self.rate)
                    self._publish_clock(min(bag_now, next_stamp_ns))
                    self._next_clock_ns = now + period_ns
                remaining = min(remaining, max(0, self._next_clock_ns - now))
            self._stop.wait(min(remaining / 1e9, 0.1))

    def play(self) -> Counter[str]:
        """
        Play the bag (forever if ``loop``); return messages published per output topic.

        Returns early (after logging the summary) when :meth:`stop` is called
        or the context is shut down (SIGINT / SIGTERM).
        """
        assert self._bag is not None
        counts: Counter[str] = Counter()
        self._done = 0
        if not self._publishers_by_topic:
            self.get_logger().warning('nothing to play: the bag has no topics')
            return counts
        started = time.monotonic()
        interrupted = False
        try:
            self._state = 'waiting for subscribers'
            self._wait_for_subscribers()
            self._state = 'playing'
            self._play_iterations(counts)
        except (KeyboardInterrupt, ExternalShutdownException):
            interrupted = True  # SIGINT: summary below, then main() shuts down
        except BagError:
            self._state = 'read error'
            # a damaged bag: what was published so far is delivered (acked), then the error
            # line and exit 2 (main); a clean partial replay, never a traceback
            self._finish(
                counts,
                self._done,
                time.monotonic() - started,
                False,
                word='stopped by a read error after',
            )
            raise
        except Exception:
            if self.context.ok() and not self._stop.is_set():
                raise
            interrupted = True  # publish raced with a shutdown (SIGINT / SIGTERM)
        interrupted = interrupted or self._stop.is_set() or not self.context.ok()
        self._state = 'interrupted' if interrupted else 'done'
        self._finish(counts, self._done, time.monotonic() - started, interrupted)
        return counts

    def _play_iterations(self, counts: Counter[str]) -> None:
        offset_ns = int(round(self.start_offset_s * 1e9))
        topics = list(self._publishers_by_topic)
        last_progress = time.monotonic()
        iteration = 0
        while not self._stop.is_set() and self.context.ok():
            iteration += 1
            origin: tuple[int, int] | None = None
            self._next_clock_ns = 0
            in_iteration = 0
            for topic, _msgtype, stamp, raw in self._bag.messages(topics, offset_ns):
                if self._stop.is_set() or not self.context.ok():
                    return
                if origin is None:
                    origin = (time.monotonic_ns(), stamp)
                target = origin[0] + int((stamp - origin[1]) / self.rate)
                self._sleep_until(target, origin, stamp)
                if self._stop.is_set():
                    return
                self._publish_clock(stamp)
                self._publishers_by_topic[topic].publish(raw)
                counts[self.output_topics[topic]] += 1
                self._done += 1
                self._bag_time_ns = stamp
                in_iteration += 1
                now = time.monotonic()
                if now - last_progress >= PROGRESS_PERIOD_S:
                    last_progress = now
                    real_s = (time.monotonic_ns() - origin[0]) / 1e9
                    self._log_progress(iteration, in_iteration, stamp, origin[1], real_s)
            if origin is None:
                self.get_logger().warning('no messages to play after start_offset')
                return
            if not self.loop:
                return
            self.get_logger().info(f'loop {iteration} done ({in_iteration} messages); restarting')

    def _log_progress(
        self, iteration: int, in_iteration: int, stamp_ns: int, first_stamp_ns: int, real_s: float
    ) -> None:
        total = self.total_messages
        rtf = ((stamp_ns - first_stamp_ns) / 1e9) / real_s if real_s > 0 else 0.0
        of = f'/{total}' if not self.start_offset_s else f' (of <= {total})'
        loop = f'loop {iteration}: ' if self.loop else ''
        self.get_logger().info(
            f'progress: {loop}{in_iteration}{of} messages, bag time '
            f'{(stamp_ns - self._bag.start_ns) / 1e9:.2f}/{self._bag.duration_ns / 1e9:.2f} s, '
            f'real-time factor {rtf:.2f}'
        )

    def _finish(
        self,
        counts: Counter[str],
        done: int,
        elapsed: float,
        interrupted: bool,
        word: str | None = None,
    ) -> None:
        if not interrupted:
            # let reliable subscribers receive everything before the publishers go away
            for pub in self._publishers_by_topic.values():
                try:
                    pub.wait_for_all_acked(Duration(seconds=FINAL_ACK_TIMEOUT_S))
                except Exception:  # context shut down by a signal meanwhile
                    break
            self.diagnostics.publish(wait_s=1.0)  # the last status: done (or the read error)
        per_topic = ', '.join(f'{t}: {counts.get(t, 0)}' for t in self.output_topics.values())
        word = word or ('interrupted' if interrupted else 'done')
        final_log(
            self, 'info', f'{word}: {done} messages in {elapsed:.2f} s ({per_topic})'
        )  # also after a signal

    # -- teardown ------------------------------------------------------------
    def _close_bag(self) -> None:
        bag, self._bag = self._bag, None
        if bag is not None:
            bag.close()

    def destroy_node(self) -> None:
        """Close the bag and destroy the node."""
        if self._bag is not None and not hasattr(self, '_done'):
            final_log(self, 'info', 'stopped before playing anything')
        self._stop.set()
        self._close_bag()
        super().destroy_node()


def main(argv: Sequence[str] | None = None) -> int:
    """
    Run the replay node (``argv`` like ``sys.argv``, with ``--ros-args``).

    The exit code: 0 when done or interrupted, 2 on a bad parameter or unreadable bag (one error
    line, no traceback).
    """
    return run(ReplayNode, argv, name=NAME, work=ReplayNode.play, prefix='')


if __name__ == '__main__':
    sys.exit(main())
