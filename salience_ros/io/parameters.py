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
The nodes' parameters.

Their shipped defaults (``config/``), limits, the one checker of values and parameter files, and
the conversion to core options.

The files are ROS 2 parameter files (``node_name: ros__parameters: {...}``, read by
:mod:`.parameter_files`); the same names are the nodes' parameters, so a run outside ROS and a run
of the graph use one source of defaults. :data:`RANGES` and :data:`CHOICES` are the nodes' limits,
written once: the nodes declare them, :func:`check_parameters` (values) and :func:`check_settings`
(parameter files, for ``run``, ``demo``, the matcher commands and the nodes) hold values to them
before any work starts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import copy
from dataclasses import dataclass
import difflib
import functools
import math
from pathlib import Path

import numpy as np
import yaml

from .parameter_files import (
    addresses,
    fully_qualified,
    read_parameter_file,
    Setting,
    SettingsError,
    values_for,
)
from .share import config_dir
from ..core.preprocess import PreprocessOptions
from ..core.regions import RegionGrid
from ..core.seqslam import SeqSLAMOptions

_BIG = 2**31 - 1
#: Inclusive numeric ranges of the nodes' parameters (their descriptors use these).
RANGES: dict[str, dict[str, tuple[float, float]]] = {
    'camera_node': {
        'input_depth': (1, 10000),
        'frame_width': (4, 1024),
        'frame_height': (2, 1024),
        'patch_side': (0, 256),
        'max_pixels': (1, _BIG),
        'input_timeout': (0.0, 86400.0),
    },
    'seqslam_node': {
        'reference_frames': (0, _BIG),
        'exclude_recent': (0, _BIG),
        'ds': (1, 1000),
        'vmin': (0.01, 100.0),
        'vmax': (0.01, 100.0),
        'contrast_window': (0, 100000),
        'contrast_std_floor': (0.0, 100.0),
        'exclusion_radius': (0, 100000),
        'match_threshold': (0.0, 1e9),
        'novelty_threshold': (0.0, 100.0),
        'search_radius': (0, _BIG),
        'track_threshold': (0.0, 1e9),
        'mask_rows': (1, 64),
        'mask_cols': (1, 64),
        'map_save_period': (0.0, 86400.0),
        'pose_tolerance': (0.0, 60.0),
        'pose_sigma_floor': (0.001, 1e6),
        'input_timeout': (0.0, 86400.0),
    },
    'learner_node': {
        'pairing_tolerance': (0.0, 60.0),
        'confident_neighbours': (1, 100),
        'min_loop_frames': (0, _BIG),
        'loop_closure_tolerance': (0.0, 1e6),
        'ground_truth_wait': (0.0, 600.0),
        'reference_frames': (0, _BIG),
        'match_tolerance_m': (0.0, 1e6),
        'mask_rows': (1, 64),
        'mask_cols': (1, 64),
        'update_period': (0.0, 86400.0),
        'min_training_frames': (1, _BIG),
        'seed': (0, _BIG),
        'validation_frames': (2, 100000),
        'replay_capacity': (1, 1000000),
        'training_rate': (0.0, 100000.0),
        'guard_margin': (0.0, 0.999),
        'placement_controls': (0, 64),
        'settle_change': (0.0, 1.0),
        'max_mask_step': (0.001, 1.0),
        'niceness': (0, 19),
        'input_timeout': (0.0, 86400.0),
    },
    'replay_node': {
        'rate': (0.001, 1000.0),
        'start_offset': (0.0, 1e9),
        'wait_for_subscribers': (0.0, 86400.0),
        'qos_depth': (1, 100000),
    },
}
#: Parameters that take one of a few words.
CHOICES: dict[str, dict[str, tuple[str, ...]]] = {
    'camera_node': {'input_type': ('image', 'compressed')},
    'seqslam_node': {
        'mode': ('localise', 'map'),
        'map_load_failure': ('refuse', 'empty'),
        'pose_type': ('pose', 'odometry', 'navsatfix'),
    },
    'learner_node': {
        'ground_truth_type': ('pose', 'odometry', 'navsatfix'),
        'supervision': ('ground_truth', 'loop_closure'),
        'salience_source': ('ucs', 'adjacency'),
    },
}
#: ``--supervision`` of the commands that learn: the learner node's ``supervision``, dashed.
SUPERVISIONS = tuple(choice.replace('_', '-') for choice in CHOICES['learner_node']['supervision'])
#: Declared by rclpy on every node (the parameter files may set them), with a value of their type.
ROS_PARAMETERS = {'use_sim_time': False, 'start_type_description_service': True}


