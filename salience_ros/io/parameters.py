"""Read the node parameter files of ``config/`` into core options (no rclpy needed).

The files are ROS 2 parameter files (``node_name: ros__parameters: {...}``);
the same names are the nodes' parameters, so a run outside ROS and a run of the
graph use one source of defaults. :data:`RANGES` and :data:`CHOICES` are the nodes' limits,
written once: the nodes declare them, :func:`check_parameters` holds the commands' values
(parameter files, options) to them before any work starts.
"""
from __future__ import annotations

import difflib
import math
from pathlib import Path

import numpy as np
import yaml

from ..core.preprocess import PreprocessOptions
from ..core.seqslam import SeqSLAMOptions
from .share import config_dir


class SettingsError(ValueError):
    """A parameter file, parameter value or mask file that cannot be used."""


_BIG = 2 ** 31 - 1
#: Inclusive numeric ranges of the nodes' parameters (their descriptors use these).
RANGES: dict[str, dict[str, tuple[float, float]]] = {
    "camera_node": {"input_depth": (1, 10000), "frame_width": (4, 1024), "frame_height": (2, 1024),
                    "patch_side": (0, 256), "max_pixels": (1, _BIG)},
    "seqslam_node": {"reference_frames": (0, _BIG), "exclude_recent": (0, _BIG), "ds": (1, 1000),
                     "vmin": (0.01, 100.0), "vmax": (0.01, 100.0), "contrast_window": (0, 100000),
                     "contrast_std_floor": (0.0, 100.0), "exclusion_radius": (0, 100000),
                     "match_threshold": (0.0, 1e9), "novelty_threshold": (0.0, 100.0), "search_radius": (0, _BIG),
                     "track_threshold": (0.0, 1e9), "mask_rows": (1, 64), "mask_cols": (1, 64),
                     "map_save_period": (0.0, 86400.0)},
    "learner_node": {"pairing_tolerance": (0.0, 60.0), "ground_truth_wait": (0.0, 600.0),
                     "reference_frames": (0, _BIG), "match_tolerance_m": (0.0, 1e6), "mask_rows": (1, 64),
                     "mask_cols": (1, 64), "update_period": (0.0, 86400.0), "min_training_frames": (1, _BIG),
                     "seed": (0, _BIG), "validation_frames": (2, 100000), "replay_capacity": (1, 1000000),
                     "training_rate": (0.0, 100000.0), "guard_margin": (0.0, 0.999),
                     "settle_change": (0.0, 1.0), "max_mask_step": (0.001, 1.0),
                     "niceness": (0, 19)},
    "replay_node": {"rate": (0.001, 1000.0), "start_offset": (0.0, 1e9), "wait_for_subscribers": (0.0, 86400.0),
                    "qos_depth": (1, 100000)},
}
#: Parameters that take one of a few words.
CHOICES: dict[str, dict[str, tuple[str, ...]]] = {
    "camera_node": {"input_type": ("image", "compressed")},
    "seqslam_node": {"mode": ("localise", "map"), "map_load_failure": ("refuse", "empty")},
    "learner_node": {"ground_truth_type": ("pose", "odometry", "navsatfix")},
}
#: Declared by rclpy on every node (the parameter files may set them).
ROS_PARAMETERS = ("use_sim_time",)


def _is_wildcard(section: str) -> bool:
    return "*" in section


def parameter_sections(path) -> dict[str, dict]:
    """``{section name: its ros__parameters}`` of a ROS 2 parameter file (nested mappings flattened
    to ``a.b`` names, as rcl reads them)."""
    try:
        document = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as error:
        reason = getattr(error, "strerror", None) or " ".join(str(error).split())
        raise SettingsError(f"{path}: cannot read parameter file: {reason}") from None
    if not isinstance(document, dict):
        raise SettingsError(f"{path}: expected 'node_name: ros__parameters: ...'")
    sections = {}
    for name, section in document.items():
        if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
            raise SettingsError(f"{path}: section {name!r} has no ros__parameters mapping")
        flat: dict = {}

        def flatten(mapping: dict, prefix: str = "") -> None:
            for key, value in mapping.items():
                if isinstance(value, dict):
                    flatten(value, f"{prefix}{key}.")
                else:
                    flat[f"{prefix}{key}"] = value
        flatten(section["ros__parameters"])
        sections[str(name)] = flat
    return sections


def read_parameters(path, node: str | None = None, *, wildcard: bool = True) -> dict:
    """Parameters of ``node`` (or of every node, merged) in a ROS 2 parameter file; with
    ``wildcard`` also those of its ``/**`` sections (for every node)."""
    merged: dict = {}
    for name, values in parameter_sections(path).items():
        if node is None or name.strip("/") == node or (wildcard and _is_wildcard(name)):
            merged.update(values)
    return merged


def wildcard_names(paths) -> set[str]:
    """Parameter names set only in the wildcard (``/**``) sections of the files ``paths``: such a
    section addresses every node, so a name one node does not have is meant for another. Files
    that cannot be read add nothing (rcl reports them)."""
    wild, named = set(), set()
    for path in paths:
        try:
            sections = parameter_sections(path)
        except SettingsError:
            continue
        for name, values in sections.items():
            (wild if _is_wildcard(name) else named).update(values)
    return wild - named


def _kind(value) -> str:
    if isinstance(value, bool):
        return "a bool (true/false)"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a double (e.g. 2.0)"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list) and value:
        return {"an integer": "an integer array", "a double (e.g. 2.0)": "a double array (e.g. [1.0, 2.0])",
                "a string": "a string array"}.get(_kind(value[0]), "a list")
    return "a list" if isinstance(value, list) else type(value).__name__


