"""What every node of the package shares: QoS profiles, message builders, parameter descriptors and
validation, main()."""
from __future__ import annotations

import sys
from collections.abc import Callable, Sequence

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float32MultiArray, MultiArrayDimension


def reliable(depth: int = 100) -> QoSProfile:
    """Reliable, volatile, keep-last ``depth``: frames and matches between the package's nodes."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE)


#: Frames and matches between the package's nodes.
RELIABLE = reliable()
#: The last value stays for late subscribers (the mask in force).
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def mask_message(weights, *, rows: int, cols: int) -> Float32MultiArray:
    """A region mask as ``Float32MultiArray``: dim ``rows`` (stride rows*cols), ``cols`` (stride cols),
    the weights row-major."""
    message = Float32MultiArray()
    message.layout.dim = [MultiArrayDimension(label="rows", size=rows, stride=rows * cols),
                          MultiArrayDimension(label="cols", size=cols, stride=cols)]
    message.data = [float(w) for w in weights]
    return message

TYPES = {
    bool: Parameter.Type.BOOL, int: Parameter.Type.INTEGER, float: Parameter.Type.DOUBLE,
    str: Parameter.Type.STRING,
}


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
        """Declare ``{name: (default, descriptor)}``; return the values in force."""
        for name, (default, info) in specification.items():
            self._node.declare_parameter(name, default, info)
        self._declaring = False
        return {name: self._node.get_parameter(name).value for name in specification}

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


def run(make_node: Callable[[], Node], argv: Sequence[str] | None = None, *, name: str) -> int:
    """The Jazzy main idiom around ``make_node``; a bad start-up parameter is one error line, exit 2."""
    rclpy.init(args=list(sys.argv if argv is None else argv))
    node = None
    code = 0
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, rclpy.exceptions.InvalidParameterValueException) as error:
        rclpy.logging.get_logger(name).error(f"cannot start: {' '.join(str(error).split())}")
        code = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