def _kind(value) -> str:
    """
    Return how a value of this type is written.

    The type of a parameter is that of its shipped default.
    """
    if isinstance(value, bool):
        return 'a bool (true/false)'
    if isinstance(value, int):
        return 'an integer'
    if isinstance(value, float):
        return 'a double (e.g. 2.0)'
    if isinstance(value, str):
        return 'a string'
    if isinstance(value, list) and value:
        return {
            'an integer': 'an integer array',
            'a double (e.g. 2.0)': 'a double array (e.g. [1.0, 2.0])',
            'a string': 'a string array',
            'a bool (true/false)': 'a bool array',
        }.get(_kind(value[0]), 'a list')
    return 'a list' if isinstance(value, list) else type(value).__name__


@functools.lru_cache(maxsize=None)
def _shipped(node: str) -> tuple[Setting, ...]:
    return tuple(read_parameter_file(config_dir() / f'{node}.yaml'))


def shipped_settings(node: str) -> list[Setting]:
    """Return the settings of ``node``'s shipped parameter file (``config/<node>.yaml``)."""
    return list(_shipped(node))


def default_parameters(node: str) -> dict:
    """
    Return the shipped defaults of ``node``.

    ``config/<node>.yaml``, read as the node's rcl reads it.
    """
    return copy.deepcopy(values_for(_shipped(node), node))


def known_parameters(node: str) -> dict:
    """
    Return ``node``'s parameters and a value of each one's type.

    The shipped defaults and rclpy's own.
    """
    return default_parameters(node) | ROS_PARAMETERS


def unknown_parameter(node: str, name: str, known) -> str:
    """``NAME is not a parameter of NODE`` with the closest known names."""
    close = difflib.get_close_matches(name, list(known), n=2)
    return f'{name} is not a parameter of {node}' + (
        f' (did you mean {" or ".join(close)}?)' if close else ''
    )


def check_supervision(supervision: str) -> None:
    """Raise ValueError unless ``supervision`` is one of :data:`SUPERVISIONS`."""
    if supervision not in SUPERVISIONS:
        raise ValueError(
            f'--supervision must be one of {", ".join(SUPERVISIONS)}, got {supervision!r}'
        )


def value_problem(node: str, name: str, value) -> str | None:
    """
    Why ``node`` refuses ``value`` for its parameter ``name`` at start, or None.

    The type of the shipped default (as the node's declaration does: 5 for a double is refused),
    :data:`RANGES`, :data:`CHOICES`.
    """
    expected = _kind(known_parameters(node)[name])
    if _kind(value) != expected:
        return f'{node} parameter {name} must be {expected}, got {value!r} ({_kind(value)})'
    if name in RANGES.get(node, {}):
        low, high = RANGES[node][name]
        if not (math.isfinite(value) and low <= value <= high):
            return f'{node} parameter {name} = {value} is outside {low}..{high}'
    if name in CHOICES.get(node, {}) and value not in CHOICES[node][name]:
        return (
            f'{node} parameter {name} must be one of {", ".join(CHOICES[node][name])}, got '
            f'{value!r}'
        )
    return None


def check_parameters(node: str, values: dict, *, source: str) -> dict:
    """
    Hold ``values`` (name -> value for ``node``) to the node's parameters.

    :func:`value_problem`, known names. Raises SettingsError ``SOURCE: reason`` naming the
    parameter; returns ``values``.
    """
    known = known_parameters(node)
    for name, value in values.items():
        if name not in known:
            raise SettingsError(f'{source}: {unknown_parameter(node, name, known)}')
        problem = value_problem(node, name, value)
        if problem:
            raise SettingsError(f'{source}: {problem}')
    return values