def unknown_parameter(node: str, name: str, known) -> str:
    """``NAME is not a parameter of NODE`` with the closest known names."""
    close = difflib.get_close_matches(name, list(known), n=2)
    return f"{name} is not a parameter of {node}" + (f" (did you mean {' or '.join(close)}?)" if close else "")


def check_parameters(node: str, values: dict, *, source: str) -> dict:
    """Hold ``values`` (name -> value for ``node``) to the node's parameters: known names, the type of
    the shipped default (as the node's declaration does: 5 for a double is refused), :data:`RANGES`
    and :data:`CHOICES`. Raises SettingsError ``SOURCE: reason`` naming the parameter; returns ``values``."""
    defaults = default_parameters(node)
    for name, value in values.items():
        if name in ROS_PARAMETERS:
            continue
        if name not in defaults:
            raise SettingsError(f"{source}: {unknown_parameter(node, name, defaults)}")
        expected = _kind(defaults[name])
        empty_list = isinstance(value, list) and not value and isinstance(defaults[name], list)
        if _kind(value) != expected and not empty_list:
            raise SettingsError(f"{source}: {node} parameter {name} must be {expected}, got {value!r}")
        if name in RANGES.get(node, {}):
            low, high = RANGES[node][name]
            if not (math.isfinite(value) and low <= value <= high):
                raise SettingsError(f"{source}: {node} parameter {name} = {value} is outside {low}..{high}")
        if name in CHOICES.get(node, {}) and value not in CHOICES[node][name]:
            raise SettingsError(f"{source}: {node} parameter {name} must be one of "
                                f"{', '.join(CHOICES[node][name])}, got {value!r}")
    return values


def default_parameters(node: str) -> dict:
    """The shipped defaults of ``node`` (``config/<node>.yaml``)."""
    return read_parameters(config_dir() / f"{node}.yaml", node)


def roi_from(values) -> tuple[int, int, int, int] | None:
    """``[x, y, width, height]`` in pixels, or None when width or height is 0 (no crop)."""
    values = [int(v) for v in values]
    if len(values) != 4:
        raise SettingsError(f"roi must be [x, y, width, height], got {values}")
    return None if values[2] == 0 or values[3] == 0 else tuple(values)


def preprocess_options(parameters: dict) -> PreprocessOptions:
    """Camera node parameters -> PreprocessOptions."""
    return PreprocessOptions(width=int(parameters["frame_width"]), height=int(parameters["frame_height"]),
                             patch_side=int(parameters["patch_side"]), roi=roi_from(parameters["roi"]))


def offsets_px(offsets_deg, *, width: int) -> tuple[int, ...]:
    """Horizontal offsets in degrees of a 360-degree panorama -> pixel shifts of a ``width`` frame."""
    shifts = sorted({int(round(float(d) / 360.0 * width)) % width for d in offsets_deg})
    return tuple(shifts) or (0,)


def seqslam_options(parameters: dict, *, width: int) -> SeqSLAMOptions:
    """SeqSLAM node parameters -> SeqSLAMOptions for frames ``width`` pixels wide."""
    return SeqSLAMOptions(
        ds=int(parameters["ds"]), vmin=float(parameters["vmin"]), vmax=float(parameters["vmax"]),
        contrast_window=int(parameters["contrast_window"]),
        contrast_std_floor=float(parameters["contrast_std_floor"]),
        exclusion_radius=int(parameters["exclusion_radius"]),
        offsets=offsets_px(parameters["offsets_deg"], width=width),
        novelty_threshold=float(parameters["novelty_threshold"]) if parameters.get("template_learning") else 0.0,
        search_radius=int(parameters.get("search_radius", 0)),
        track_threshold=float(parameters.get("track_threshold", 0.3)),
    )


def mask_from_file(path, *, rows: int | None = None, cols: int | None = None) -> np.ndarray:
    """Read region weights from ``.npy`` (no pickle) or YAML (a list, or a mapping with ``mask``).

    The weights are a flat list (row-major) or a ``rows`` x ``cols`` table; a table of another
    shape (6 x 3 for the 3 x 6 grid) is refused, never flattened into the grid. Returns the
    flat float64 weights (their count and values are :func:`validate_mask`'s to check).
    """
    path = Path(path)
    if path.suffix.lower() == ".npz":
        raise SettingsError(f"{path}: a mask file is .npy or .yaml, not .npz")
    try:
        if path.suffix.lower() == ".npy":
            weights = np.load(path, allow_pickle=False)
        else:
            document = yaml.safe_load(path.read_text())
            if isinstance(document, dict):
                document = document.get("mask")
            if not isinstance(document, list):
                raise SettingsError(f"{path}: expected a list of region weights or a mapping with 'mask'")
            weights = np.asarray(document, dtype=np.float64)
    except (OSError, yaml.YAMLError) as error:
        reason = getattr(error, "strerror", None) or " ".join(str(error).split())
        raise SettingsError(f"{path}: cannot read mask: {reason}") from None
    except (TypeError, ValueError) as error:
        if isinstance(error, SettingsError):
            raise
        raise SettingsError(f"{path}: mask entries must be numbers in a flat list or a table: "
                            f"{' '.join(str(error).split())}") from None
    if not isinstance(weights, np.ndarray) or weights.dtype.kind not in "biuf":
        raise SettingsError(f"{path}: mask entries must be numbers")
    if weights.ndim > 2:
        raise SettingsError(f"{path}: mask has {weights.ndim} dimensions {weights.shape}; expected a list "
                            "or a rows x cols table")
    if weights.ndim == 2 and rows is not None and cols is not None and weights.shape != (rows, cols):
        raise SettingsError(f"{path}: mask is a {weights.shape[0]} x {weights.shape[1]} table, the region grid is "
                            f"{rows} rows x {cols} cols")
    return weights.astype(np.float64).ravel()
