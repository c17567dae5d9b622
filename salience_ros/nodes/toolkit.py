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
What every node of the package shares.

QoS profiles, sensor subscriptions, /diagnostics, message builders, parameter descriptors,
declaration and validation, throttled warnings keyed by kind, main().

Over 600 lines on purpose: what every node shares in one import, so that the nodes stay thin and
behave alike (names, QoS, health, parameters, start and stop).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
import os
import sys
import tempfile
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    NameValidationException,
    ParameterException,
)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    qos_profile_sensor_data,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.qos_overriding_options import QoSOverridingOptions
from std_msgs.msg import Float32MultiArray, Header, MultiArrayDimension

from . import stopping
from ..io.parameter_files import (
    addresses,
    read_parameter_file,
    Setting,
    setting_from_override,
    SettingsError,
)
from ..io.parameters import unknown_parameter


def reliable(depth: int = 100) -> QoSProfile:
    """Reliable, volatile, keep-last ``depth``: frames and matches between the package's nodes."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE
    )


#: Frames and matches between the package's nodes.
RELIABLE = reliable()
#: Processed frames (/salience/frame): 10 s at 100 Hz queue, so a node stalled for a moment on a
#: busy machine loses none (seen with 100: one frame in a Nordland 10x run while a guard ran).
FRAMES = reliable(1000)
#: The last value stays for late subscribers (the mask in force).
LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


def sensor_qos(depth: int = 10) -> QoSProfile:
    """
    Return the sensor data QoS: best effort, volatile, keep-last ``depth``.

    What camera drivers publish with.
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=qos_profile_sensor_data.reliability,
        durability=qos_profile_sensor_data.durability,
    )


#: Where every node's health goes (absolute: diagnostic aggregators listen there, whatever the
#: namespace; the status name is the node's fully qualified name).
DIAGNOSTICS_TOPIC = '/diagnostics'
DIAGNOSTICS_PERIOD_S = 1.0
#: Parameters rclpy declares for a subscription made with qos_overrides enabled.
QOS_OVERRIDES = 'qos_overrides.'


def node_time_ns(node: Node) -> int | None:
    """
    Return the node clock's time (ns), None while it has not started.

    Under ``use_sim_time`` it reads 0 until the first /clock message: a frame taken then is
    dated by its own stamp, not measured against 0.
    """
    now = node.get_clock().now().nanoseconds
    return now if now > 0 else None


def sensor_subscription(node: Node, message_type, topic: str, callback, *, depth: int):
    """
    Subscribe to sensor data: best effort, volatile, keep-last ``depth`` by default.

    A best-effort subscription hears reliable and best-effort publishers alike. Its
    reliability, history and depth can be set at start with rclpy's parameters
    ``qos_overrides.<resolved topic>.subscription.<policy>`` (``salience-ros run`` makes the
    replayed inputs reliable so that no frame is lost).
    """
    return node.create_subscription(
        message_type,
        topic,
        callback,
        sensor_qos(depth),
        qos_overriding_options=QoSOverridingOptions.with_default_policies(),
    )


def plural(count: int, noun: str) -> str:
    """Return "1 push", "2 pushes", "0 gaps": the count and the noun, plural unless 1."""
    ending = 'es' if noun.endswith(('s', 'sh', 'ch', 'x')) else 's'
    return f'{count} {noun}' if count == 1 else f'{count} {noun}{ending}'


def qos_text(endpoint) -> str:
    """Return an endpoint's reliability and depth in words: ``best effort, depth 10``."""
    profile = endpoint.qos_profile
    word = 'reliable' if profile.reliability == ReliabilityPolicy.RELIABLE else 'best effort'
    return f'{word}, depth {profile.depth}'


