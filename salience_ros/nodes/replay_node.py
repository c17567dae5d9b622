"""Replay a rosbag2 bag (mcap or sqlite3) by publishing its recorded CDR bytes.

Run as a node::

    python -m salience_ros.nodes.replay_node --ros-args -p bag_path:=/data/run1 \\
        -p rate:=2.0 -p "topics:=['/camera/image_raw']" -p "remap:=['/camera/image_raw:=/image']"
    python -m salience_ros.nodes.replay_node --ros-args --params-file config/replay_node.yaml

or through the CLI-style entry :func:`replay_main` (``salience-ros replay BAG ...``)::

    replay_main(['run1', '--rate', '2', '--topics', '/a', '--remap', '/a:=/b'])

Parameters (all read-only once the node runs):

``bag_path`` (string)
    bag directory with metadata.yaml, or a single .mcap/.db3 file, or a
    directory without metadata.yaml holding one storage file or the parts
    ``<name>_N`` of one split bag (read directly, as ``ros2 bag reindex`` would).
``rate`` (double > 0, default 1.0)
    playback speed factor; 1.0 keeps the recorded inter-message timing.
``topics`` (string array, default empty = all topics)
``remap`` (string array of ``from:=to``, default empty)
``start_offset`` (double seconds >= 0, default 0.0)
    skip the first ``start_offset`` seconds of the bag.
``loop`` (bool, default false)
``publish_clock`` (bool, default true)
    publish rosgraph_msgs/Clock on /clock with the bag time, at every message
    and at 100 Hz (wall time) in between.
``wait_for_subscribers`` (double seconds >= 0, default 0.0 = do not wait)
    before the first message, wait up to this long until every data topic to
    be published has at least one subscriber (/clock is not waited for).
``qos_depth`` (int 1..100000, default 100)
    publishers are reliable, keep-last ``qos_depth``, volatile.

Timing: message *i* is published at ``t0 + (stamp_i - stamp_0) / rate`` on a
monotonic clock (absolute deadlines, so lateness never accumulates).
Exit codes: 0 done (or interrupted), 2 bad parameters / unreadable bag.  A bag that
becomes unreadable part-way (damaged chunk or page) is a partial replay: every message
before the damage is published and acknowledged, then one error line and exit 2. An mcap
file cut short (no valid footer: a killed recording) is replayed the same way up to the
cut (a warning at the start says how many complete messages survived); cut before its
first complete message, it is refused.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import threading
import time
from collections import Counter
from collections.abc import Sequence
from typing import Any

import rclpy
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)
from rclpy.duration import Duration
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterException,
    ParameterUninitializedException,
)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from salience_ros.io.bags import BagError, BagReader

NODE_NAME = 'replay_node'
CLOCK_TOPIC = '/clock'
#: Wall-clock period of /clock messages between bag messages (s): 100 Hz.
CLOCK_PERIOD_S = 0.01
#: Minimum wall time between progress lines (s).
PROGRESS_PERIOD_S = 1.0
#: How long to wait at the end for reliable subscribers to acknowledge (s).
FINAL_ACK_TIMEOUT_S = 5.0
EXIT_OK = 0
EXIT_USAGE = 2


class ReplayError(ValueError):
    """Invalid replay configuration (bad parameter, unknown topic, ...)."""


def import_message_class(msgtype: str) -> Any:
    """Return the Python class of ``pkg/msg/Name`` (also ``pkg/srv/Name_Event`` etc.).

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


def _descriptor(description: str, type_: int, *, floating: tuple[float, float] | None = None,
                integer: tuple[int, int] | None = None,
                constraints: str = '') -> ParameterDescriptor:
    desc = ParameterDescriptor(description=description, type=type_, read_only=True,
                               additional_constraints=constraints)
    if floating is not None:
        desc.floating_point_range = [FloatingPointRange(
            from_value=floating[0], to_value=floating[1], step=0.0)]
    if integer is not None:
        desc.integer_range = [IntegerRange(from_value=integer[0], to_value=integer[1], step=1)]
    return desc


