import numpy as np
import pytest

from salience_ros.core.evaluation import (Summary, correct_by_distance, correct_by_index, pr_auc,
                                          precision_recall, recall_at_1, recall_at_full_precision)


def test_precision_recall_hand_computed():
    # scores ranked: 0.9 T, 0.8 T, 0.7 F, 0.6 T, 0.5 F ; 5 positives
    curve = precision_recall([0.6, 0.9, 0.5, 0.8, 0.7], [True, True, False, True, False])
    assert np.allclose(curve.thresholds, [0.9, 0.8, 0.7, 0.6, 0.5])
    assert np.allclose(curve.precision, [1, 1, 2 / 3, 3 / 4, 3 / 5])
    assert np.allclose(curve.recall, [0.2, 0.4, 0.4, 0.6, 0.6])
    assert recall_at_full_precision(curve) == pytest.approx(0.4)
    # average precision: 0.2*1 + 0.2*1 + 0 + 0.2*0.75 + 0 = 0.55
    assert pr_auc(curve) == pytest.approx(0.55)


def test_ties_are_accepted_together():
    curve = precision_recall([1.0, 1.0, 0.5], [True, False, True])
    assert np.allclose(curve.precision, [0.5, 2 / 3])
    assert recall_at_full_precision(curve) == 0.0


def test_positives_beyond_queries_lower_recall():
    curve = precision_recall([3.0, 2.0], [True, True], positives=4)
    assert np.allclose(curve.recall, [0.25, 0.5])
    assert recall_at_1([True, True, False], positives=4) == 0.5


def test_correct_by_index_with_tolerance_and_no_truth():
    ok = correct_by_index([10, 12, 15, 3], [10, 10, 10, -1], tolerance=2)
    assert ok.tolist() == [True, True, False, False]
    with pytest.raises(ValueError):
        correct_by_index([1], [1], tolerance=-1)


def test_correct_by_distance_in_metres():
    ok = correct_by_distance([[0, 0], [3, 4], [np.nan, 0]], [[0, 1], [0, 0], [0, 0]], tolerance_m=4.9)
    assert ok.tolist() == [True, False, False]


def test_summary_and_validation():
    s = Summary.of([0.9, 0.1], [True, False])
    assert (s.recall_at_100p, s.recall_at_1, s.queries) == (0.5, 0.5, 2)
    with pytest.raises(ValueError, match="NaN"):
        precision_recall([np.nan], [True])
    with pytest.raises(ValueError, match="1-D"):
        precision_recall([1.0, 2.0], [True])
