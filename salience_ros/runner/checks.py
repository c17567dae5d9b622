"""Every ``salience-ros run`` argument checked before anything starts: numbers, bags, parameter files,
``-p`` overrides (against the nodes' own parameter specifications), the output folder.

Each failure is a :class:`RunArgumentError` whose text names the argument or the file, one line.
:func:`check_overrides` and :func:`check_parameter_file` read the nodes' ``_specification()`` (the
defaults and descriptors the nodes declare) and type ``-p`` values as rcl does (``true``/``yes``
bools, C integers such as ``0x10``, doubles such as ``1e3``, quoted text stays a string, ``[...]``
arrays of one type); a value rclpy would refuse at start (wrong type, outside the descriptor's
range, an unknown name) is refused here, before a node starts.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from . import graph


class RunArgumentError(ValueError):
    """A ``run`` argument or file that cannot be used (one line naming it)."""


#: Parameters every rclpy node declares itself (name -> type name).
_BUILTIN = {"use_sim_time": "bool", "start_type_description_service": "bool"}
#: seqslam_node parameters ``run`` sets itself, with what to use instead.
RUN_OWNED = {
    "reference_frames": "run sets it: use --reference-frames N or --reference-bag",
    "map_path": "run saves the templates to OUT/templates.npz itself (load a map with seqslam_node directly)",
    "use_sim_time": "run replays with /clock and sets it to true",
    "frame_topic": "run wires the graph's topics",
    "mode": "run matches a query pass against a reference pass (localise); for map mode start seqslam_node "
            "yourself",
}
#: The run output files: a folder holding one of them has a previous recording.
OUTPUTS = ("place_match", "templates.npz", "pr_curve.png")


# -- numbers -----------------------------------------------------------------------------------------

def check_number(option: str, value, *, minimum: float = 0.0, strict: bool = False) -> None:
    """``value`` finite and >= ``minimum`` (> with ``strict``), else RunArgumentError naming ``option``."""
    if value is None:
        return
    bound = f"> {minimum:g}" if strict else f">= {minimum:g}"
    if not math.isfinite(value) or value < minimum or (strict and value == minimum):
        raise RunArgumentError(f"{option} must be a finite number {bound}, got {value:g}")


# -- parameter values, typed as rcl types them -----------------------------------------------------

_TRUE = {"y", "Y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"}
_FALSE = {"n", "N", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"}
_INTEGER = re.compile(r"[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)")
_TYPE_TEXT = {"bool": "a bool (true/false)", "integer": "an integer", "double": "a double (e.g. 2.0)",
              "string": "a string", "bool_array": "a bool array", "integer_array": "an integer array (e.g. [0, 10])",
              "double_array": "a double array (e.g. [1.0, 2.0])", "string_array": "a string array (e.g. ['/a'])"}


def _c_integer(text: str) -> int:
    sign = -1 if text.startswith("-") else 1
    digits = text.lstrip("+-")
    base = 16 if digits[:2].lower() == "0x" else 8 if digits.startswith("0") and len(digits) > 1 else 10
    return sign * int(digits, base)


def _scalar(text: str, quoted: bool) -> tuple[str, object]:
    if quoted:
        return "string", text
    if text in _TRUE or text in _FALSE:
        return "bool", text in _TRUE
    if _INTEGER.fullmatch(text):
        return "integer", _c_integer(text)
    try:
        return "double", float(text)
    except ValueError:
        return "string", text


def _typed_node(node) -> tuple[str, object]:
    """A composed YAML node as rcl types it: (type name, value); arrays must hold one type."""
    if isinstance(node, yaml.SequenceNode):
        items = [_scalar(item.value, item.style is not None) if isinstance(item, yaml.ScalarNode) else ("?", None)
                 for item in node.value]
        kinds = {kind for kind, _ in items}
        if len(kinds) > 1 or "?" in kinds:
            return "mixed_array", [value for _, value in items]
        return f"{kinds.pop() if kinds else 'empty'}_array", [value for _, value in items]
    if isinstance(node, yaml.ScalarNode):
        return _scalar(node.value, node.style is not None)
    return "mapping", None


def _typed_text(text: str) -> tuple[str, object]:
    """A ``-p`` value as rcl reads it: (type name, value)."""
    try:
        node = yaml.compose(text) if text.strip() else None
    except yaml.YAMLError:
        return "string", text
    return ("string", text) if node is None else _typed_node(node)


def _type_of_default(default) -> str:
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, list):
        return f"{_type_of_default(default[0]) if default else 'string'}_array"
    return {int: "integer", float: "double", str: "string"}.get(type(default), type(default).__name__)


@dataclass(frozen=True)
class NodeParameters:
    """One node's parameters: name -> (default, descriptor), from its ``_specification()``."""

    name: str
    specification: dict

    @classmethod
    def of(cls, spec: graph.GraphNode) -> "NodeParameters":
        import importlib
        return cls(spec.name, importlib.import_module(spec.module)._specification())

    def default_values(self) -> dict:
        """The parameter files' defaults the node declares: {name: value}."""
        return {name: default for name, (default, _) in self.specification.items()}

    def knows(self, name: str) -> bool:
        return name in self.specification or name in _BUILTIN or name.startswith("qos_overrides.")

    def check(self, name: str, kind: str, value, where: str) -> None:
        """RunArgumentError (``where``: the argument or file) unless ``value`` of rcl type ``kind`` is
        accepted for ``name`` at start."""
        if name in _BUILTIN:
            expected = _BUILTIN[name]
            descriptor = None
        elif name in self.specification:
            default, descriptor = self.specification[name]
            expected = _type_of_default(default)
        else:
            return  # qos_overrides.*: rclpy's own
        if kind != expected and not (expected.endswith("_array") and kind == "empty_array"):
            raise RunArgumentError(f"{where}: {self.name} parameter {name} must be {_TYPE_TEXT.get(expected, expected)}"
                                   f", got {value!r} ({kind.replace('_', ' ')})")
        if descriptor is None:
            return
        for ranges in (descriptor.integer_range, descriptor.floating_point_range):
            for limits in ranges:
                if not limits.from_value <= value <= limits.to_value:
                    raise RunArgumentError(f"{where}: {self.name} parameter {name} must be in "
                                           f"{limits.from_value:g}..{limits.to_value:g}, got {value!r}")