#: name -> (default or Parameter.Type for "no default", descriptor)
PARAMETERS: dict[str, tuple[Any, ParameterDescriptor]] = {
    'bag_path': ('', _descriptor(
        'rosbag2 bag directory (with metadata.yaml) or a single .mcap/.db3 file',
        ParameterType.PARAMETER_STRING, constraints='must name an existing bag')),
    'rate': (1.0, _descriptor(
        'playback speed factor; 1.0 keeps the recorded timing',
        ParameterType.PARAMETER_DOUBLE, floating=(0.001, 1000.0))),
    'topics': (Parameter.Type.STRING_ARRAY, _descriptor(
        'topics to play; empty = all topics of the bag',
        ParameterType.PARAMETER_STRING_ARRAY, constraints='each must be a topic of the bag')),
    'remap': (Parameter.Type.STRING_ARRAY, _descriptor(
        "topic remappings 'from:=to' applied to the published topics",
        ParameterType.PARAMETER_STRING_ARRAY, constraints="each 'from:=to', from in the bag")),
    'start_offset': (0.0, _descriptor(
        'skip this many seconds from the start of the bag',
        ParameterType.PARAMETER_DOUBLE, floating=(0.0, 1.0e9))),
    'loop': (False, _descriptor(
        'play the bag again and again', ParameterType.PARAMETER_BOOL)),
    'publish_clock': (True, _descriptor(
        'publish rosgraph_msgs/Clock on /clock with the bag time (at each message and '
        'at 100 Hz between)', ParameterType.PARAMETER_BOOL)),
    'wait_for_subscribers': (0.0, _descriptor(
        'seconds to wait before the first message until every played topic has a '
        'subscriber; 0 = do not wait', ParameterType.PARAMETER_DOUBLE,
        floating=(0.0, 86400.0))),
    'qos_depth': (100, _descriptor(
        'keep-last depth of the reliable, volatile publishers',
        ParameterType.PARAMETER_INTEGER, integer=(1, 100000))),
}


