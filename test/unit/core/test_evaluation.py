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

import numpy as np
import pytest
from salience_ros.core.evaluation import (
    answered,
    correct_by_distance,
    correct_by_index,
    count_positives,
    evaluate,
    Evaluation,
    judge_by_position,
    pr_auc,
    precision_recall,
    recall_at_1,
    recall_at_full_precision,
    summarise,
    Summary,
    threshold_at_full_precision,
)
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import SeqSLAMOptions
from support.images import place_images, processed, revisit
from support.paths import needs_shared_data, shared_data

NAN = float('nan')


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
    ok = correct_by_distance(
        [[0, 0], [3, 4], [np.nan, 0]], [[0, 1], [0, 0], [0, 0]], tolerance_m=4.9
    )
    assert ok.tolist() == [True, False, False]


def test_summary_and_validation():
    s = Summary.of([0.9, 0.1], [True, False])
    assert (s.recall_at_100p, s.recall_at_1, s.queries) == (0.5, 0.5, 2)
    with pytest.raises(ValueError, match='1-D'):
        precision_recall([1.0, 2.0], [True])
    with pytest.raises(ValueError, match='differ in shape'):
        recall_at_1([True], scores=[1.0, 2.0])


# -- a NaN score (a partial sequence, fewer than ds frames) is no answer: issue 12, item 11
# ----------


def test_nan_scores_are_never_accepted_and_miss_at_recall_1_hand_computed():
    # queries: 0.9 right, NaN right (a partial sequence whose best guess is right), 0.7 wrong,
    # 0.6 right, NaN wrong; 5 positives. Ranked over the answered ones: 0.9 T, 0.7 F, 0.6 T.
    scores, correct = [0.9, NAN, 0.7, 0.6, NAN], [True, True, False, True, False]
    assert answered(scores).tolist() == [True, False, True, True, False]
    curve = precision_recall(scores, correct)
    assert np.allclose(curve.thresholds, [0.9, 0.7, 0.6])
    assert np.allclose(curve.precision, [1, 1 / 2, 2 / 3])
    assert np.allclose(curve.recall, [0.2, 0.2, 0.4])  # the NaN queries stay in the denominator
    assert recall_at_full_precision(curve) == pytest.approx(0.2)
    assert pr_auc(curve) == pytest.approx(0.2 * 1 + 0.0 * 0.5 + 0.2 * 2 / 3)  # 0.3333
    assert recall_at_1(correct, scores=scores) == pytest.approx(
        2 / 5
    )  # the NaN right guess is a miss
    assert recall_at_1(correct) == pytest.approx(3 / 5)  # (without scores: every candidate counts)
    s = Summary.of(scores, correct)
    assert (s.recall_at_100p, s.auc, s.recall_at_1, s.queries) == pytest.approx(
        (0.2, 0.2 + 0.4 / 3, 0.4, 5)
    )
    nothing = Summary.of([NAN, NAN], [True, True])  # no answer at all: every figure 0
    assert (nothing.recall_at_100p, nothing.auc, nothing.recall_at_1, nothing.queries) == (
        0.0,
        0.0,
        0.0,
        2,
    )
    assert np.isinf(threshold_at_full_precision(precision_recall([NAN], [True])))
    assert (
        Summary.of([np.inf, NAN], [True, True]).recall_at_1 == 0.5
    )  # inf is a score (nothing outside)


def test_an_evaluation_scores_a_partial_match_as_no_answer():
    # matches 0, 1, 9, 3, 4 against truth 0..4 at tolerance 0: right, right, wrong, right, right;
    # queries 1 and 4 partial (NaN). Ranked: 0.9 T, 0.7 F, 0.6 T: as above, recall@1 = 2 / 5.
    ev = Evaluation.scored(
        np.array([0, 1, 9, 3, 4]),
        np.array([0.9, NAN, 0.7, 0.6, NAN]),
        np.arange(5),
        tolerance=0,
        ms_per_frame=1.0,
    )
    assert ev.correct.tolist() == [
        True,
        True,
        False,
        True,
        True,
    ]  # the best guess is judged as it is
    assert ev.summary.recall_at_100p == pytest.approx(0.2)
    assert ev.summary.auc == pytest.approx(0.2 + 0.4 / 3)
    assert ev.summary.recall_at_1 == pytest.approx(0.4) and ev.summary.queries == 5
    wide = ev.at_tolerance(
        7
    ).summary  # query 2 (9 for 2) is right within 7: 0.9, 0.7, 0.6 all right
    assert (wide.recall_at_100p, wide.recall_at_1) == pytest.approx(
        (0.6, 0.6)
    )  # 1 and 4 are still misses


# -- scoring a run over DDS by position, the offline pipeline
# ----------------------------------------


def test_count_positives_in_metres():
    reference = np.array([[0.0, 0.0], [10.0, 0.0], [np.nan, np.nan]])
    queries = np.array([[1.0, 0.0], [5.0, 0.0], [10.0, 4.0], [np.nan, 0.0], [30.0, 0.0]])
    assert count_positives(reference, queries, tolerance_m=4.5) == 2
    assert count_positives(reference, queries, tolerance_m=5.0) == 3
    with pytest.raises(ValueError, match='tolerance_m'):
        count_positives(reference, queries, tolerance_m=-1)
    with pytest.raises(ValueError, match=r'\(m, d\) and \(n, d\)'):
        count_positives(reference, queries[:, :1], tolerance_m=1)


def _evaluate_by_position(**candidates):
    judged = judge_by_position(**candidates)
    return None if judged is None else summarise(
        candidates['scores'], judged[0], positives=judged[1])


