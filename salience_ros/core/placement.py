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
Placement controls: a push must win because of where the learned weights lie.

A mask that knows nothing of the route can still win a validation window by chance: on the
demo worlds a random mask pushed unconditionally moves recall@1 by tenths either way
(``bench/map_mode_push_time.py --random-masks``). :func:`placement_controls` puts the learned
weights on other regions (a random permutation each: the same values, so the same spread), and
:func:`check_placement` keeps the mask in force unless the winning blend beats the same blend of
every control by the margin on the guard's objective (:func:`~salience_ros.core.guard.objective`,
higher is better); a push held to a step towards the winner (``max_step``) is checked by its
winner. A permutation test: a mask whose placement carries nothing passes it about
once in ``count + 1``.
"""

from __future__ import annotations

from collections.abc import Sequence
import dataclasses

import numpy as np

from .evaluation import Summary
from .guard import figures_text, GuardDecision, objective
from .regions import validate_mask

__all__ = ['check_placement', 'placement_controls']


def placement_controls(weights, count: int, *, rng: np.random.Generator) -> list[np.ndarray]:
    """
    Return ``count`` masks of ``weights``' values on other regions (random permutations).

    A mask with a single value has nothing to move: its controls are itself.
    """
    if isinstance(count, bool) or int(count) != count or count < 0:
        raise ValueError(f'count must be an integer >= 0, got {count!r}')
    weights = validate_mask(weights, regions=np.size(weights))
    if np.unique(weights).size < 2:
        return [weights.copy() for _ in range(int(count))]
    controls: list[np.ndarray] = []
    while len(controls) < count:
        control = weights[rng.permutation(weights.size)]
        if not np.array_equal(control, weights):
            controls.append(control)
    return controls


def check_placement(
    decision: GuardDecision, controls: Sequence[Summary], *, base_mask, margin: float
) -> GuardDecision:
    """
    Return ``decision`` if its winner beats every control by ``margin``, else the base kept.

    ``controls``: the validation figures of each control's blend at the winner's factor, from the
    same base (``base_mask``, the mask in force). No push or no controls: ``decision`` as it is.
    A kept decision has ``kept`` ``'control'``; either way it carries the controls' figures.
    """
    if not 0.0 <= margin < 1.0:
        raise ValueError(f'margin must be in [0, 1), got {margin}')
    controls = tuple(controls)
    if not decision.changed or not controls:
        return decision
    best = max(controls, key=objective)
    won = dict(decision.tried)[decision.winner]
    if objective(won) >= objective(best) + margin:
        return dataclasses.replace(decision, controls=controls)
    return dataclasses.replace(
        decision,
        mask=np.asarray(validate_mask(base_mask, regions=np.size(base_mask)), np.float32),
        alpha=0.0,
        reason=(
            f'blend {decision.winner:.3g} wins on validation ({figures_text(won)}) '
            f'but its weights on other regions do as well ({figures_text(best)}, the best of '
            f'{len(controls)}): kept'
        ),
        kept='control',
        controls=controls,
    )
