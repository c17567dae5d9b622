"""Read the node parameter files of ``config/`` into core options (no rclpy needed).

The files are ROS 2 parameter files (``node_name: ros__parameters: {...}``);
the same names are the nodes' parameters, so a run outside ROS and a run of the
graph use one source of defaults.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ..core.preprocess import PreprocessOptions
from ..core.seqslam import SeqSLAMOptions
from .share import config_dir


class SettingsError(ValueError):
    """A parameter file that cannot be used."""


def read_parameters(path, node: str | None = None) -> dict:
    """Parameters of ``node`` (or of every node, merged) in a ROS 2 parameter file."""
    try:
        document = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as error:
        raise SettingsError(f"{path}: cannot read parameter file: {error}") from error
    if not isinstance(document, dict):
        raise SettingsError(f"{path}: expected 'node_name: ros__parameters: ...'")
    merged: dict = {}
    for name, section in document.items():
        if node is not None and name.strip("/") not in (node, "**"):
            continue
        if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
            raise SettingsError(f"{path}: section {name!r} has no ros__parameters mapping")
        merged.update(section["ros__parameters"])
    return merged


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


def mask_from_file(path) -> np.ndarray:
    """Read region weights from ``.npy`` (no pickle) or YAML (a list, or a mapping with ``mask``)."""
    path = Path(path)
    try:
        if path.suffix == ".npy":
            return np.load(path, allow_pickle=False).astype(np.float64).ravel()
        document = yaml.safe_load(path.read_text())
    except (OSError, ValueError, yaml.YAMLError) as error:
        raise SettingsError(f"{path}: cannot read mask: {error}") from error
    if isinstance(document, dict):
        document = document.get("mask")
    if not isinstance(document, list):
        raise SettingsError(f"{path}: expected a list of region weights or a mapping with 'mask'")
    try:
        return np.asarray(document, dtype=np.float64).ravel()
    except (TypeError, ValueError) as error:
        raise SettingsError(f"{path}: mask entries must be numbers: {error}") from error
