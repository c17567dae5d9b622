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
Every ``salience-ros run`` argument checked before anything starts.

Numbers, bags, parameter files, ``-p`` overrides, the output folder.

Each failure is a :class:`RunArgumentError` whose text names the argument or the file, one line.
Parameter files and ``-p`` values are read and typed as the nodes' rcl reads them and held to the
nodes' parameters by the one checker of :mod:`salience_ros.io.parameters` (names, types, ranges,
choices; a section that addresses no node of the run); what ``run`` sets itself (:data:`RUN_OWNED`)
is refused with what to use instead.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path

from . import graph
from ..io.parameter_files import (
    addresses,
    fully_qualified,
    read_parameter_file,
    Setting,
    setting_from_override,
    SettingsError,
    values_for,
)
from ..io.parameters import (
    check_settings,
    known_parameters,
    shipped_settings,
    unknown_parameter,
    value_problem,
)


class RunArgumentError(ValueError):
    """A ``run`` argument or file that cannot be used (one line naming it)."""


#: seqslam_node parameters ``run`` sets itself, with what to use instead.
RUN_OWNED = {
    'reference_frames': 'run sets it: use --reference-frames N or --reference-bag',
    'map_path': 'run saves the templates to OUT/templates.npz itself (load a map with '
    'seqslam_node directly)',
    'use_sim_time': 'run replays with /clock and sets it to true',
    'frame_topic': "run wires the graph's topics",
}
#: The run output files: a folder holding one of them has a previous recording.
OUTPUTS = ('place_match', 'templates.npz', 'pr_curve.png')


# -- numbers
# -----------------------------------------------------------------------------------------


def check_number(option: str, value, *, minimum: float = 0.0, strict: bool = False) -> None:
    """
    Check that ``value`` is finite and >= ``minimum`` (> with ``strict``).

    Else RunArgumentError naming ``option``.
    """
    if value is None:
        return
    bound = f'> {minimum:g}' if strict else f'>= {minimum:g}'
    if not math.isfinite(value) or value < minimum or (strict and value == minimum):
        raise RunArgumentError(f'{option} must be a finite number {bound}, got {value:g}')


# -- parameters: io.parameters' checker, and what run sets itself
# ------------------------------------


def _owned(setting: Setting) -> str | None:
    """Why ``run`` refuses a seqslam_node ``setting`` it sets itself, or None."""
    if setting.name not in RUN_OWNED or (setting.name == 'use_sim_time' and setting.value is True):
        return None
    return RUN_OWNED[setting.name]


def check_overrides(overrides, node: str = graph.SEQSLAM.name) -> list[Setting]:
    """
    Return the ``-p NAME:=VALUE`` texts held to seqslam_node's parameters.

    ``run`` passes them to seqslam_node.
    """
    settings = []
    for text in overrides:
        where = f'-p {text}'
        try:
            setting = setting_from_override(text)
        except SettingsError as error:
            raise RunArgumentError(
                f'{error}' + (f' (a {node} parameter, e.g. -p ds:=10)' if ':=' not in text else '')
            ) from None
        if not addresses(setting.section, fully_qualified(node)):
            raise RunArgumentError(
                f"{where}: run passes -p to {node} only; set other nodes' parameters with "
                '--params-file'
            )
        known = known_parameters(node)
        if setting.name not in known:
            raise RunArgumentError(f'{where}: {unknown_parameter(node, setting.name, known)}')
        reason = _owned(setting)
        problem = reason or value_problem(node, setting.name, setting.value)
        if problem:
            raise RunArgumentError(f'{where}: {problem}')
        settings.append(setting)
    return settings


def check_run_parameters(params_files, overrides, nodes) -> dict:
    """
    Read and check every ``--params-file`` of a run and the ``-p`` ``overrides``.

    Each file is read with rclpy's parser and held to the run's ``nodes`` (names) by
    :func:`salience_ros.io.parameters.check_settings`, none setting what ``run`` sets itself;
    RunArgumentError naming the file, section and key. Returns seqslam_node's values in force (its
    shipped file, the files, the overrides, folded as rcl folds them).
    """
    seqslam = graph.SEQSLAM.name
    settings = []
    try:
        for path in params_files:
            settings += read_parameter_file(path)
        check_settings(
            settings,
            list(nodes),
            scope='the run',
            elsewhere={
                graph.LEARNER.name: 'runs with --learn',
                graph.REPLAY.name: "takes run's own options (--rate)",
            },
        )
    except SettingsError as error:
        raise RunArgumentError(f'--params-file {error}') from None
    for setting in settings:
        reason = _owned(setting) if addresses(setting.section, fully_qualified(seqslam)) else None
        if reason:
            raise RunArgumentError(
                f'--params-file {setting.source}: section {setting.section!r}: '
                f'{setting.name}: {reason}'
            )
    return values_for(
        shipped_settings(seqslam) + settings + check_overrides(overrides, seqslam), seqslam
    )


