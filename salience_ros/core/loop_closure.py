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
Supervision without ground truth: the matcher's own confident loop closures (paper 5.1).

A query's match is a loop closure to learn from when it was accepted (a full sequence scored at
least the accept threshold, unitless margin, higher = more distinct) and its neighbours agree:
the ``neighbours`` queries before and after it were accepted too and their templates lie on one
straight line through it, of a slope (template frames per query frame) within ``speeds``, each
at most ``max_jump`` frames off. One wrong match rarely has accepted neighbours on its line;
a run of correct ones always has. :func:`confident_matches` applies the rule to a whole run;
:class:`ConfidenceWindow` applies it online, one candidate at a time (a decision ``neighbours``
candidates later); :func:`pseudo_places` turns confident matches into the places the learner
trains on. In map mode the guard's :func:`closure_score` may count only closures of a loop of at
least ``min_loop`` frames (a query's own template index less the matched one): the route
aliasing with itself, a template just past the matcher's ``exclude_recent`` matched along a
smooth stretch, makes straight runs of accepted matches too, all short loops.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np

from .evaluation import run_matcher

__all__ = [
    'CLEAR_GAIN',
    'CONTRADICTION_COST',
    'ISOLATION_COST',
    'ClosureScore',
    'ConfidenceWindow',
    'closure_score',
    'confident_matches',
    'loop_closure_places',
    'pseudo_places',
    'short_loops_rejected',
]

#: A confident loop closure that names another place than a frame's label costs as many agreeing.
CONTRADICTION_COST = 5
#: An accepted match with its neighbours around it but not on its line (a likely false match) costs
#: this many agreeing closures.
ISOLATION_COST = 1
#: A blend beats the mask in force only with at least this many more confident loop closures on
#: validation: fewer is what one short straight run of aliased frames adds (a run of
#: 2 x neighbours + k accepted matches on a line makes k confident closures).
CLEAR_GAIN = 5


def confident_matches(
    matches,
    scores,
    *,
    threshold: float,
    neighbours: int = 5,
    max_jump: float = 2.0,
    speeds: tuple[float, float] = (0.8, 1.25),
) -> np.ndarray:
    """
    Return a bool per query: its match is a confident loop closure (see the module docstring).

    ``matches``: the matched template index per query, in arrival order; ``scores``: its score
    (higher = better, NaN for a partial sequence, never accepted); ``threshold``: the accept
    threshold (seqslam_node's ``match_threshold``); ``speeds``: the matcher's slope range.
    """
    matches = np.asarray(matches, dtype=np.float64)
    scores = np.asarray(scores, dtype=np.float64)
    if matches.ndim != 1 or scores.shape != matches.shape:
        raise ValueError(
            f'matches and scores must be one per query, got shapes {matches.shape} and '
            f'{scores.shape}'
        )
    if int(neighbours) != neighbours or neighbours < 1:
        raise ValueError(f'neighbours must be an integer >= 1, got {neighbours}')
    if not max_jump >= 0.0:
        raise ValueError(f'max_jump must be >= 0 frames, got {max_jump}')
    low, high = (float(v) for v in speeds)
    if not 0.0 < low <= high:
        raise ValueError(f'speeds must be (low, high) with 0 < low <= high, got {speeds!r}')
    accepted = np.nan_to_num(scores, nan=-np.inf) >= threshold
    confident = np.zeros(matches.size, dtype=bool)
    k = int(neighbours)
    offsets = np.r_[np.arange(-k, 0), np.arange(1, k + 1)].astype(np.float64)
    for i in np.flatnonzero(accepted):
        if i < k or i + k >= matches.size or not accepted[i - k:i + k + 1].all():
            continue
        around = np.r_[matches[i - k:i], matches[i + 1:i + k + 1]] - matches[i]
        slope = float(np.median(around / offsets))
        if not low <= slope <= high:
            continue
        confident[i] = bool(np.all(np.abs(around - slope * offsets) <= max_jump))
    return confident


def short_loops_rejected(scores, loops, *, min_loop: int) -> np.ndarray:
    """
    Return ``scores`` with those of matches closing a loop under ``min_loop`` frames at -inf.

    ``loops``: frames per match (None: all long enough); -inf is below every accept threshold.
    """
    scores = np.asarray(scores, dtype=np.float64)
    if int(min_loop) != min_loop or min_loop < 0:
        raise ValueError(f'min_loop must be an integer >= 0 frames, got {min_loop}')
    if loops is None or min_loop == 0:
        return scores
    loops = np.asarray(loops, dtype=np.float64)
    if loops.shape != scores.shape:
        raise ValueError(f'loops must be one per match, got {loops.shape} for {scores.shape}')
    return np.where(loops < min_loop, -np.inf, scores)


class ConfidenceWindow:
    """
    :func:`confident_matches` online: a query's candidate is decided ``neighbours`` queries later.

    :meth:`add` takes the candidates in query order (a key, the matched template index, its score:
    higher = better, NaN partial) and returns the decisions it can make: (key, template index or
    None when not confident). The first ``neighbours`` queries after a start (or a break in the
    query indices) are never confident, as in the offline rule; decisions equal it query for
    query.
    """

    def __init__(
        self,
        *,
        threshold: float,
        neighbours: int = 5,
        max_jump: float = 2.0,
        speeds: tuple[float, float] = (0.8, 1.25),
    ) -> None:
        confident_matches(  # checks the options
            np.zeros(1),
            np.zeros(1),
            threshold=threshold,
            neighbours=neighbours,
            max_jump=max_jump,
            speeds=speeds,
        )
        self.threshold, self.neighbours = float(threshold), int(neighbours)
        self.max_jump, self.speeds = float(max_jump), (float(speeds[0]), float(speeds[1]))
        self._window: deque[tuple[Hashable, int, float]] = deque(maxlen=2 * self.neighbours + 1)
        self._seen = 0  # candidates since the last start
        self._last_query: int | None = None

    def add(
        self, key: Hashable, template: int, score: float, *, query: int | None = None
    ) -> list[tuple[Hashable, int | None]]:
        """
        Take one candidate; return the decisions made now, oldest first.

        ``query``: its query index; one that does not follow the last starts a new run (the
        undecided candidates are decided not confident).
        """
        decided: list[tuple[Hashable, int | None]] = []
        if query is not None and self._last_query is not None and query != self._last_query + 1:
            decided = self.flush()
        self._last_query = query
        self._window.append((key, int(template), float(score)))
        self._seen += 1
        k = self.neighbours
        if self._seen <= k:  # no k queries before it: never confident
            decided.append((key, None))
        elif len(self._window) == 2 * k + 1:
            middle_key, middle_template, _ = self._window[k]
            confident = confident_matches(
                [t for _, t, _ in self._window],
                [s for _, _, s in self._window],
                threshold=self.threshold,
                neighbours=k,
                max_jump=self.max_jump,
                speeds=self.speeds,
            )[k]
            decided.append((middle_key, middle_template if confident else None))
        return decided

    def keys(self) -> list[Hashable]:
        """Return the keys of the candidates in the window (some undecided yet)."""
        return [key for key, _, _ in self._window]

    def flush(self) -> list[tuple[Hashable, int | None]]:
        """Decide the undecided candidates not confident (a break, the end); start again."""
        k, window = self.neighbours, list(self._window)
        undecided = window[k + (len(window) == 2 * k + 1):]  # the last k, or all from the k-th
        self._window.clear()
        self._seen, self._last_query = 0, None
        return [(key, None) for key, _, _ in undecided]


def pseudo_places(matches, confident, template_places) -> np.ndarray:
    """
    Return each query's place by its confident match: the matched template's place, or -1.

    ``template_places``: the place (frame index) of each template, as the ground truth would
    give it; -1 where the match is not confident (the query is not trained on).
    """
    matches = np.asarray(matches, dtype=np.int64)
    confident = np.asarray(confident, dtype=bool)
    places = np.asarray(template_places, dtype=np.int64)
    if confident.shape != matches.shape:
        raise ValueError('confident must be one bool per match')
    chosen = matches[confident]
    if chosen.size and (chosen.min() < 0 or chosen.max() >= places.size):
        raise ValueError('a confident match names no template')
    return np.where(confident, places[np.clip(matches, 0, places.size - 1)], -1)


def loop_closure_places(reference, query, learn, *, grid, options, threshold) -> tuple:
    """
    Return each query's place by the learning part's confident loop closures, and the flags.

    The matcher (uniform mask) runs over the learning part's queries in order against its
    reference frames; (places, confident): a place per query (-1: none), a bool per learning
    query.
    """
    matches, scores, _, _ = run_matcher(
        reference[learn], query[learn], grid=grid, options=options, keep_matrix=False
    )
    confident = confident_matches(
        matches, scores, threshold=threshold, speeds=(options.vmin, options.vmax)
    )
    places = np.full(len(query), -1, dtype=np.int64)
    places[learn] = pseudo_places(matches, confident, learn)
    return places, confident


@dataclass(frozen=True)
class ClosureScore:
    """
    A mask's confident loop closures on validation frames: the guard's figures without truth.

    ``confident``: frames whose match under the mask is a confident loop closure agreeing with the
    frame's label (the mask in force's confident closure), or of a frame without one (found anew);
    ``contradicted``: confident ones naming a place further than the tolerance from the label;
    ``isolated``: accepted matches that are not confident though ``neighbours`` full sequences
    lie each side of them in the stretch (a false match rarely has neighbours on its line: a
    proxy for the precision no ground truth measures); ``frames``: validation frames. The mask in
    force's own closures all agree, so a blend beats it only by finding more without
    contradicting it or adding isolated matches: no reward for agreeing with itself.
    """

    confident: int
    contradicted: int
    isolated: int
    frames: int

    @property
    def objective(self) -> float:
        """Return the confident closures less the costs, per frame: higher = better (<= 1)."""
        costs = CONTRADICTION_COST * self.contradicted + ISOLATION_COST * self.isolated
        return (self.confident - costs) / max(self.frames, 1)

    def finds_more_than(self, base: ClosureScore) -> bool:
        """
        Return whether this mask has :data:`CLEAR_GAIN` or more confident closures than ``base``.

        The guard's precondition for a win: fewer isolated matches alone is a mask accepting
        less, not one finding places (a mask that matches nothing has none isolated), and a
        closure or two more is within what one aliased stretch adds.
        """
        return self.confident >= base.confident + CLEAR_GAIN

    def text(self) -> str:
        return (
            f'{self.confident}/{self.frames} confident loop closures, '
            f'{self.contradicted} contradicting, {self.isolated} isolated'
        )


def closure_score(
    answers: Sequence[tuple[np.ndarray, np.ndarray]],
    labels: Sequence[np.ndarray],
    *,
    template_places,
    threshold: float,
    tolerance: float,
    neighbours: int = 5,
    speeds: tuple[float, float] = (0.8, 1.25),
    query_templates: Sequence[np.ndarray] | None = None,
    min_loop: int = 0,
) -> ClosureScore:
    """
    Return the :class:`ClosureScore` of a mask's validation answers.

    ``answers``: per stretch (best template index per frame, its score: higher = better, NaN
    partial), from :func:`~salience_ros.core.guard.validation_matches`; ``labels``: per stretch,
    frame's place by the mask in force's confident closures (NaN: none); ``template_places``:
    each template's place, in the labels' units; ``tolerance``: in those units. Map mode:
    ``query_templates``, per stretch, each frame's own template index; a match closing a loop
    shorter than ``min_loop`` frames is not accepted (neither confident nor isolated).
    """
    places = np.asarray(template_places, dtype=np.float64)
    if len(answers) != len(labels):
        raise ValueError(f'{len(answers)} stretches of answers but {len(labels)} of labels')
    if query_templates is not None and len(query_templates) != len(answers):
        raise ValueError(
            f'{len(answers)} stretches of answers but {len(query_templates)} of query templates'
        )
    confident = contradicted = isolated = frames = 0
    for stretch, ((best, scores), label) in enumerate(zip(answers, labels)):
        label = np.asarray(label, dtype=np.float64)
        if label.shape != np.shape(best):
            raise ValueError(
                f'labels must be one per frame, got {label.shape} for {np.shape(best)}'
            )
        if query_templates is not None:
            loops = np.asarray(query_templates[stretch], dtype=np.float64) - np.asarray(best)
            scores = short_loops_rejected(scores, loops, min_loop=min_loop)
        sure = confident_matches(
            best, scores, threshold=threshold, neighbours=neighbours, speeds=speeds
        )
        wrong = sure & np.isfinite(label) & (np.abs(places[best] - label) > tolerance)
        confident += int(np.count_nonzero(sure & ~wrong))
        contradicted += int(np.count_nonzero(wrong))
        scores = np.asarray(scores, np.float64)
        accepted = np.nan_to_num(scores, nan=-np.inf) >= threshold
        partial = np.convolve(np.isnan(scores), np.ones(2 * neighbours + 1), mode='same') > 0
        isolated += int(np.count_nonzero((accepted & ~sure & ~partial)[neighbours:-neighbours]))
        frames += label.size
    return ClosureScore(confident, contradicted, isolated, frames)
