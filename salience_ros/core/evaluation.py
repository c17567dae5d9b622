"""Place recognition metrics: precision-recall over the match score threshold.

Every query frame contributes its best candidate match with a score (higher is
more confident) and whether that candidate is correct by ground truth. A
threshold accepts the candidates scoring at or above it:

* precision = correct accepted / accepted;
* recall = correct accepted / queries that have a true match (``positives``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PrecisionRecall:
    """A precision-recall curve: one point per distinct score threshold, thresholds falling."""

    thresholds: np.ndarray
    precision: np.ndarray
    recall: np.ndarray


def correct_by_index(matched, truth, *, tolerance: int) -> np.ndarray:
    """True where a matched template index is within ``tolerance`` frames of the true one.

    A negative true index means the query has no true match: never correct.
    """
    matched = np.asarray(matched, dtype=np.int64)
    truth = np.asarray(truth, dtype=np.int64)
    if matched.shape != truth.shape:
        raise ValueError(f"matched {matched.shape} and truth {truth.shape} differ in shape")
    if tolerance < 0:
        raise ValueError(f"tolerance must be >= 0 frames, got {tolerance}")
    return (truth >= 0) & (np.abs(matched - truth) <= tolerance)


def correct_by_distance(matched_positions, query_positions, *, tolerance_m: float) -> np.ndarray:
    """True where the matched template lies within ``tolerance_m`` metres of the query position.

    Positions are (n, d) arrays in metres; rows with NaN are never correct.
    """
    a = np.asarray(matched_positions, dtype=np.float64)
    b = np.asarray(query_positions, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 2:
        raise ValueError(f"positions must be two (n, d) arrays of one shape, got {a.shape} and {b.shape}")
    if not tolerance_m >= 0:
        raise ValueError(f"tolerance_m must be >= 0 metres, got {tolerance_m}")
    distance = np.linalg.norm(a - b, axis=1)
    return np.isfinite(distance) & (distance <= tolerance_m)


def precision_recall(scores, correct, *, positives: int | None = None) -> PrecisionRecall:
    """Precision and recall at every distinct threshold of ``scores`` (higher is better).

    ``correct``: whether each query's candidate is right. ``positives``: queries
    that have a true match (default: all). Tied scores are accepted together.
    """
    scores = np.asarray(scores, dtype=np.float64)
    correct = np.asarray(correct, dtype=bool)
    if scores.shape != correct.shape or scores.ndim != 1:
        raise ValueError(f"scores {scores.shape} and correct {correct.shape} must be 1-D of one length")
    if np.any(np.isnan(scores)):
        raise ValueError("scores contain NaN")
    positives = scores.size if positives is None else int(positives)
    if positives <= 0:
        raise ValueError(f"positives must be > 0, got {positives}")
    if scores.size == 0:
        empty = np.zeros(0)
        return PrecisionRecall(empty, empty, empty)
    order = np.argsort(-scores, kind="stable")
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
    """Area under the precision-recall curve as average precision (0..1, higher is better).

    The sum over thresholds of precision times the recall gained there.
    """
    if curve.recall.size == 0:
        return 0.0
    gained = np.diff(np.r_[0.0, curve.recall])
    return float(np.sum(gained * curve.precision))


def recall_at_1(correct, *, positives: int | None = None) -> float:
    """Fraction of queries with a true match whose best candidate is correct (no threshold)."""
    correct = np.asarray(correct, dtype=bool)
    positives = correct.size if positives is None else int(positives)
    if positives <= 0:
        raise ValueError(f"positives must be > 0, got {positives}")
    return float(correct.sum() / positives)


@dataclass(frozen=True)
class Summary:
    """Headline figures of one run (fractions in 0..1, higher is better)."""

    recall_at_100p: float
    auc: float
    recall_at_1: float
    queries: int

    @classmethod
    def of(cls, scores, correct, *, positives: int | None = None) -> "Summary":
        return cls.from_curve(precision_recall(scores, correct, positives=positives), correct, positives=positives)

    @classmethod
    def from_curve(cls, curve: PrecisionRecall, correct, *, positives: int | None = None) -> "Summary":
        """The figures of an already computed ``curve`` (of the same ``correct`` and ``positives``)."""
        return cls(recall_at_full_precision(curve), pr_auc(curve),
                   recall_at_1(correct, positives=positives), int(np.asarray(correct).size))