def parse_remaps(entries: Sequence[str]) -> dict[str, str]:
    """Parse ``['from:=to', ...]`` into a dict.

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


def _qualify(topic: str) -> str:
    return topic if topic.startswith('/') else '/' + topic


class ReplayNode(Node):
    """Publish the messages of a bag with their recorded timing.

    Construction declares and validates the parameters, opens the bag and
    creates one publisher per played topic (plus /clock); :meth:`play` then
    blocks until the bag is done (forever with ``loop``) and returns the
    per-output-topic message counts.

    :param kwargs: passed to :class:`rclpy.node.Node` (e.g. ``context``,
        ``parameter_overrides``, ``cli_args``).
    :raises ReplayError: invalid parameter.
    :raises BagError: the bag cannot be read.
    """

    def __init__(self, node_name: str = NODE_NAME, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._bag: BagReader | None = None
        self._stop = threading.Event()
        try:
            self._read_parameters()
            self._open_bag()
            self._create_publishers()
        except BaseException:
            self._close_bag()
            raise

    # -- setup ---------------------------------------------------------------
    def _read_parameters(self) -> None:
        values: dict[str, Any] = {}
        for name, (default, descriptor) in PARAMETERS.items():
            try:
                self.declare_parameter(name, default, descriptor)
            except InvalidParameterTypeException as exc:
                kind = {ParameterType.PARAMETER_DOUBLE: 'a double (e.g. 2.0)',
                        ParameterType.PARAMETER_INTEGER: 'an integer',
                        ParameterType.PARAMETER_BOOL: 'a bool (true/false)',
                        ParameterType.PARAMETER_STRING: 'a string',
                        ParameterType.PARAMETER_STRING_ARRAY:
                            "a string array (e.g. \"['/a', '/b']\")"}[descriptor.type]
                raise ReplayError(f'parameter {name} must be {kind}: {exc}') from None
            except (InvalidParameterValueException, ParameterException) as exc:
                raise ReplayError(f'parameter {name}: {" ".join(str(exc).split())}') from None
            try:
                values[name] = self.get_parameter(name).value
            except ParameterUninitializedException:  # array declared without a default
                values[name] = []
        self.bag_path: str = (values['bag_path'] or '').strip()
        if not self.bag_path:
            raise ReplayError('parameter bag_path is empty; set -p bag_path:=<bag>')
        self.rate: float = float(values['rate'])
        if not self.rate > 0.0:
            raise ReplayError(f'parameter rate must be > 0, got {self.rate}')
        self.start_offset_s: float = float(values['start_offset'])
        if self.start_offset_s < 0.0:
            raise ReplayError(f'parameter start_offset must be >= 0 s, got {self.start_offset_s}')
        self.wait_for_subscribers_s: float = float(values['wait_for_subscribers'])
        if self.wait_for_subscribers_s < 0.0:
            raise ReplayError('parameter wait_for_subscribers must be >= 0 s, '
                              f'got {self.wait_for_subscribers_s}')
        self.qos_depth: int = int(values['qos_depth'])
        if self.qos_depth < 1:
            raise ReplayError(f'parameter qos_depth must be >= 1, got {self.qos_depth}')
        self.loop: bool = bool(values['loop'])
        self.publish_clock: bool = bool(values['publish_clock'])
        self.topic_filter: list[str] = [t.strip() for t in (values['topics'] or []) if t.strip()]
        self.remaps: dict[str, str] = parse_remaps(list(values['remap'] or []))

    def _open_bag(self) -> None:
        self._bag = BagReader(self.bag_path, reindex=True, recover=True)
        bag = self._bag
        for part, count in bag.salvaged_files:
            self.get_logger().warning(
                f'{part} was cut short (no valid mcap footer, e.g. a recording that was killed): replaying '
                f'the {count} complete messages read before the cut')
        if bag.reindexed_files:
            self.get_logger().warning(
                f'{self.bag_path} has no metadata.yaml: reading its storage files directly as '
                f'one bag ({", ".join(p.name for p in bag.reindexed_files)})')
        self.get_logger().info(
            f'opened bag {self.bag_path} ({bag.storage}): {bag.message_count} messages, '
            f'{len(bag.topics)} topics, {bag.duration_ns / 1e9:.3f} s')
        for name, info in bag.topics.items():
            self.get_logger().info(f'  {name} [{info.msgtype}]: {info.count} messages')

        if self.topic_filter:
            missing = sorted(set(self.topic_filter) - set(bag.topics))
            if missing:
                raise ReplayError(
                    f'topics not in bag {self.bag_path}: {", ".join(missing)} '
                    f'(bag has: {", ".join(bag.topics) or "none"})')
            selected = [t for t in bag.topics if t in set(self.topic_filter)]
        else:
            selected = list(bag.topics)
        unknown_remaps = sorted(set(self.remaps) - set(bag.topics))
        if unknown_remaps:
            raise ReplayError(f'remap source topic(s) not in bag: {", ".join(unknown_remaps)}')
        self.selected_topics: list[str] = selected
        bag_end_s = bag.duration_ns / 1e9
        if self.start_offset_s > 0 and bag.message_count and self.start_offset_s > bag_end_s:
            raise ReplayError(f'start_offset {self.start_offset_s} s is beyond the end of the '
                              f'bag ({bag_end_s:.3f} s)')

    def _create_publishers(self) -> None:
        assert self._bag is not None
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self.qos_depth,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
        self._publishers_by_topic: dict[str, Any] = {}
        self.output_topics: dict[str, str] = {}
        skipped: list[str] = []
        outputs_seen: dict[str, str] = {}
        for topic in self.selected_topics:
            msgtype = self._bag.topics[topic].msgtype
            out = self.remaps.get(topic, topic)
            if out in outputs_seen:
                raise ReplayError(f'topics {outputs_seen[out]} and {topic} would both be '
                                  f'published on {out}')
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
                raise ReplayError(f'cannot publish {topic} on {out!r}: '
                                  f'{" ".join(str(exc).split())}') from None
            self._publishers_by_topic[topic] = pub
            self.output_topics[topic] = pub.topic_name
            note = f' -> {pub.topic_name}' if pub.topic_name != _qualify(topic) else ''
            self.get_logger().info(f'publishing {topic}{note} [{msgtype}]')
        if self.selected_topics and not self._publishers_by_topic:
            raise ReplayError(f'bag {self.bag_path!r}: none of its topics can be published here '
                              f'(message types not installed): {", ".join(skipped)}')
        self._clock_pub = None
        if self.publish_clock:
            from rosgraph_msgs.msg import Clock
            self._clock_msg_class = Clock
            self._clock_pub = self.create_publisher(
                Clock, CLOCK_TOPIC, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                               durability=DurabilityPolicy.VOLATILE))
        self.total_messages = sum(self._bag.topics[t].count for t in self._publishers_by_topic)

    # -- playback ------------------------------------------------------------
    def stop(self) -> None:
        """Ask :meth:`play` to return as soon as possible (thread-safe)."""
        self._stop.set()

    def _publish_clock(self, stamp_ns: int) -> None:
        if self._clock_pub is None:
            return
        msg = self._clock_msg_class()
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
                return True
            if time.monotonic() >= deadline:
                self.get_logger().warning(
                    f'no subscriber on {", ".join(lacking)} after {timeout:.1f} s; starting anyway')
                return False
            time.sleep(0.01)
        return False

    def _sleep_until(self, target_ns: int, clock_origin: tuple[int, int],
                     next_stamp_ns: int) -> None:
        """Sleep until ``target_ns`` (monotonic) publishing /clock every 10 ms."""
        real0, bag0 = clock_origin
        period_ns = int(CLOCK_PERIOD_S * 1e9)
        while not self._stop.is_set():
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
            self._stop.wait(remaining / 1e9)

    def play(self) -> Counter[str]:
        """Play the bag (forever if ``loop``); return messages published per output topic.

        Returns early (after logging the summary) when :meth:`stop` is called
        or the context is shut down (SIGINT / SIGTERM).
        """
        assert self._bag is not None
        counts: Counter[str] = Counter()
        if not self._publishers_by_topic:
            self.get_logger().warning('nothing to play: the bag has no topics')
            return counts
        started = time.monotonic()
        self._done = 0
        interrupted = False
        try:
            self._wait_for_subscribers()
            self._play_iterations(counts)
        except (KeyboardInterrupt, ExternalShutdownException):
            interrupted = True  # SIGINT: summary below, then main() shuts down
        except BagError:
            # a damaged bag: what was published so far is delivered (acked), then the error
            # line and exit 2 (main); a clean partial replay, never a traceback
            self._finish(counts, self._done, time.monotonic() - started, False,
                         word='stopped by a read error after')
            raise
        except Exception:
            if self.context.ok() and not self._stop.is_set():
                raise
            interrupted = True  # publish raced with a shutdown (SIGINT / SIGTERM)
        interrupted = interrupted or self._stop.is_set() or not self.context.ok()
        self._finish(counts, self._done, time.monotonic() - started, interrupted)
        return counts

    def _play_iterations(self, counts: Counter[str]) -> None:
        assert self._bag is not None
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

    def _log_progress(self, iteration: int, in_iteration: int, stamp_ns: int,
                      first_stamp_ns: int, real_s: float) -> None:
        assert self._bag is not None
        total = self.total_messages
        rtf = ((stamp_ns - first_stamp_ns) / 1e9) / real_s if real_s > 0 else 0.0
        of = f'/{total}' if not self.start_offset_s else f' (of <= {total})'
        loop = f'loop {iteration}: ' if self.loop else ''
        self.get_logger().info(
            f'progress: {loop}{in_iteration}{of} messages, bag time '
            f'{(stamp_ns - self._bag.start_ns) / 1e9:.2f}/{self._bag.duration_ns / 1e9:.2f} s, '
            f'real-time factor {rtf:.2f}')

    def _finish(self, counts: Counter[str], done: int, elapsed: float,
                interrupted: bool, word: str | None = None) -> None:
        if not interrupted:
            # let reliable subscribers receive everything before the publishers go away
            for pub in self._publishers_by_topic.values():
                try:
                    pub.wait_for_all_acked(Duration(seconds=FINAL_ACK_TIMEOUT_S))
                except Exception:  # context shut down by a signal meanwhile
                    break
        per_topic = ', '.join(f'{t}: {counts.get(t, 0)}' for t in self.output_topics.values())
        word = word or ('interrupted' if interrupted else 'done')
        # after a signal the context is gone; a child logger avoids the rosout publisher
        logger = (self.get_logger() if self.context.ok()
                  else rclpy.logging.get_logger(f'{self.get_name()}.shutdown'))
        logger.info(f'{word}: {done} messages in {elapsed:.2f} s ({per_topic})')

    # -- teardown ------------------------------------------------------------
    def _close_bag(self) -> None:
        bag, self._bag = self._bag, None
        if bag is not None:
            bag.close()

    def destroy_node(self) -> None:
        """Close the bag and destroy the node."""
        self._stop.set()
        self._close_bag()
        super().destroy_node()


def _spin_in_background(node: Node) -> tuple[SingleThreadedExecutor, threading.Thread]:
    """Serve the node's services (parameters) while the main thread plays."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)

    def run() -> None:
        try:
            executor.spin()
        except (ExternalShutdownException, KeyboardInterrupt):
            pass
        except Exception:  # context torn down while waiting
            if node.context.ok():
                raise

    thread = threading.Thread(target=run, name='replay_executor', daemon=True)
    thread.start()
    return executor, thread