def check_settings(
    settings: Sequence[Setting],
    nodes: Sequence[str],
    *,
    scope: str,
    elsewhere: Mapping[str, str] | None = None,
) -> None:
    """
    Hold parameter-file ``settings`` to the nodes ``nodes`` of ``scope`` ("the run").

    ``nodes``: names, no namespace. Every section addresses one of them, every name is a parameter
    of a node its section addresses, and each value is one those nodes accept. SettingsError
    ``FILE: section 'KEY': reason`` otherwise. ``elsewhere``: nodes outside ``scope`` -> when they
    run, said when a section addresses only them.
    """
    for setting in settings:
        where = f'{setting.source}: section {setting.section!r}'
        addressed = [node for node in nodes if addresses(setting.section, fully_qualified(node))]
        if not addressed:
            hint = next(
                (
                    f': {node} {when}'
                    for node, when in (elsewhere or {}).items()
                    if addresses(setting.section, fully_qualified(node))
                ),
                '',
            )
            raise SettingsError(f'{where} names no node of {scope} ({", ".join(nodes)}){hint}')
        having = [node for node in addressed if setting.name in known_parameters(node)]
        if not having and len(addressed) == 1:
            node = addressed[0]
            raise SettingsError(
                f'{where}: {unknown_parameter(node, setting.name, known_parameters(node))}'
            )
        if not having:
            raise SettingsError(
                f'{where}: {setting.name} is not a parameter of any node of {scope}'
                + (
                    ''
                    if len(addressed) == len(nodes)
                    else f' it addresses ({", ".join(addressed)})'
                )
            )
        for node in having:
            problem = value_problem(node, setting.name, setting.value)
            if problem:
                raise SettingsError(f'{where}: {problem}')


def parameters_from_files(
    paths, *, wanted: Sequence[str], nodes: Sequence[str], scope: str
) -> list[dict]:
    """
    Return the values of each node of ``wanted`` as it would start.

    Its shipped file, then the parameter files ``paths`` (rcl's order), each file addressing one of
    ``wanted`` and held to ``nodes`` (the nodes of ``scope``) by :func:`check_settings`.
    SettingsError ``FILE: reason`` otherwise.
    """
    settings = []
    for path in paths:
        found = read_parameter_file(path)
        sections = list(dict.fromkeys(s.section for s in found))
        if not any(addresses(key, fully_qualified(node)) for key in sections for node in wanted):
            raise SettingsError(
                f'{path}: no section for {" or ".join(wanted)} (has: '
                f'{", ".join(sections) or "none"})'
            )
        settings += found
    check_settings(settings, nodes, scope=scope)
    return [values_for(shipped_settings(node) + settings, node) for node in wanted]


def roi_from(values) -> tuple[int, int, int, int] | None:
    """``[x, y, width, height]`` in pixels, or None when width or height is 0 (no crop)."""
    values = [int(v) for v in values]
    if len(values) != 4:
        raise SettingsError(f'roi must be [x, y, width, height], got {values}')
    return None if values[2] == 0 or values[3] == 0 else tuple(values)


def preprocess_options(parameters: dict) -> PreprocessOptions:
    """Camera node parameters -> PreprocessOptions."""
    return PreprocessOptions(
        width=int(parameters['frame_width']),
        height=int(parameters['frame_height']),
        patch_side=int(parameters['patch_side']),
        roi=roi_from(parameters['roi']),
    )


def offsets_px(offsets_deg, *, width: int) -> tuple[int, ...]:
    """
    Turn horizontal offsets in degrees of a 360-degree panorama into pixel shifts.

    Shifts of a ``width`` frame.
    """
    shifts = sorted({int(round(float(d) / 360.0 * width)) % width for d in offsets_deg})
    return tuple(shifts) or (0,)


