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
One guard evaluation of the learner node, cut into steps short enough for a node's executor.

:class:`GuardJob` scores the mask in force and its blends towards the learned weights on the
validation window (:func:`salience_ros.core.guard.choose_mask`'s parts, one mask a step);
:class:`GuardResult` is a finished one, as the node logs and reports it.
"""

from __future__ import annotations

from dataclasses import dataclass
import time

import numpy as np

from ..core.evaluation import Summary
from ..core.guard import (
    blend,
    BLEND_STEPS,
    candidate_masks,
    decide,
    figures_text,
    GuardDecision,
    objective,
    validation_matches,
    validation_summary,
    ValidationSet,
)
from ..core.loop_closure import CLEAR_GAIN, closure_score, ClosureScore
from ..core.placement import check_placement, placement_controls
from ..core.regions import RegionGrid, validate_mask

__all__ = ['GuardJob', 'GuardResult']


class GuardJob:
    """
    One guard evaluation, done a part at a time so no slice of it blocks a node for long.

    :meth:`step` first builds the :class:`ValidationSet` of the window (``differences``: one
    (templates, regions) array a frame, ``positions`` (frames, 2), the templates' positions;
    correct within ``tolerance_m``), then scores one mask a call: the mask in force (``base``)
    and the blends of :func:`candidate_masks` (``BLEND_STEPS``), in its order; the last call runs
    :func:`decide` on those scores and sets :attr:`decision`. ``work_seconds``: the CPU time of
    the steps (the thread's, so a busy machine's preemptions do not count). ``max_step``: the
    largest mean change per region a push may make (:func:`decide`; None = no limit).

    ``closures`` (loop-closure supervision: ``threshold``, ``neighbours``, ``speeds``,
    ``min_loop`` of :func:`closure_score`): a mask is scored by its confident loop closures on the
    window (the positions along x are template indices, NaN none) instead of recall and AUC;
    ``frame_templates``: in map mode, each window frame's own template index.

    ``controls`` > 0: a push is checked against that many placement controls (the learned weights
    on other regions, blended as the winner, :func:`~salience_ros.core.placement.check_placement`),
    one scored a call, drawn with ``control_seed``.
    """

    def __init__(
        self,
        weights,
        *,
        base,
        differences,
        positions,
        template_positions,
        tolerance_m: float,
        grid: RegionGrid,
        options,
        margin: float,
        max_step: float | None = None,
        backend=None,
        closures: dict | None = None,
        frame_templates=None,
        controls: int = 0,
        control_seed: int = 0,
    ) -> None:
        self.weights = validate_mask(weights, regions=grid.size)
        self._controls = placement_controls(
            self.weights, controls, rng=np.random.default_rng(control_seed)
        )
        self._control_masks: list[np.ndarray] = []
        self._control_summaries: list[Summary] = []
        self._pending: GuardDecision | None = None
        self.base, self._candidates = candidate_masks(
            self.weights, base=base, steps=BLEND_STEPS, max_step=max_step
        )
        self.frames = len(differences)
        self.margin = margin
        self.max_step = max_step
        self.decision: GuardDecision | None = None
        self.work_seconds = 0.0
        self._inputs = (
            differences,
            np.asarray(positions, dtype=np.float64),
            np.asarray(template_positions),
            float(tolerance_m),
        )
        self._score = lambda validation, mask: validation_summary(
            validation, mask, grid=grid, options=options, backend=backend
        )
        if closures is not None:
            labels, places = self._inputs[1][:, 0], self._inputs[2][:, 0]
            own = None if frame_templates is None else [np.asarray(frame_templates)]

            def score(validation, mask):
                answers = validation_matches(
                    [validation], mask, grid=grid, options=options, backend=backend
                )
                return closure_score(
                    answers,
                    [labels],
                    template_places=places,
                    tolerance=tolerance_m,
                    query_templates=own,
                    **closures,
                )

            self._score = score
        self._validation: ValidationSet | None = None
        self._masks = [self.base] + [mask for _, mask in self._candidates]
        self._summaries: list[Summary] = []

    def step(self) -> bool:
        """Do the next part; True once :attr:`decision` is set."""
        began = time.thread_time()
        try:
            if self._validation is None:
                differences, positions, templates, tolerance = self._inputs
                distance = np.linalg.norm(positions[:, None, :] - templates[None, :, :], axis=2)
                self._validation = ValidationSet(np.stack(differences), distance <= tolerance)
                self._inputs = None
            elif len(self._summaries) < len(self._masks):
                self._summaries.append(
                    self._score(self._validation, self._masks[len(self._summaries)])
                )
            elif self._pending is None:
                tried = [
                    (alpha, summary)
                    for (alpha, _), summary in zip(self._candidates, self._summaries[1:])
                ]
                self._pending = decide(
                    self.weights,
                    self.base,
                    self._summaries[0],
                    tried,
                    margin=self.margin,
                    max_step=self.max_step,
                )
                if self._pending.changed:
                    self._control_masks = [
                        blend(control, self._pending.winner, base=self.base)
                        for control in self._controls
                    ]
            elif len(self._control_summaries) < len(self._control_masks):
                self._control_summaries.append(
                    self._score(
                        self._validation, self._control_masks[len(self._control_summaries)]
                    )
                )
            if (
                self._pending is not None
                and self.decision is None
                and len(self._control_summaries) == len(self._control_masks)
            ):
                self.decision = check_placement(
                    self._pending, self._control_summaries, base_mask=self.base,
                    margin=self.margin,
                )
                self._validation = None
        finally:
            self.work_seconds += time.thread_time() - began
        return self.decision is not None


@dataclass(frozen=True)
class GuardResult:
    """A finished evaluation: its decision, window size, CPU and wall seconds."""

    decision: GuardDecision
    frames: int
    work_seconds: float
    elapsed_seconds: float

    @property
    def best(self) -> tuple[float, Summary]:
        """
        Return (alpha, figures) of the blend that scored best on the guard's objective.

        Qualifying or not.
        """
        return max(self.decision.tried, key=lambda tried: (objective(tried[1]), -tried[0]))

    def figures(self) -> dict[str, str]:
        """
        Return the evaluation's key/values for ``/diagnostics``.

        The mask in force's validation figures, the candidate's (the pushed blend, else the best
        one tried), the blend factors.
        """
        decision = self.decision
        alpha, chosen = (decision.alpha, decision.chosen) if decision.changed else self.best
        if isinstance(chosen, ClosureScore):
            validation = {
                'in_force_confident_closures': str(decision.baseline.confident),
                'candidate_confident_closures': str(chosen.confident),
                'candidate_contradicting': str(chosen.contradicted),
                'candidate_isolated': str(chosen.isolated),
            }
        else:
            validation = {
                'in_force_recall_at_100p': f'{decision.baseline.recall_at_100p:.4f}',
                'in_force_auc': f'{decision.baseline.auc:.4f}',
                'candidate_recall_at_100p': f'{chosen.recall_at_100p:.4f}',
                'candidate_auc': f'{chosen.auc:.4f}',
            }
        return {
            **validation,
            'candidate_alpha': f'{alpha:.4g}',
            'alpha': f'{decision.alpha:.4g}',
            'decision': 'push' if decision.changed else 'kept',
            'guard_validation_frames': str(self.frames),
            'guard_ms': f'{1000.0 * self.work_seconds:.1f}',
            'guard_elapsed_ms': f'{1000.0 * self.elapsed_seconds:.1f}',
        }

    def line(self, *, margin: float, iterations: int) -> str:
        """
        Return the evaluation as one log line.

        It names the blend best on the objective; on a push the blend that won (it qualified)
        instead, and the pushed step's own figures when ``max_step`` held the push short of it.
        """
        decision = self.decision
        if decision.changed:
            alpha, shown = decision.winner, dict(decision.tried)[decision.winner]
            verdict = f'pushing blend {decision.alpha:.3g}'
            if decision.controls:
                best = max(decision.controls, key=objective)
                verdict += (
                    f' (its weights on other regions: {figures_text(best)} at best, of '
                    f'{len(decision.controls)})'
                )
            if decision.alpha != decision.winner:
                verdict += (
                    f' ({figures_text(decision.chosen)}: a step towards the winner within '
                    'max_mask_step)'
                )
        elif decision.kept == 'control':
            alpha, shown = decision.winner, dict(decision.tried)[decision.winner]
            verdict = (
                'kept the mask in force (its weights on other regions do as well: '
                f'{figures_text(max(decision.controls, key=objective))} at best, of '
                f'{len(decision.controls)})'
            )
        else:
            alpha, shown = self.best
            verdict = 'kept the mask in force (' + {
                'step': (
                    f'blend {decision.winner:.3g} wins but moves it further than max_mask_step, '
                    'and no smaller step is as good'
                ),
                'clear_gain': (
                    f'no blend finds {CLEAR_GAIN} or more confident loop closures beyond it'
                ),
                'margin': f'no blend beats it by {margin:g}',
            }[decision.kept] + ')'
        named = 'winner' if decision.changed or decision.kept == 'control' else 'best blend'
        return (
            f'mask push guard on {self.frames} validation frames: in force '
            f'{figures_text(decision.baseline)}, {named} {alpha:.3g} {figures_text(shown)} -> '
            f'{verdict} ({1000.0 * self.work_seconds:.0f} ms CPU in '
            f'{1000.0 * self.elapsed_seconds:.0f} ms, '
            f'{iterations} training iterations)'
        )
