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
Place recognition metrics and the two ways a run is scored.

Every query frame contributes its best candidate match with a score (higher is
more confident) and whether that candidate is correct by ground truth. A
threshold accepts the candidates scoring at or above it:

* precision = correct accepted / accepted;
* recall = correct accepted / queries that have a true match (``positives``).

A NaN score is "no answer yet" (the matcher's partial sequence, fewer than ds frames of
evidence; see :class:`~salience_ros.core.seqslam.Match`): it is never accepted, at any
threshold, and recall@1 counts it as a miss, though its candidate exists, because nobody
could act on it; the query still counts among the ``positives``. So no figure rewards a
partial match. :func:`answered` is that rule.

Offline (:func:`evaluate`): the online matcher over frame arrays, correct within a
tolerance in frames of the true template index. Over DDS (:func:`judge_by_position`, then
:func:`summarise`): the candidates a run received, correct within a tolerance in metres of the
query's position.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import time

import numpy as np

from .regions import RegionGrid
from .seqslam import SeqSLAMMatcher, SeqSLAMOptions


@dataclass(frozen=True)
class PrecisionRecall:
    """A precision-recall curve: one point per distinct score threshold, thresholds falling."""

    thresholds: np.ndarray
    precision: np.ndarray
    recall: np.ndarray


def correct_by_index(matched, truth, *, tolerance: int) -> np.ndarray:
    """
    Return True where a matched template index is within ``tolerance`` frames of the true one.

    A negative true index means the query has no true match: never correct.
    """
    matched = np.asarray(matched, dtype=np.int64)
    truth = np.asarray(truth, dtype=np.int64)
    if matched.shape != truth.shape:
        raise ValueError(f'matched {matched.shape} and truth {truth.shape} differ in shape')
    if tolerance < 0:
        raise ValueError(f'tolerance must be >= 0 frames, got {tolerance}')
    return (truth >= 0) & (np.abs(matched - truth) <= tolerance)