def check_overrides(overrides, seqslam: NodeParameters) -> dict:
    """The ``-p NAME:=VALUE`` texts checked against seqslam_node's specification; returns {name: value}."""
    values = {}
    for text in overrides:
        name, separator, value = text.partition(":=")
        name = name.strip()
        where = f"-p {text}"
        if not separator or not name:
            raise RunArgumentError(f"{where}: expected NAME:=VALUE (a seqslam_node parameter, e.g. -p ds:=10)")
        if name in RUN_OWNED:
            raise RunArgumentError(f"{where}: {RUN_OWNED[name]}")
        if not seqslam.knows(name):
            raise RunArgumentError(f"{where}: seqslam_node has no parameter {name!r} (it has: "
                                   f"{', '.join(sorted(seqslam.specification))})")
        kind, typed = _typed_text(value)
        seqslam.check(name, kind, typed, where)
        values[name] = typed
    return values


def _mapping(node) -> dict:
    """A composed YAML mapping as {key text: value node}."""
    return {key.value: value for key, value in node.value} if isinstance(node, yaml.MappingNode) else {}


def _flatten(prefix: str, node) -> dict:
    """The parameters of a ``ros__parameters`` mapping, nested names joined with dots: {name: value node}."""
    flat = {}
    for key, value in _mapping(node).items():
        if isinstance(value, yaml.MappingNode):
            flat.update(_flatten(f"{prefix}{key}.", value))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def check_parameter_file(path: Path, nodes: list[NodeParameters]) -> dict:
    """A ``--params-file`` that exists, parses as a ROS 2 parameter file (rclpy's parser) and sets only
    parameters of the run's ``nodes``, with values they accept (typed as rcl types them). Returns
    {node name: {name: value}} (a ``/**`` section counts for every node)."""
    from rclpy.parameter import parameter_dict_from_yaml_file

    where = f"--params-file {path}"
    if not path.is_file():
        raise RunArgumentError(f"{where}: {'is not a file' if path.exists() else 'no such file'}")
    try:
        document = yaml.compose(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
        raise RunArgumentError(f"{where}: cannot read it as YAML: {' '.join(str(error).split())}") from None
    if document is None:
        return {}
    if not isinstance(document, yaml.MappingNode):
        raise RunArgumentError(f"{where}: expected 'node_name: ros__parameters: {{...}}' sections")
    by_name = {node.name: node for node in nodes}
    found: dict[str, dict] = {}
    for key, section in _mapping(document).items():
        try:  # rclpy's parser on this section: refuses what the nodes' rcl would refuse in its layout
            parameter_dict_from_yaml_file(str(path), target_nodes=[key])
        except Exception as error:  # noqa: BLE001 - RuntimeError, TypeError, yaml errors, ...
            raise RunArgumentError(f"{where}: section {key!r}: {' '.join(str(error).split())}") from None
        name = str(key).strip("/")
        values = _flatten("", _mapping(section).get("ros__parameters"))
        if name == "**":
            targets = nodes
            for parameter in values:
                if not any(node.knows(parameter) for node in nodes):
                    raise RunArgumentError(f"{where}: section {key!r}: no node of the run has a parameter "
                                           f"{parameter!r}")
        elif name in by_name:
            targets = [by_name[name]]
            unknown = sorted(p for p in values if not by_name[name].knows(p))
            if unknown:
                raise RunArgumentError(f"{where}: {name} has no parameter {unknown[0]!r}")
        else:
            raise RunArgumentError(f"{where}: section {key!r} names no node of the run ({', '.join(by_name)})")
        for node in targets:
            for parameter, value in values.items():
                if node.knows(parameter):
                    kind, typed = _typed_node(value)
                    if node.name == graph.SEQSLAM.name and parameter in RUN_OWNED and not (
                            parameter == "use_sim_time" and typed is True):
                        raise RunArgumentError(f"{where}: {parameter}: {RUN_OWNED[parameter]}")
                    node.check(parameter, kind, typed, where)
                    found.setdefault(node.name, {})[parameter] = typed
    return found


# -- bags and the output folder --------------------------------------------------------------------

def check_bag(option: str, path: Path, *, topics: tuple[str, ...] = (graph.IMAGE_TOPIC,)):
    """Open ``path`` as the replay will (metadata.yaml or not, cut short or not); RunArgumentError
    naming ``option`` when it cannot be read or lacks one of ``topics``. Returns the open reader's
    facts: (image count, cut-short file names, start ns, duration ns)."""
    from ..io.bags import BagError, open_bag

    if not path.exists():
        raise RunArgumentError(f"{option} {path}: no such bag")
    try:
        with open_bag(path, reindex=True, recover=True) as reader:
            missing = [t for t in topics if t not in reader.topics]
            if missing:
                raise RunArgumentError(f"{option} {path}: no {', '.join(missing)} topic (has: "
                                       f"{', '.join(reader.topics) or 'none'})")
            return (reader.topics[graph.IMAGE_TOPIC].count, [p.name for p, _ in reader.salvaged_files],
                    int(reader.start_ns), int(reader.duration_ns))
    except BagError as error:
        raise RunArgumentError(f"{option} {path}: {error}") from None
    except OSError as error:
        raise RunArgumentError(f"{option} {path}: cannot read it: {error.strerror or error}") from None


def check_output_folder(out: Path) -> None:
    """``out`` is a folder this process can write (or can be created) and holds no previous recording."""
    from ..io.files import OutputError, check_writable

    try:
        check_writable(out, what="--out", folder=True)
    except OutputError as error:
        raise RunArgumentError(str(error)) from None
    previous = [name for name in OUTPUTS if (out / name).exists()]
    if previous:
        raise RunArgumentError(f"--out {out}: holds a previous recording ({', '.join(previous)}): choose another --out")


def check_output_file(path: Path, *, what: str, out: Path | None = None) -> None:
    """``path`` a file this process can write (it may exist and is replaced), and none of the run's own
    outputs in the output folder ``out``; RunArgumentError naming ``what`` otherwise."""
    from ..io.files import OutputError, check_writable

    try:
        check_writable(path, what=what)
    except OutputError as error:
        raise RunArgumentError(str(error)) from None
    if out is not None and Path(path).resolve() in {(Path(out) / name).resolve() for name in OUTPUTS}:
        raise RunArgumentError(f"{what} {path}: is one of the run's own outputs: choose another file")
