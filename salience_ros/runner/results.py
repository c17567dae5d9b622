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
A run's result from its recording.

The candidates received counted and scored against the bags' frames and ground truth
(:mod:`.scoring`), the masks seqslam_node had in force, the notes to print.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import graph
from .recorder import Recording
from .scoring import Frames, load_template_stamps, report_lines, RunScore, score_run

if TYPE_CHECKING:
    from .run import RunPlan


@dataclass
class GraphResult:
    """
    What a run produced.

    The counts and figures (:class:`~.scoring.RunScore`), where it recorded, the masks seqslam_node
    had in force (``/salience/mask`` as recorded, in order: the start-up one, then each accepted
    change).
    """

    run: RunScore
    output_bag: Path | None
    tolerance_m: float
    frames: int = 0
    replay_seconds: float = 0.0
    interrupted: str = ''
    notes: list[str] = field(default_factory=list)
    masks: list[list[float]] = field(default_factory=list)

    @property
    def queries(self) -> int:
        return self.run.queries

    @property
    def received(self) -> int:
        return self.run.answered

    @property
    def accepted(self) -> int:
        return self.run.accepted

    @property
    def summary(self):
        return self.run.summary

    @property
    def curve(self):
        return self.run.curve


def graph_result(
    recording: Recording,
    plan: RunPlan,
    *,
    templates: Path,
    tolerance_m: float,
    output_bag: Path,
    written: bool,
    replay_seconds: float,
    interrupted: str,
    notes=(),
) -> GraphResult:
    """Return the run's :class:`GraphResult` from what ``recording`` holds so far."""
    try:
        result = score(
            recording,
            plan,
            templates=templates,
            tolerance_m=tolerance_m,
            interrupted=bool(interrupted),
        )
    except (
        ValueError,
        OSError,
    ) as error:  # the bags cannot be read again: the recording stays, unscored
        result = RunScore(
            queries=plan.queries,
            answered=0,
            accepted=0,
            why_unscored=f"cannot read the bags' frames to count and score the answers: {error}",
        )
    from std_msgs.msg import Float32MultiArray

    stream = recording.stream
    masks = [
        [float(v) for v in m.data] for m in recording.decoded(graph.MASK_TOPIC, Float32MultiArray)
    ]
    return GraphResult(
        result,
        output_bag if written else None,
        tolerance_m,
        frames=plan.frames,
        replay_seconds=replay_seconds,
        interrupted=interrupted,
        masks=masks,
        notes=report_lines(result, reference_frames=plan.reference_frames)
        + list(notes)
        + ([f'recording to {output_bag} failed: {stream.error}'] if stream.error else []),
    )


def _frames(plan: RunPlan) -> Frames:
    from ..io.ground_truth import frame_positions

    read: dict[Path, object] = {}
    for bag in plan.bags:
        if bag.path not in read:
            read[bag.path] = frame_positions(bag.path)
    parts = [read[bag.path] for bag in plan.bags]
    return Frames(
        np.concatenate([p.stamps_ns for p in parts]), np.concatenate([p.positions for p in parts])
    )


def score(
    recording: Recording,
    plan: RunPlan,
    *,
    templates: Path,
    tolerance_m: float,
    interrupted: bool = False,
) -> RunScore:
    """
    Return the run's candidates against its frames and the bags' ground truth.

    See :func:`~.scoring.score_run`.
    """
    from geometry_msgs.msg import PointStamped

    from ..io.positions import stamp_ns

    def stamps(messages):
        return [stamp_ns(m.header) for m in messages]

    candidates = recording.decoded(graph.CANDIDATES_TOPIC, PointStamped)
    accepted = recording.decoded(graph.MATCH_TOPIC, PointStamped)
    return score_run(
        candidate_stamps=stamps(candidates),
        matches=[int(c.point.x) for c in candidates],
        scores=[c.point.y for c in candidates],
        accepted_stamps=stamps(accepted),
        frames=_frames(plan),
        reference_frames=plan.reference_frames,
        template_stamps=load_template_stamps(templates),
        template_learning=bool(plan.seqslam.get('template_learning', False)),
        tolerance_m=tolerance_m,
        interrupted=interrupted,
        map_mode=plan.map_mode,
    )