def main(argv: Sequence[str] | None = None) -> int:
    """Run the replay node (``argv`` like ``sys.argv``, incl. ``--ros-args``).

    :returns: process exit code: 0 when done or interrupted, 2 on a bad
        parameter or unreadable bag (reported as one error line, no traceback).
    """
    args = list(sys.argv if argv is None else argv)
    try:
        rclpy.init(args=args)
    except Exception as exc:
        print(f'[ERROR] [{NODE_NAME}]: cannot start: {" ".join(str(exc).split())}',
              file=sys.stderr)
        return EXIT_USAGE
    node = None
    executor = thread = None
    code = EXIT_OK
    try:
        node = ReplayNode()
        executor, thread = _spin_in_background(node)
        node.play()
    except (ReplayError, BagError) as exc:
        rclpy.logging.get_logger(NODE_NAME).error(str(exc))
        code = EXIT_USAGE
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise  # a bug: show the traceback
        # else: SIGINT/SIGTERM shut the context down under us (e.g. during start-up)
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if thread is not None:
            thread.join(timeout=2.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def _float_text(value: float) -> str:
    text = repr(float(value))
    return text if any(c in text for c in '.einf') else text + '.0'


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of ``salience-ros replay``."""
    parser = argparse.ArgumentParser(
        prog='salience-ros replay',
        description='Replay a rosbag2 bag (mcap or sqlite3) with its recorded timing.')
    parser.add_argument('bag', metavar='BAG', help='bag directory or .mcap/.db3 file')
    parser.add_argument('--rate', type=float, default=1.0,
                        help='speed factor, > 0 (default 1.0 = recorded timing)')
    parser.add_argument('--topics', nargs='+', default=[], metavar='T',
                        help='topics to play (default: all)')
    parser.add_argument('--remap', nargs='+', default=[], metavar='FROM:=TO',
                        help='publish topic FROM on TO')
    parser.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                        help='skip the first S seconds of the bag')
    parser.add_argument('--loop', action='store_true', help='play again and again')
    parser.add_argument('--no-clock', action='store_true', help='do not publish /clock')
    parser.add_argument('--wait-for-subscribers', type=float, default=0.0, metavar='SEC',
                        help='wait up to SEC s for a subscriber on every topic before starting')
    parser.add_argument('--qos-depth', type=int, default=100, metavar='N',
                        help='keep-last depth of the reliable publishers (default 100)')
    return parser


def replay_arguments(argv: Sequence[str]) -> list[str]:
    """Translate ``BAG [--rate R] ...`` into ``--ros-args -p ...`` arguments.

    Arguments after a literal ``--ros-args`` are passed through unchanged.

    :raises SystemExit: on invalid arguments (argparse).
    """
    argv = list(argv)
    extra: list[str] = []
    if '--ros-args' in argv:
        cut = argv.index('--ros-args')
        argv, extra = argv[:cut], argv[cut + 1:]
    parser = build_parser()
    ns = parser.parse_args(argv)
    if not ns.rate > 0:
        parser.error(f'--rate must be > 0, got {ns.rate}')
    if ns.start_offset < 0:
        parser.error(f'--start-offset must be >= 0, got {ns.start_offset}')
    if ns.wait_for_subscribers < 0:
        parser.error(f'--wait-for-subscribers must be >= 0, got {ns.wait_for_subscribers}')
    params = [
        f'bag_path:={json.dumps(ns.bag)}',
        f'rate:={_float_text(ns.rate)}',
        f'start_offset:={_float_text(ns.start_offset)}',
        f'loop:={"true" if ns.loop else "false"}',
        f'publish_clock:={"false" if ns.no_clock else "true"}',
        f'wait_for_subscribers:={_float_text(ns.wait_for_subscribers)}',
        f'qos_depth:={ns.qos_depth}',
    ]
    if ns.topics:
        params.append(f'topics:={json.dumps(ns.topics)}')
    if ns.remap:
        params.append(f'remap:={json.dumps(ns.remap)}')
    ros_args = ['--ros-args']
    for param in params:
        ros_args += ['-p', param]
    return ros_args + extra


def replay_main(argv: Sequence[str] | None = None) -> int:
    """CLI entry: ``BAG [--rate R] [--topics T ...] [--remap a:=b ...] [--start-offset S]
    [--loop] [--no-clock] [--wait-for-subscribers SEC]``.

    :param argv: arguments without the program name (default ``sys.argv[1:]``).
    :returns: process exit code (see :func:`main`).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    return main([NODE_NAME, *replay_arguments(argv)])


def _module_main() -> int:
    argv = sys.argv[1:]
    # `python -m salience_ros.nodes.replay_node BAG --rate 2` -> CLI style
    if argv and argv[0] != '--ros-args' and not argv[0].startswith('--ros-'):
        return replay_main(argv)
    return main(sys.argv)


if __name__ == '__main__':
    sys.exit(_module_main())