def correct_by_distance(matched_positions, query_positions, *, tolerance_m: float) -> np.ndarray:
    """
    Return True where the matched template lies within ``tolerance_m`` metres of the query.

    Positions are (n, d) arrays in metres; rows with NaN are never correct.
    """
    a = np.asarray(matched_positions, dtype=np.float64)
    b = np.asarray(query_positions, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 2:
        raise ValueError(
            f'positions must be two (n, d) arrays of one shape, got {a.shape} and {b.shape}'
        )
    if not tolerance_m >= 0:
        raise ValueError(f'tolerance_m must be >= 0 metres, got {tolerance_m}')
    distance = np.linalg.norm(a - b, axis=1)
    return np.isfinite(distance) & (distance <= tolerance_m)


def answered(scores) -> np.ndarray:
    """
    Return True where a query has an answer: its score is a number (inf included), not NaN.

    NaN = no answer yet (a partial sequence): never accepted, a miss for recall@1.
    """
    return ~np.isnan(np.asarray(scores, dtype=np.float64))


def precision_recall(scores, correct, *, positives: int | None = None) -> PrecisionRecall:
    """
    Precision and recall at every distinct threshold of ``scores`` (higher is better).

    ``correct``: whether each query's candidate is right. ``positives``: queries
    that have a true match (default: all, those with a NaN score included). Tied
    scores are accepted together; a NaN score is accepted at no threshold.
    """
    scores = np.asarray(scores, dtype=np.float64)
    correct = np.asarray(correct, dtype=bool)
    if scores.shape != correct.shape or scores.ndim != 1:
        raise ValueError(
            f'scores {scores.shape} and correct {correct.shape} must be 1-D of one length'
        )
    positives = scores.size if positives is None else int(positives)
    if positives <= 0:
        raise ValueError(f'positives must be > 0, got {positives}')
    kept = answered(scores)
    scores, correct = scores[kept], correct[kept]
    if scores.size == 0:
        empty = np.zeros(0)
        return PrecisionRecall(empty, empty, empty)
    order = np.argsort(-scores, kind='stable')
    ranked, hits = scores[order], correct[order]
    true_positives = np.cumsum(hits)
    accepted = np.arange(1, ranked.size + 1)
    last_of_tie = np.r_[ranked[1:] != ranked[:-1], True]
    return PrecisionRecall(
        thresholds=ranked[last_of_tie],
        precision=(true_positives / accepted)[last_of_tie],
        recall=true_positives[last_of_tie] / positives,
    )


def recall_at_full_precision(curve: PrecisionRecall) -> float:
    """Highest recall at which precision is exactly 1 (0 when there is none)."""
    perfect = curve.precision >= 1.0
    return float(curve.recall[perfect].max()) if np.any(perfect) else 0.0


def pr_auc(curve: PrecisionRecall) -> float:
    """
    Area under the precision-recall curve as average precision (0..1, higher is better).

    The sum over thresholds of precision times the recall gained there.
    """
    if curve.recall.size == 0:
        return 0.0
    gained = np.diff(np.r_[0.0, curve.recall])
    return float(np.sum(gained * curve.precision))


def recall_at_1(correct, *, scores=None, positives: int | None = None) -> float:
    """
    Fraction of queries with a true match whose best candidate is correct (no threshold).

    With ``scores``, a query whose score is NaN (no answer yet) is a miss.
    """
    correct = np.asarray(correct, dtype=bool)
    if scores is not None:
        if np.shape(scores) != correct.shape:
            raise ValueError(
                f'scores {np.shape(scores)} and correct {correct.shape} differ in shape'
            )
        correct = correct & answered(scores)
    positives = correct.size if positives is None else int(positives)
    if positives <= 0:
        raise ValueError(f'positives must be > 0, got {positives}')
    return float(correct.sum() / positives)


@dataclass(frozen=True)
class Summary:
    """Headline figures of one run (fractions in 0..1, higher is better)."""

    recall_at_100p: float
    auc: float
    recall_at_1: float
    queries: int

    @classmethod
    def of(cls, scores, correct, *, positives: int | None = None) -> 'Summary':
        return cls.from_curve(
            precision_recall(scores, correct, positives=positives),
            correct,
            scores=scores,
            positives=positives,
        )

    @classmethod
    def from_curve(
        cls, curve: PrecisionRecall, correct, *, scores, positives: int | None = None
    ) -> 'Summary':
        """
        Return the figures of an already computed ``curve``.

        The curve is of the same ``scores``, ``correct`` and ``positives``; ``queries`` counts
        every query, NaN scores included.
        """
        return cls(
            recall_at_full_precision(curve),
            pr_auc(curve),
            recall_at_1(correct, scores=scores, positives=positives),
            int(np.asarray(correct).size),
        )


def threshold_at_full_precision(curve: PrecisionRecall) -> float:
    """Lowest score threshold that still gives 100% precision (inf when none does)."""
    perfect = curve.precision >= 1.0
    return float(curve.thresholds[perfect].min()) if np.any(perfect) else float('inf')


# -- offline: the matcher over frame arrays, truth by template index
# ---------------------------------


@dataclass
class Evaluation:
    """
    The outcome of matching every query frame once.

    ``matches``: best template per query; ``scores``: its distinctiveness margin
    (higher is better; NaN for a partial sequence: never accepted, a miss for
    recall@1); ``truth``: true template (-1 = none); ``correct`` at ``tolerance``
    frames (whether the template is right, NaN score or not); ``ms_per_frame``:
    mean matching time per query (ms);
    ``difference_matrix``: (templates, queries) masked mean differences, lower = more similar.
    """

    matches: np.ndarray
    scores: np.ndarray
    truth: np.ndarray
    correct: np.ndarray
    tolerance: int
    summary: Summary
    curve: PrecisionRecall
    ms_per_frame: float
    difference_matrix: np.ndarray | None

    @classmethod
    def scored(
        cls,
        matches,
        scores,
        truth,
        *,
        tolerance: int,
        ms_per_frame: float,
        difference_matrix: np.ndarray | None = None,
    ) -> 'Evaluation':
        """Score candidate ``matches`` against ``truth`` at ``tolerance`` frames."""
        correct = correct_by_index(matches, truth, tolerance=tolerance)
        positives = max(int(np.sum(truth >= 0)), 1)
        curve = precision_recall(scores, correct, positives=positives)
        return cls(
            matches,
            scores,
            truth,
            correct,
            tolerance,
            Summary.from_curve(curve, correct, scores=scores, positives=positives),
            curve,
            ms_per_frame,
            difference_matrix,
        )

    def at_tolerance(self, tolerance: int) -> 'Evaluation':
        """Return the same matches scored at another tolerance (no difference matrix)."""
        return Evaluation.scored(
            self.matches,
            self.scores,
            self.truth,
            tolerance=tolerance,
            ms_per_frame=self.ms_per_frame,
        )

    def figures(self) -> dict:
        """Return the headline figures as plain numbers (the ``--json`` document)."""
        return {
            'recall_at_100p': self.summary.recall_at_100p,
            'auc': self.summary.auc,
            'recall_at_1': self.summary.recall_at_1,
            'tolerance': self.tolerance,
            'frames': int(self.matches.size),
            'ms_per_frame': self.ms_per_frame,
        }


def run_matcher(
    templates: np.ndarray,
    queries: np.ndarray,
    *,
    grid: RegionGrid,
    options: SeqSLAMOptions,
    mask=None,
    keep_matrix: bool = True,
    progress: Callable[[], object] | None = None,
):
    """
    Match every query online against ``templates``.

    ``progress``: called after each query frame. Returns (matches, scores, ms per frame,
    difference matrix or None).
    """
    matcher = SeqSLAMMatcher(grid, options=options, mask=mask)
    matcher.load_templates(templates)
    matches = np.empty(len(queries), dtype=np.int64)
    scores = np.empty(len(queries), dtype=np.float64)
    matrix = np.empty((len(templates), len(queries)), dtype=np.float32) if keep_matrix else None
    elapsed = 0.0
    for k, frame in enumerate(queries):
        start = time.perf_counter()
        match = matcher.match(frame)
        elapsed += time.perf_counter() - start
        matches[k], scores[k] = match.template_index, match.score
        if matrix is not None:
            matrix[:, k] = matcher.last_difference
        if progress:
            progress()
    return matches, scores, 1000.0 * elapsed / max(len(queries), 1), matrix


def evaluate(
    templates: np.ndarray,
    queries: np.ndarray,
    *,
    grid: RegionGrid,
    options: SeqSLAMOptions,
    mask=None,
    truth=None,
    tolerance: int = 2,
    keep_matrix: bool = True,
    progress: Callable[[], object] | None = None,
) -> Evaluation:
    """Run the online matcher and score it; ``truth`` defaults to same index = same place."""
    truth = np.arange(len(queries)) if truth is None else np.asarray(truth, dtype=np.int64)
    if truth.shape != (len(queries),):
        raise ValueError(
            f'truth must hold one template index per query ({len(queries)}), got shape '
            f'{truth.shape}'
        )
    matches, scores, ms, matrix = run_matcher(
        templates,
        queries,
        grid=grid,
        options=options,
        mask=mask,
        keep_matrix=keep_matrix,
        progress=progress,
    )
    return Evaluation.scored(
        matches, scores, truth, tolerance=tolerance, ms_per_frame=ms, difference_matrix=matrix
    )


# -- over DDS: received candidates, truth by position
# -----------------------------------------------


def count_positives(reference: np.ndarray, queries: np.ndarray, *, tolerance_m: float) -> int:
    """
    Return the query positions with some reference position within ``tolerance_m`` metres.

    NaN never counts.

    ``reference`` (m, d) and ``queries`` (n, d): positions in metres.
    """
    reference = np.asarray(reference, dtype=np.float64)
    queries = np.asarray(queries, dtype=np.float64)
    if reference.ndim != 2 or queries.ndim != 2 or reference.shape[1] != queries.shape[1]:
        raise ValueError(
            f'positions must be (m, d) and (n, d) arrays, got {reference.shape} and '
            f'{queries.shape}'
        )
    if not tolerance_m >= 0:
        raise ValueError(f'tolerance_m must be >= 0 metres, got {tolerance_m}')
    count = 0
    for start in range(0, queries.shape[0], 512):
        block = queries[start:start + 512]
        distance = np.linalg.norm(block[:, None, :] - reference[None, :, :], axis=2)
        count += int(
            np.sum(
                np.nanmin(np.where(np.isfinite(distance), distance, np.inf), axis=1) <= tolerance_m
            )
        )
    return count


def summarise(scores, correct, *, positives: int) -> tuple[Summary, PrecisionRecall]:
    """Return the :class:`Summary` and precision-recall curve of judged candidates."""
    scores = np.asarray(scores, dtype=np.float64)
    curve = precision_recall(scores, correct, positives=positives)
    return Summary.from_curve(curve, correct, scores=scores, positives=positives), curve


def judge_by_position(
    *,
    matches,
    scores,
    query_stamps_ns,
    frame_stamps_ns,
    frame_positions,
    reference_frames: int,
    tolerance_m: float,
) -> tuple[np.ndarray, int] | None:
    """
    Judge the candidates a run received against the frames' positions: (correct, positives).

    ``matches``, ``scores``, ``query_stamps_ns``: per received candidate, the matched template
    index, its score (higher is better; NaN: a partial sequence, never accepted, a miss for
    recall@1) and the query frame's stamp (ns). ``frame_stamps_ns`` (n,) and ``frame_positions``
    (n, d >= 2, metres, NaN = unknown): every frame in replay order; the first ``reference_frames``
    are the templates, the rest the queries. A candidate is correct when its template lies within
    ``tolerance_m`` metres (x, y) of its query's position; ``positives`` are the queries with some
    template that close (at least 1). ``correct``: a bool per candidate. None when no frame has a
    position or nothing was received.
    """
    matches = np.asarray(matches, dtype=np.int64)
    scores = np.asarray(scores, dtype=np.float64)
    stamps = np.asarray(query_stamps_ns, dtype=np.int64)
    frame_stamps = np.asarray(frame_stamps_ns, dtype=np.int64)
    positions = np.asarray(frame_positions, dtype=np.float64)
    if not matches.shape == scores.shape == stamps.shape or matches.ndim != 1:
        raise ValueError(
            f'matches {matches.shape}, scores {scores.shape} and query stamps {stamps.shape} '
            'must be 1-D of one length'
        )
    if positions.ndim != 2 or positions.shape[1] < 2 or frame_stamps.shape != positions.shape[:1]:
        raise ValueError(
            f'frame positions must be (n, d >= 2) with n frame stamps, got {positions.shape} and '
            f'{frame_stamps.shape}'
        )
    if not 0 <= reference_frames <= frame_stamps.size:
        raise ValueError(
            f'reference_frames must be in 0..{frame_stamps.size}, got {reference_frames}'
        )
    if not np.isfinite(positions[:, :2]).any() or not matches.size:
        return None
    reference = positions[:reference_frames]
    query_positions = positions[reference_frames:]
    index_of = {int(s): k for k, s in enumerate(frame_stamps[reference_frames:])}
    where = np.array([index_of.get(int(s), -1) for s in stamps], dtype=np.int64)
    known = (where >= 0) & (matches >= 0) & (matches < reference.shape[0])
    matched_xy = np.full((matches.size, positions.shape[1]), np.nan)
    matched_xy[known] = reference[matches[known]]
    query_xy = np.full((matches.size, positions.shape[1]), np.nan)
    query_xy[where >= 0] = query_positions[where[where >= 0]]
    correct = correct_by_distance(matched_xy[:, :2], query_xy[:, :2], tolerance_m=tolerance_m)
    positives = max(
        count_positives(reference[:, :2], query_positions[:, :2], tolerance_m=tolerance_m), 1
    )
    return correct, positives