class NodeDiagnostics:
    """
    A node's health on ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``) every second.

    The timer runs on the steady clock, so the status keeps coming when the node clock stops
    (sim time without ``/clock``, a paused bag): that is when it matters. The header stamp is the
    node clock's. One ``DiagnosticStatus``: ``name`` the node's fully qualified name,
    ``hardware_id`` empty, ``values`` the keys of :meth:`values` and the node's own.

    Levels: ERROR when the node expects input (``expects``) and none came for ``timeout_s``
    seconds after some had come (0 = never); WARN when inputs were skipped in the last period or
    none has come yet; else OK. ``state()`` of the node may return a worse (level, message).
    """

    def __init__(
        self,
        node: Node,
        *,
        expects: str = '',
        timeout_s: float = 0.0,
        values: Callable[[], dict] = dict,
        state: Callable[[], tuple[int, str] | None] = lambda: None,
    ) -> None:
        self._node = node
        self._expects = expects
        self._timeout_ns = int(timeout_s * 1e9)
        self._values = values
        self._state = state
        self.frames_in = self.frames_out = 0
        self.skipped: Counter[str] = Counter()
        self._skipped_before = 0
        self._latency = [0.0, 0]
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_input_ns: int | None = None
        self._publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        node.create_timer(DIAGNOSTICS_PERIOD_S, self.publish, clock=self._steady)

    def received(self) -> None:
        """Count one input (a frame)."""
        self.frames_in += 1
        self._last_input_ns = self._steady.now().nanoseconds

    def sent(self, stamp_ns: int | None = None) -> None:
        """Count one output; ``stamp_ns``: its input's stamp, for the latency (node clock)."""
        self.frames_out += 1
        now = node_time_ns(self._node)
        if stamp_ns is not None and now is not None:
            self._latency[0] += (now - stamp_ns) / 1e6
            self._latency[1] += 1

    def skip(self, reason: str) -> None:
        """Count one input skipped for ``reason`` (a short kind: ``wrong size``)."""
        self.skipped[reason] += 1

    def values(self) -> dict:
        """Return the common keys (and start the next period's figures)."""
        total = sum(self.skipped.values())
        since = ''
        if self._last_input_ns is not None:
            since = f'{(self._steady.now().nanoseconds - self._last_input_ns) / 1e9:.1f}'
        latency = f'{self._latency[0] / self._latency[1]:.1f}' if self._latency[1] else ''
        result = {
            'frames_in': self.frames_in,
            'frames_out': self.frames_out,
            'skipped': total,
            'skipped_last_period': total - self._skipped_before,
            'latency_ms': latency,
            'seconds_since_input': since,
        }
        result.update({f'skipped {kind}': count for kind, count in sorted(self.skipped.items())})
        self._skipped_before, self._latency = total, [0.0, 0]
        return result

    def status(self) -> DiagnosticStatus:
        """Return the node's status now (see the class doc for the levels)."""
        values = self.values()
        level, message = DiagnosticStatus.OK, 'running'
        if self._expects and self._last_input_ns is None:
            level, message = DiagnosticStatus.WARN, f'no {self._expects} yet'
        elif (
            self._expects
            and self._timeout_ns > 0
            and self._steady.now().nanoseconds - self._last_input_ns > self._timeout_ns
        ):
            level = DiagnosticStatus.ERROR
            message = f'no {self._expects} for {values["seconds_since_input"]} s'
        elif values['skipped_last_period']:
            level = DiagnosticStatus.WARN
            message = f'{values["skipped_last_period"]} skipped in the last period'
        worse = self._state()
        if worse is not None and worse[0] >= level:
            level, message = worse
        values.update(self._values())
        return DiagnosticStatus(
            level=level,
            name=self._node.get_fully_qualified_name(),
            message=message,
            hardware_id='',
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
        )

    def publish(self, *, wait_s: float = 0.0) -> None:
        """
        Publish the status now (the timer calls it every second).

        ``wait_s``: then wait as long for the subscribers to have it (a last status before the
        process ends).
        """
        try:
            header = Header(stamp=self._node.get_clock().now().to_msg())
            self._publisher.publish(DiagnosticArray(header=header, status=[self.status()]))
            if wait_s > 0:
                self._publisher.wait_for_all_acked(Duration(seconds=wait_s))
        except Exception:  # noqa: BLE001 - the context went down (a stop signal) under the call
            if self._node.context.ok():
                raise


def match_message(header, *, template_index: int, score: float, query_index: int) -> PointStamped:
    """
    Return a place match as ``PointStamped``: the query frame's ``header``.

    ``point.x`` the matched template index (0-based), ``point.y`` the score (distinctiveness
    margin, >= 0, higher is better; NaN for a partial sequence, fewer than ds frames), ``point.z``
    the query frame index (0-based).
    """
    message = PointStamped()
    message.header = header
    message.point.x = float(template_index)
    message.point.y = float(score)
    message.point.z = float(query_index)
    return message


def mask_message(weights, *, rows: int, cols: int) -> Float32MultiArray:
    """
    Return a region mask as ``Float32MultiArray``.

    Dim ``rows`` (stride rows*cols), ``cols`` (stride cols), the weights row-major.
    """
    message = Float32MultiArray()
    message.layout.dim = [
        MultiArrayDimension(label='rows', size=rows, stride=rows * cols),
        MultiArrayDimension(label='cols', size=cols, stride=cols),
    ]
    message.data = [float(w) for w in weights]
    return message