def seqslam_options(parameters: dict, *, width: int) -> SeqSLAMOptions:
    """Return the SeqSLAMOptions of SeqSLAM node parameters for frames ``width`` pixels wide."""
    return SeqSLAMOptions(
        ds=int(parameters['ds']),
        vmin=float(parameters['vmin']),
        vmax=float(parameters['vmax']),
        contrast_window=int(parameters['contrast_window']),
        contrast_std_floor=float(parameters['contrast_std_floor']),
        exclusion_radius=int(parameters['exclusion_radius']),
        offsets=offsets_px(parameters['offsets_deg'], width=width),
        novelty_threshold=float(parameters['novelty_threshold'])
        if parameters.get('template_learning')
        else 0.0,
        search_radius=int(parameters.get('search_radius', 0)),
        track_threshold=float(parameters.get('track_threshold', 0.3)),
    )


@dataclass(frozen=True)
class ShippedMatcher:
    """
    The shipped camera_node and seqslam_node defaults, as the offline commands match.

    ``preprocess``: camera_node's options; ``grid``: seqslam_node's region grid on that frame;
    ``options``: its matcher options; ``seqslam``: its parameters (``match_threshold``, ...).
    """

    preprocess: PreprocessOptions
    grid: RegionGrid
    options: SeqSLAMOptions
    seqslam: dict


def shipped_matcher() -> ShippedMatcher:
    """Return the :class:`ShippedMatcher` of config/camera_node.yaml and seqslam_node.yaml."""
    seqslam = default_parameters('seqslam_node')
    pre = preprocess_options(default_parameters('camera_node'))
    grid = RegionGrid(
        pre.height, pre.width, rows=int(seqslam['mask_rows']), cols=int(seqslam['mask_cols'])
    )
    return ShippedMatcher(pre, grid, seqslam_options(seqslam, width=pre.width), seqslam)


def mask_from_file(path, *, rows: int | None = None, cols: int | None = None) -> np.ndarray:
    """
    Read region weights from ``.npy`` (no pickle) or YAML (a list, or a mapping with ``mask``).

    The weights are a flat list (row-major) or a ``rows`` x ``cols`` table; a table of another
    shape (6 x 3 for the 3 x 6 grid) is refused, never flattened into the grid. Returns the
    flat float64 weights (their count and values are :func:`validate_mask`'s to check).
    """
    path = Path(path)
    if path.suffix.lower() == '.npz':
        raise SettingsError(f'{path}: a mask file is .npy or .yaml, not .npz')
    try:
        if path.suffix.lower() == '.npy':
            weights = np.load(path, allow_pickle=False)
        else:
            document = yaml.safe_load(path.read_text())
            if isinstance(document, dict):
                document = document.get('mask')
            if not isinstance(document, list):
                raise SettingsError(
                    f"{path}: expected a list of region weights or a mapping with 'mask'"
                )
            weights = np.asarray(document, dtype=np.float64)
    except (OSError, yaml.YAMLError) as error:
        reason = getattr(error, 'strerror', None) or ' '.join(str(error).split())
        raise SettingsError(f'{path}: cannot read mask: {reason}') from None
    except (TypeError, ValueError) as error:
        if isinstance(error, SettingsError):
            raise
        raise SettingsError(
            f'{path}: mask entries must be numbers in a flat list or a table: '
            f'{" ".join(str(error).split())}'
        ) from None
    if not isinstance(weights, np.ndarray) or weights.dtype.kind not in 'biuf':
        raise SettingsError(f'{path}: mask entries must be numbers')
    if weights.ndim > 2:
        raise SettingsError(
            f'{path}: mask has {weights.ndim} dimensions {weights.shape}; expected a list '
            'or a rows x cols table'
        )
    if (
        weights.ndim == 2
        and rows is not None
        and cols is not None
        and weights.shape != (rows, cols)
    ):
        raise SettingsError(
            f'{path}: mask is a {weights.shape[0]} x {weights.shape[1]} table, the region grid is '
            f'{rows} rows x {cols} cols'
        )
    return weights.astype(np.float64).ravel()
