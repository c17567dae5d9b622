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
a run of correct ones always has. :func:`confident_matches` applies the rule;
:func:`pseudo_places` turns confident matches into the places the learner trains on.
"""

from __future__ import annotations

import numpy as np

from .evaluation import run_matcher

__all__ = ['confident_matches', 'pseudo_places', 'loop_closure_places']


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