class ThrottledWarnings:
    """
    Warnings counted per kind and logged at most once per ``interval_s`` per kind.

    The first always.

    The kind of an error is its class's ``kind`` attribute (the ImageMessageError subclasses have
    one), else the class name. ``counts`` holds every warning, logged or not.
    """

    def __init__(self, logger, *, interval_s: float = 5.0) -> None:
        self._logger = logger
        self._interval_s = interval_s
        self._last: dict[str, float] = {}
        self.counts: Counter[str] = Counter()

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    @staticmethod
    def kind_of(error: BaseException) -> str:
        return getattr(type(error), 'kind', type(error).__name__)

    def warn(self, kind: str, text: Callable[[int], str]) -> bool:
        """
        Count one ``kind``.

        Log ``text(count of kind)`` unless one was logged within the interval. Returns whether it
        was logged.
        """
        self.counts[kind] += 1
        now = time.monotonic()
        if now - self._last.get(kind, -self._interval_s) < self._interval_s:
            return False
        self._last[kind] = now
        self._logger.warning(text(self.counts[kind]))
        return True

    def warn_error(self, error: BaseException, text: Callable[[int], str]) -> bool:
        """:meth:`warn` keyed by the class of ``error``."""
        return self.warn(self.kind_of(error), text)


#: How a parameter of each type is written, for the error on a value of another type.
_TYPE_TEXT = {
    Parameter.Type.BOOL: 'a bool (true/false)',
    Parameter.Type.INTEGER: 'an integer',
    Parameter.Type.DOUBLE: 'a double (e.g. 2.0)',
    Parameter.Type.STRING: 'a string',
    Parameter.Type.STRING_ARRAY: "a string array (e.g. \"['/a', '/b']\")",
    Parameter.Type.INTEGER_ARRAY: 'an integer array (e.g. [0, 0, 10, 10])',
    Parameter.Type.DOUBLE_ARRAY: 'a double array (e.g. [1.0, 2.0])',
}


#: What this process's ROS arguments set at start (``--params-file`` files, ``-p``), as rcl reads
#: them (recorded by :func:`ros_argument_problem`; rclpy has no public view of a node's overrides).
_start_up: list[Setting] = []


def _refusal(error: Exception, name: str) -> str:
    """Rclpy's text for a refused value, without its boilerplate: the reason only."""
    text = ' '.join(str(error).split())
    if 'Reason: ' in text:
        text = text.split('Reason: ', 1)[1]
    return text.removesuffix(f': {name}')


def declare_parameters(
    node: Node, specification: dict[str, tuple[object, ParameterDescriptor]]
) -> dict:
    """
    Declare ``{name: (default, descriptor)}`` on ``node``; return the values in force.

    A start-up value (params file, ``-p``) of the wrong type or refused (range, on-set callback)
    raises ValueError ``parameter NAME must be KIND: ...`` / ``parameter NAME: reason``, one line.
    So does a start-up value for a parameter the node does not have (``-p no_such:=3``, ``dss:`` in
    a section of a params file that addresses this node: rclpy keeps such overrides and ignores
    them), except a name of a wildcard (``/**``, ``/*``) section, which is meant for several nodes.
    """
    for name, (default, info) in specification.items():
        try:
            node.declare_parameter(name, default, info)
        except InvalidParameterTypeException as error:
            kind = Parameter.Type.from_parameter_value(default)
            raise ValueError(
                f'parameter {name} must be {_TYPE_TEXT.get(kind, kind.name.lower())}: '
                f'{_refusal(error, name)}'
            ) from None
        except (InvalidParameterValueException, ParameterException) as error:
            raise ValueError(f'parameter {name}: {_refusal(error, name)}') from None
    fqn = node.get_fully_qualified_name()
    unknown = {}
    for setting in _start_up:
        if (
            addresses(setting.section, fqn)
            and not setting.wildcard
            and not node.has_parameter(setting.name)
            and not setting.name.startswith(QOS_OVERRIDES)  # declared with the subscriptions
        ):
            where = (
                ''
                if setting.source == '-p'
                else f'--params-file {setting.source}: section {setting.section!r}: '
            )
            unknown.setdefault(
                setting.name,
                where + unknown_parameter(node.get_name(), setting.name, specification),
            )
    if unknown:
        raise ValueError('; '.join(unknown.values()))
    return {name: node.get_parameter(name).value for name in specification}