# -- bags and the output folder
# --------------------------------------------------------------------


#: Seconds of a stalled consumer that a run's image queues hold (:meth:`BagFrames.queue_depth`).
QUEUE_STALL_S = 10.0
#: Most bytes of images one such queue holds.
QUEUE_BYTES = 256 * 2**20


@dataclass(frozen=True)
class BagFrames:
    """
    One bag to replay.

    Its image frames, the mcap files cut short (by name), its time span (ns), its topics, the size
    of an image message (bytes).
    """

    path: Path
    images: int
    cut_short: list[str]
    start_ns: int
    duration_ns: int
    topics: tuple[str, ...] = ()
    image_bytes: int = 0

    def queue_depth(self, rate: float) -> int:
        """
        Keep-last depth for this bag's images that holds QUEUE_STALL_S of them at ``rate``.

        A consumer stalled that long (a busy machine) loses no frame of a reliable link: the
        writer keeps what is not yet received. At least 100 (the nodes' default), at most the
        bag's images and QUEUE_BYTES of them.
        """
        played_per_s = self.images / max(self.duration_ns / 1e9, 1e-3) * rate
        depth = max(100, math.ceil(QUEUE_STALL_S * played_per_s))
        return max(1, min(depth, self.images, QUEUE_BYTES // max(self.image_bytes, 1)))


def check_bag(
    option: str, path: Path, *, topics: tuple[str, ...] = (graph.IMAGE_TOPIC,)
) -> BagFrames:
    """
    Open ``path`` as the replay will (metadata.yaml or not, cut short or not).

    RunArgumentError naming ``option`` when it cannot be read or lacks one of ``topics``. Returns
    the open reader's facts.
    """
    from ..io.bags import BagError, open_bag

    if not path.exists():
        raise RunArgumentError(f'{option} {path}: no such bag')
    try:
        with open_bag(path, reindex=True, recover=True) as reader:
            missing = [t for t in topics if t not in reader.topics]
            if missing:
                raise RunArgumentError(
                    f'{option} {path}: no {", ".join(missing)} topic (has: '
                    f'{", ".join(reader.topics) or "none"})'
                )
            first_image = next(reader.messages([graph.IMAGE_TOPIC]), None)
            return BagFrames(
                path,
                reader.topics[graph.IMAGE_TOPIC].count,
                [p.name for p, _ in reader.salvaged_files],
                int(reader.start_ns),
                int(reader.duration_ns),
                tuple(reader.topics),
                len(first_image[3]) if first_image else 0,
            )
    except BagError as error:
        raise RunArgumentError(f'{option} {path}: {error}') from None
    except OSError as error:
        raise RunArgumentError(
            f'{option} {path}: cannot read it: {error.strerror or error}'
        ) from None


def check_output_folder(out: Path) -> None:
    """
    Check that ``out`` is a writable folder that holds no previous recording.

    A folder this process can write (or can be created).
    """
    from ..io.files import check_writable, OutputError

    try:
        check_writable(out, what='--out', folder=True)
    except OutputError as error:
        raise RunArgumentError(str(error)) from None
    previous = [name for name in OUTPUTS if (out / name).exists()]
    if previous:
        raise RunArgumentError(
            f'--out {out}: holds a previous recording ({", ".join(previous)}): choose another '
            '--out'
        )


def check_output_file(path: Path, *, what: str, out: Path | None = None) -> None:
    """
    Check that ``path`` is a file this process can write, and none of the run's own outputs.

    It may exist and is replaced; none of the run's own outputs in the output folder ``out``.
    RunArgumentError naming ``what`` otherwise.
    """
    from ..io.files import check_writable, OutputError

    try:
        check_writable(path, what=what)
    except OutputError as error:
        raise RunArgumentError(str(error)) from None
    if out is not None and Path(path).resolve() in {
        (Path(out) / name).resolve() for name in OUTPUTS
    }:
        raise RunArgumentError(
            f"{what} {path}: is one of the run's own outputs: choose another file"
        )
