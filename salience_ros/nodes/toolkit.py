"""What every node of the package shares: QoS profiles, message builders, parameter descriptors,
declaration and validation, throttled warnings keyed by kind, main()."""
from __future__ import annotations

import sys
import threading
import time
from collections import Counter
from collections.abc import Callable, Sequence

import rclpy
from geometry_msgs.msg import PointStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException, ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from std_msgs.msg import Float32MultiArray, MultiArrayDimension


def reliable(depth: int = 100) -> QoSProfile:
    """Reliable, volatile, keep-last ``depth``: frames and matches between the package's nodes."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE)


#: Frames and matches between the package's nodes.
RELIABLE = reliable()
#: The last value stays for late subscribers (the mask in force).
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def sensor_qos(depth: int = 10) -> QoSProfile:
    """Sensor data: best effort, volatile, keep-last ``depth`` (what camera drivers publish with)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=qos_profile_sensor_data.reliability,
                      durability=qos_profile_sensor_data.durability)


def match_message(header, *, template_index: int, score: float, query_index: int) -> PointStamped:
    """A place match as ``PointStamped``: the query frame's ``header``; ``point.x`` the matched template
    index (0-based), ``point.y`` the score (distinctiveness margin, >= 0, higher is better), ``point.z``
    the query frame index (0-based)."""
    message = PointStamped()
    message.header = header
    message.point.x = float(template_index)
    message.point.y = float(score)
    message.point.z = float(query_index)
    return message


def mask_message(weights, *, rows: int, cols: int) -> Float32MultiArray:
    """A region mask as ``Float32MultiArray``: dim ``rows`` (stride rows*cols), ``cols`` (stride cols),
    the weights row-major."""
    message = Float32MultiArray()
    message.layout.dim = [MultiArrayDimension(label="rows", size=rows, stride=rows * cols),
                          MultiArrayDimension(label="cols", size=cols, stride=cols)]
    message.data = [float(w) for w in weights]
    return message


class ThrottledWarnings:
    """Warnings counted per kind and logged at most once per ``interval_s`` per kind (the first always).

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
        return getattr(type(error), "kind", type(error).__name__)

    def warn(self, kind: str, text: Callable[[int], str]) -> bool:
        """Count one ``kind``; log ``text(count of kind)`` unless one was logged within the interval.
        Returns whether it was logged."""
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
    Parameter.Type.BOOL: "a bool (true/false)", Parameter.Type.INTEGER: "an integer",
    Parameter.Type.DOUBLE: "a double (e.g. 2.0)", Parameter.Type.STRING: "a string",
    Parameter.Type.STRING_ARRAY: "a string array (e.g. \"['/a', '/b']\")",
    Parameter.Type.INTEGER_ARRAY: "an integer array (e.g. [0, 0, 10, 10])",
    Parameter.Type.DOUBLE_ARRAY: "a double array (e.g. [1.0, 2.0])",
}


def declare_parameters(node: Node, specification: dict[str, tuple[object, ParameterDescriptor]]) -> dict:
    """Declare ``{name: (default, descriptor)}`` on ``node``; return the values in force.

    A start-up value (params file, ``-p``) of the wrong type or refused (range, on-set callback)
    raises ValueError ``parameter NAME must be KIND: ...`` / ``parameter NAME: reason``, one line.
    """
    for name, (default, info) in specification.items():
        try:
            node.declare_parameter(name, default, info)
        except InvalidParameterTypeException as error:
            kind = Parameter.Type.from_parameter_value(default)
            raise ValueError(f"parameter {name} must be {_TYPE_TEXT.get(kind, kind.name.lower())}: "
                             f"{error}") from None
        except (InvalidParameterValueException, ParameterException) as error:
            raise ValueError(f"parameter {name}: {' '.join(str(error).split())}") from None
    return {name: node.get_parameter(name).value for name in specification}


def descriptor(description: str, *, read_only: bool = False, floating: tuple[float, float] | None = None,
               integer: tuple[int, int] | None = None, constraints: str = "") -> ParameterDescriptor:
    """A ParameterDescriptor with a description, optional numeric range and constraint text."""
    result = ParameterDescriptor(description=description, read_only=read_only,
                                 additional_constraints=constraints)
    if floating is not None:
        result.floating_point_range = [FloatingPointRange(from_value=float(floating[0]),
                                                          to_value=float(floating[1]), step=0.0)]
    if integer is not None:
        result.integer_range = [IntegerRange(from_value=int(integer[0]), to_value=int(integer[1]), step=1)]
    return result


class ValidatedParameters:
    """Declares a node's parameters with validation that also covers the start-up values.

    ``validate(changes: dict[name, value]) -> str | None`` returns the reason to
    reject (the old values stay), ``apply(changes)`` runs after acceptance. The
    on-set callback is registered before ``declare_parameter`` so a bad value in a
    params file or ``-p`` override is refused at start with its reason.
    """

    def __init__(self, node: Node, *, validate: Callable[[dict], str | None], apply: Callable[[dict], None]):
        self._node = node
        self._validate = validate
        self._apply = apply
        self._declaring = True
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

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
                self._node.get_logger().warning(f"rejected {', '.join(changes)}: {reason}")
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _post_set(self, parameters: list[Parameter]) -> None:
        if not self._declaring:
            self._apply({p.name: p.value for p in parameters})


def final_log(node: Node, level: str, text: str) -> None:
    """Log at shutdown: through the node while its context lives, else to stderr (rosout is gone)."""
    if node.context.ok():
        getattr(node.get_logger(), level)(text)
    else:
        print(f"[{level.upper()}] [{node.get_name()}]: {text}", file=sys.stderr, flush=True)


def _spin_in_background(node: Node) -> tuple[SingleThreadedExecutor, threading.Thread]:
    """Serve the node's callbacks (services, parameters) in a thread while the main thread works."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)

    def spin() -> None:
        try:
            executor.spin()
        except (ExternalShutdownException, KeyboardInterrupt):
            pass
        except Exception:  # context torn down while waiting
            if node.context.ok():
                raise

    thread = threading.Thread(target=spin, name=f"{node.get_name()}_executor", daemon=True)
    thread.start()
    return executor, thread


def run(make_node: Callable[[], Node], argv: Sequence[str] | None = None, *, name: str,
        work: Callable[[Node], object] | None = None, prefix: str = "cannot start: ") -> int:
    """The Jazzy main idiom around ``make_node`` (``argv`` like ``sys.argv``, with ``--ros-args``).

    Without ``work`` the node spins until shutdown; with it, ``work(node)`` runs in the main thread
    while a background executor serves the node, and its return ends the process. A ValueError
    (bad start-up parameter, or one ``work`` raises) is one error line, ``prefix`` + its text, exit 2;
    arguments rclpy refuses are one line too. SIGINT/SIGTERM: exit 0.
    """
    try:
        rclpy.init(args=list(sys.argv if argv is None else argv))
    except Exception as error:  # noqa: BLE001 - malformed --ros-args: one line, no traceback
        print(f"[ERROR] [{name}]: cannot start: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    node = executor = thread = None
    code = 0
    try:
        node = make_node()
        if work is None:
            rclpy.spin(node)
        else:
            executor, thread = _spin_in_background(node)
            work(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, InvalidParameterValueException) as error:
        rclpy.logging.get_logger(name).error(f"{prefix}{' '.join(str(error).split())}")
        code = 2
    except Exception:
        if rclpy.ok():
            raise  # a bug: show the traceback
        # else SIGINT/SIGTERM shut the context down under us (e.g. during start-up)
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if thread is not None:
            thread.join(timeout=2.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