def descriptor(
    description: str,
    *,
    read_only: bool = False,
    floating: tuple[float, float] | None = None,
    integer: tuple[int, int] | None = None,
    constraints: str = '',
) -> ParameterDescriptor:
    """
    Return a ParameterDescriptor with a description, numeric range and constraint text.

    The range and constraint text are optional.
    """
    result = ParameterDescriptor(
        description=description, read_only=read_only, additional_constraints=constraints
    )
    if floating is not None:
        result.floating_point_range = [
            FloatingPointRange(
                from_value=float(floating[0]), to_value=float(floating[1]), step=0.0
            )
        ]
    if integer is not None:
        result.integer_range = [
            IntegerRange(from_value=int(integer[0]), to_value=int(integer[1]), step=1)
        ]
    return result


def fixed(description: str, **ranges) -> ParameterDescriptor:
    """:func:`descriptor` of a read-only parameter (set at start, fixed while the node runs)."""
    return descriptor(description, read_only=True, **ranges)


class ValidatedParameters:
    """
    Declares a node's parameters with validation that also covers the start-up values.

    ``validate(changes: dict[name, value]) -> str | None`` returns the reason to
    reject (the old values stay), ``apply(changes)`` runs after acceptance. The
    on-set callback is registered before ``declare_parameter`` so a bad value in a
    params file or ``-p`` override is refused at start with its reason.
    """

    def __init__(
        self, node: Node, *, validate: Callable[[dict], str | None], apply: Callable[[dict], None]
    ):
        self._node = node
        self._validate = validate
        self._apply = apply
        self._declaring = True
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    @property
    def declaring(self) -> bool:
        """Return True while the start-up values are checked (no old value to keep yet)."""
        return self._declaring

    def declare(self, specification: dict[str, tuple[object, ParameterDescriptor]]) -> dict:
        """:func:`declare_parameters` with this validation; return the values in force."""
        values = declare_parameters(self._node, specification)
        self._declaring = False
        return values

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters}
        try:
            reason = self._validate(changes)
        except (TypeError, ValueError) as error:
            reason = str(error)
        if reason:
            if not self._declaring:
                self._node.get_logger().warning(f'rejected {", ".join(changes)}: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _post_set(self, parameters: list[Parameter]) -> None:
        if not self._declaring:
            self._apply({p.name: p.value for p in parameters})


def final_log(node: Node, level: str, text: str) -> None:
    """
    Log at shutdown.

    Through the node while its context lives, else to stderr (rosout is gone, or goes while
    logging: after a stop signal or in the clean-up, rclpy may shut it down under the call).
    """
    if node.context.ok() and not stopping.received and stopping.phase() != 'stopping':
        try:
            getattr(node.get_logger(), level)(text)
            return
        except Exception:  # noqa: BLE001 - the context went down under the call
            pass
    print(f'[{level.upper()}] [{node.get_name()}]: {text}', file=sys.stderr, flush=True)


def _spin_in_background(executor: SingleThreadedExecutor, node: Node) -> threading.Thread:
    """
    Serve the node's callbacks in a thread while the main thread works.

    Services, parameters.
    """
    executor.add_node(node)

    def spin() -> None:
        try:
            executor.spin()
        except (ExternalShutdownException, KeyboardInterrupt):
            pass
        except Exception:  # context torn down while waiting
            if node.context.ok():
                raise

    thread = threading.Thread(target=spin, name=f'{node.get_name()}_executor', daemon=True)
    thread.start()
    return thread


def ros_argument_problem(arguments: Sequence[str]) -> str | None:
    """
    Return what rcl would refuse in ``arguments`` (after ``--ros-args``), or None.

    Said in one line naming it: a ``--params-file`` that is missing, not a parameter file (rclpy's
    parser) or holds a value rcl refuses, a ``-p`` / ``-r`` without ``:=``. Records what they set
    for :func:`declare_parameters`.
    """
    settings = []
    inside, items, k = False, list(arguments), 0
    while k < len(items):
        item = items[k]
        if item == '--ros-args':
            inside = True
        elif item == '--':
            inside = False
        elif inside and item in ('--params-file', '-p', '--param', '-r', '--remap'):
            if k + 1 >= len(items):
                return f'{item} needs a value'
            value = items[k + 1]
            k += 1
            try:
                if item == '--params-file':
                    settings += read_parameter_file(value)
                elif ':=' not in value or not value.split(':=', 1)[0].strip():
                    return (
                        f'{item} {value}: expected '
                        f'{"NAME:=VALUE" if item in ("-p", "--param") else "FROM:=TO"}'
                    )
                elif item in ('-p', '--param'):
                    settings.append(setting_from_override(value))
            except SettingsError as error:
                return f'--params-file {error}' if item == '--params-file' else str(error)
        k += 1
    _start_up[:] = settings
    return None


def _init_rclpy(arguments: list[str]) -> None:
    """
    ``rclpy.init(args=arguments)``.

    What rcl prints while refusing them (its own error lines) is dropped, so the refusal is the one
    line of :func:`run`.
    """
    sys.stderr.flush()
    saved = os.dup(2)
    failed = True
    with tempfile.TemporaryFile() as capture:
        os.dup2(capture.fileno(), 2)
        try:
            rclpy.init(args=arguments)
            failed = False
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            if not failed:  # warnings of a start that went on: shown as usual
                capture.seek(0)
                os.write(2, capture.read())


class _Running:
    """What :func:`run` has started, torn down once whatever stops it."""

    def __init__(self) -> None:
        self.node = self.executor = self.thread = None
        self.closed = False

    def close(self) -> None:
        stopping.set_phase('stopping')  # a further signal no longer interrupts the clean-up
        if self.closed:
            return
        self.closed = True
        if self.executor is not None:
            self.executor.shutdown(timeout_sec=1.0)
        if self.thread is not None:
            self.thread.join(timeout=2.0)
        if self.node is not None:
            self.node.destroy_node()
        try:
            rclpy.try_shutdown()
        except Exception:  # noqa: BLE001 - rclpy's signal thread shut the context down meanwhile
            if rclpy.ok():
                raise
        finally:
            # rclpy's shutdown left the default action (a late SIGTERM: killed).
            stopping.reinstall()


def run(
    make_node: Callable[[], Node],
    argv: Sequence[str] | None = None,
    *,
    name: str,
    work: Callable[[Node], object] | None = None,
    prefix: str = 'cannot start: ',
) -> int:
    """
    Run the Jazzy main idiom around ``make_node``.

    ``argv`` like ``sys.argv``, with ``--ros-args``.

    Without ``work`` the node spins until shutdown; with it, ``work(node)`` runs in the main thread
    while a background executor serves the node, and its return ends the process. A ValueError (bad
    start-up parameter, or one ``work`` raises) is one error line, ``prefix`` + its text, exit 2;
    arguments rcl refuses (a missing params file, ``-p garbage``) are one line too, before rclpy
    starts. SIGINT/SIGTERM at any moment: a clean stop without a traceback, exit 0 (the phases of
    :mod:`salience_ros.nodes.stopping`).
    """
    previous = stopping.install('running')
    running = _Running()
    code = 0
    try:
        try:
            code = _run(
                running, make_node, list(sys.argv if argv is None else argv), name, work, prefix
            )
        finally:
            running.close()
    except KeyboardInterrupt:  # a signal in the instant before the clean-up began: it has run now
        running.close()
    finally:
        stopping.restore(previous)
    return code


def _run(running: _Running, make_node, arguments: list[str], name: str, work, prefix: str) -> int:
    problem = ros_argument_problem(arguments)
    if problem:
        print(f'[ERROR] [{name}]: cannot start: {problem}', file=sys.stderr, flush=True)
        return 2
    try:
        _init_rclpy(arguments)
    except Exception as error:  # noqa: BLE001 - malformed --ros-args: one line, no traceback
        print(
            f'[ERROR] [{name}]: cannot start: {" ".join(str(error).split())}',
            file=sys.stderr,
            flush=True,
        )
        return 2
    try:
        if not stopping.received:  # (a signal before rclpy's handler was there shut nothing down)
            # The executor exists before the node logs "ready:": a stop signal from then on finds
            # it whole (built after a shutdown, its guard conditions would fail half-made, and
            # their __del__ print tracebacks).
            running.executor = SingleThreadedExecutor()
            running.node = make_node()
        if stopping.received:
            pass
        elif work is None:
            running.executor.add_node(running.node)
            running.executor.spin()
        else:
            running.thread = _spin_in_background(running.executor, running.node)
            work(running.node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, InvalidParameterValueException, NameValidationException) as error:
        # a bad start-up value, or a node name, namespace or topic rcl refuses
        if (
            rclpy.ok() and not stopping.received
        ):  # else a signal made the call fail: a stop, not a mistake
            rclpy.logging.get_logger(name).error(f'{prefix}{" ".join(str(error).split())}')
            return 2
    except Exception:
        if rclpy.ok() and not stopping.received:
            raise  # a bug: show the traceback
        # else SIGINT/SIGTERM shut the context down under the call
    if running.node is None:
        print(f'[INFO] [{name}]: stopped by a signal while starting', file=sys.stderr, flush=True)
    return 0
