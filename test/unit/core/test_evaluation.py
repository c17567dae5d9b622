import numpy as np
import pytest

from support.images import place_images, processed, revisit
from salience_ros.core.evaluation import (Summary, correct_by_distance, correct_by_index, count_positives, evaluate,
                                          evaluate_by_position, pr_auc, precision_recall, recall_at_1,
                                          recall_at_full_precision, threshold_at_full_precision)
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import SeqSLAMOptions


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


# -- scoring a run over DDS by position, the offline pipeline ----------------------------------------

def test_count_positives_in_metres():
    reference = np.array([[0.0, 0.0], [10.0, 0.0], [np.nan, np.nan]])
    queries = np.array([[1.0, 0.0], [5.0, 0.0], [10.0, 4.0], [np.nan, 0.0], [30.0, 0.0]])
    assert count_positives(reference, queries, tolerance_m=4.5) == 2
    assert count_positives(reference, queries, tolerance_m=5.0) == 3
    with pytest.raises(ValueError, match="tolerance_m"):
        count_positives(reference, queries, tolerance_m=-1)
    with pytest.raises(ValueError, match=r"\(m, d\) and \(n, d\)"):
        count_positives(reference, queries[:, :1], tolerance_m=1)


def test_evaluate_by_position_pairs_candidates_with_frames_by_stamp():
    # 4 reference frames at x = 0, 10, 20, 30 m, then 4 query frames at the same places (+1 m)
    stamps = np.arange(8) * 100
    positions = np.c_[np.r_[0, 10, 20, 30, 1, 11, 21, 31], np.zeros(8), np.zeros(8)].astype(float)
    # candidates of queries 6, 4, 5 (arrival order), and one of an unknown stamp
    summary, curve = evaluate_by_position(matches=[2, 0, 3, 1], scores=[0.9, 0.8, 0.7, 0.6],
                                          query_stamps_ns=[600, 400, 500, 999], frame_stamps_ns=stamps,
                                          frame_positions=positions, reference_frames=4, tolerance_m=2.0)
    # correct: query 6 -> template 2, query 4 -> template 0; query 5 -> 3 is 19 m off; 4 positives
    assert curve.recall.tolist() == [0.25, 0.5, 0.5, 0.5]
    assert (summary.recall_at_100p, summary.recall_at_1, summary.queries) == (0.5, 0.5, 4)
    nowhere = np.full((8, 3), np.nan)
    assert evaluate_by_position(matches=[1], scores=[1.0], query_stamps_ns=[400], frame_stamps_ns=stamps,
                                frame_positions=nowhere, reference_frames=4, tolerance_m=2.0) is None
    with pytest.raises(ValueError, match="reference_frames must be in 0..8"):
        evaluate_by_position(matches=[1], scores=[1.0], query_stamps_ns=[400], frame_stamps_ns=stamps,
                             frame_positions=positions, reference_frames=9, tolerance_m=2.0)
    with pytest.raises(ValueError, match="1-D of one length"):
        evaluate_by_position(matches=[1, 2], scores=[1.0], query_stamps_ns=[400], frame_stamps_ns=stamps,
                             frame_positions=positions, reference_frames=4, tolerance_m=2.0)


def test_offline_evaluation_of_revisited_places():
    grid = RegionGrid(32, 64)
    templates = processed(place_images(40, seed=5))
    queries = processed(revisit(place_images(40, seed=5), seed=6))
    calls = []
    ev = evaluate(templates, queries, grid=grid, options=SeqSLAMOptions(ds=5), progress=lambda: calls.append(1))
    assert len(calls) == 40 and ev.difference_matrix.shape == (40, 40) and ev.summary.recall_at_1 > 0.9
    assert ev.figures()["frames"] == 40 and ev.at_tolerance(0).tolerance == 0
    assert threshold_at_full_precision(ev.curve) <= ev.scores.max()
    with pytest.raises(ValueError, match="one template index per query"):
        evaluate(templates, queries, grid=grid, options=SeqSLAMOptions(ds=5), truth=[0, 1])