def test_candidates_are_judged_by_position_pairing_them_with_frames_by_stamp():
    # 4 reference frames at x = 0, 10, 20, 30 m, then 4 query frames at the same places (+1 m)
    stamps = np.arange(8) * 100
    positions = np.c_[np.r_[0, 10, 20, 30, 1, 11, 21, 31], np.zeros(8), np.zeros(8)].astype(float)
    # candidates of queries 6, 4, 5 (arrival order), and one of an unknown stamp
    summary, curve = _evaluate_by_position(
        matches=[2, 0, 3, 1],
        scores=[0.9, 0.8, 0.7, 0.6],
        query_stamps_ns=[600, 400, 500, 999],
        frame_stamps_ns=stamps,
        frame_positions=positions,
        reference_frames=4,
        tolerance_m=2.0,
    )
    # correct: query 6 -> template 2, query 4 -> template 0; query 5 -> 3 is 19 m off; 4 positives
    assert curve.recall.tolist() == [0.25, 0.5, 0.5, 0.5]
    assert (summary.recall_at_100p, summary.recall_at_1, summary.queries) == (0.5, 0.5, 4)
    # the same with query 4's candidate partial (NaN): never accepted, a miss for recall@1
    summary, curve = _evaluate_by_position(
        matches=[2, 0, 3, 1],
        scores=[0.9, NAN, 0.7, 0.6],
        query_stamps_ns=[600, 400, 500, 999],
        frame_stamps_ns=stamps,
        frame_positions=positions,
        reference_frames=4,
        tolerance_m=2.0,
    )
    assert curve.recall.tolist() == [0.25, 0.25, 0.25] and curve.precision.tolist() == [
        1.0,
        0.5,
        1 / 3,
    ]
    assert (summary.recall_at_100p, summary.recall_at_1, summary.queries) == (0.25, 0.25, 4)
    nowhere = np.full((8, 3), np.nan)
    assert (
        _evaluate_by_position(
            matches=[1],
            scores=[1.0],
            query_stamps_ns=[400],
            frame_stamps_ns=stamps,
            frame_positions=nowhere,
            reference_frames=4,
            tolerance_m=2.0,
        )
        is None
    )
    with pytest.raises(ValueError, match='reference_frames must be in 0..8'):
        _evaluate_by_position(
            matches=[1],
            scores=[1.0],
            query_stamps_ns=[400],
            frame_stamps_ns=stamps,
            frame_positions=positions,
            reference_frames=9,
            tolerance_m=2.0,
        )
    with pytest.raises(ValueError, match='1-D of one length'):
        _evaluate_by_position(
            matches=[1, 2],
            scores=[1.0],
            query_stamps_ns=[400],
            frame_stamps_ns=stamps,
            frame_positions=positions,
            reference_frames=4,
            tolerance_m=2.0,
        )


def test_offline_evaluation_of_revisited_places():
    grid = RegionGrid(32, 64)
    templates = processed(place_images(40, seed=5))
    queries = processed(revisit(place_images(40, seed=5), seed=6))
    calls = []
    ev = evaluate(
        templates,
        queries,
        grid=grid,
        options=SeqSLAMOptions(ds=5),
        progress=lambda: calls.append(1),
    )
    assert len(calls) == 40 and ev.difference_matrix.shape == (40, 40)
    assert np.isnan(ev.scores[:4]).all() and np.all(
        ev.scores[4:] >= 0
    )  # the first ds - 1: partial
    assert ev.summary.recall_at_1 == np.sum(ev.correct[4:]) / 40 > 0.85
    assert ev.figures()['frames'] == 40 and ev.at_tolerance(0).tolerance == 0
    assert threshold_at_full_precision(ev.curve) <= np.nanmax(ev.scores)
    with pytest.raises(ValueError, match='one template index per query'):
        evaluate(templates, queries, grid=grid, options=SeqSLAMOptions(ds=5), truth=[0, 1])


@needs_shared_data('nordland/summer', 'nordland/winter')
def test_the_start_up_on_the_second_half_of_nordland_accepts_no_partial_match():
    # The case: the second half of the shared split alone (frames 1200-2399, as
    # `experiment` tests), shipped defaults. Queries 3 and 4 matched wrong places with scores 0.36
    # and 0.45, above match_threshold 0.3: the run's highest-scoring wrong matches, accepted.
    from salience_ros.commands.options import read_folder
    from salience_ros.io import parameters

    camera, seqslam = (
        parameters.default_parameters('camera_node'),
        parameters.default_parameters('seqslam_node'),
    )
    pre = parameters.preprocess_options(camera)
    options, threshold = (
        parameters.seqslam_options(seqslam, width=pre.width),
        float(seqslam['match_threshold']),
    )
    nordland = shared_data('nordland')
    templates, queries = (
        read_folder(nordland / season, options=pre, progress=False)[1200:2400]
        for season in ('summer', 'winter')
    )
    ev = evaluate(
        templates,
        queries,
        grid=RegionGrid(pre.height, pre.width),
        options=options,
        keep_matrix=False,
    )
    assert options.ds == 20 and threshold == 0.3
    assert np.isnan(ev.scores[:19]).all() and not np.isnan(ev.scores[19:]).any()
    assert (
        not ev.correct[3] and not ev.correct[4]
    )  # still the (wrong) best guesses, but not accepted
    accepted = ev.scores >= threshold
    assert not accepted[:19].any() and np.all(
        ev.correct[accepted]
    )  # every accepted match is right
    assert np.nanmax(ev.scores[~ev.correct]) < threshold
    assert ev.summary.recall_at_100p > 0.85  # 0.753 when the two start-up matches were accepted
