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
``runner/scoring.py``.

A run's candidates counted once per query frame of its own, templates placed by their stamps,
frames lost before the matcher reported, never a wrong figure (pure numpy, no ROS).
"""

from __future__ import annotations

import numpy as np
import pytest
from salience_ros.runner.scoring import (
    assign_candidates,
    Frames,
    place_templates,
    report_lines,
    score_run,
)

#: 10 reference frames at x = 0..9 m (stamps 100..109), 10 query frames at the same places (stamps
#: 200..209).
STAMPS = np.r_[np.arange(100, 110), np.arange(200, 210)]
POSITIONS = np.c_[np.r_[np.arange(10.0), np.arange(10.0)], np.zeros(20), np.zeros(20)]
FRAMES = Frames(STAMPS, POSITIONS)


def _score(
    candidate_stamps, matches, *, template_stamps=STAMPS[:10], accepted=(), frames=FRAMES, **kw
):
    return score_run(
        candidate_stamps=candidate_stamps,
        matches=matches,
        scores=np.ones(len(matches)),
        accepted_stamps=list(accepted),
        frames=frames,
        reference_frames=10,
        template_stamps=None if template_stamps is None else np.asarray(template_stamps),
        template_learning=kw.pop('template_learning', False),
        tolerance_m=0.5,
        **kw,
    )


def test_templates_are_placed_in_replay_order_also_when_a_bag_is_played_twice():
    twice = np.r_[np.arange(5), np.arange(5)]  # the same bag as reference and query
    assert place_templates([0, 1, 3, 4, 0], twice).tolist() == [
        0,
        1,
        3,
        4,
        5,
    ]  # frame 2 lost: query 0 stored
    assert place_templates([0, 1, 77], twice).tolist() == [0, 1, -1]  # a stamp of no frame


def test_candidates_count_once_per_query_frame_and_foreign_ones_never():
    queries = np.array([5, 6, 6, 7])
    assert assign_candidates([5, 5, 6, 6, 6, 9, 7], queries).tolist() == [0, -1, 1, 2, -1, -1, 3]
    assert assign_candidates([5, 7], queries, skip=[0]).tolist() == [-1, 3]


def test_a_full_run_is_scored_by_position():
    result = _score(STAMPS[10:], np.arange(10))
    assert (
        result.answered,
        result.queries,
        result.foreign,
        result.reference_lost,
        result.absorbed,
    ) == (10, 10, 0, 0, 0)
    assert result.summary.recall_at_1 == 1.0 and report_lines(result, reference_frames=10) == []
    assert result.highest_wrong is None  # nothing cuts recall@100%P short


def test_another_graphs_candidates_are_not_counted_nor_scored():
    # two graphs on one domain: every query answered twice, and candidates with stamps of other
    # bags
    stamps = np.r_[STAMPS[10:], STAMPS[10:], np.arange(900, 920)]
    matches = np.r_[np.arange(10), np.zeros(10, int), np.zeros(20, int)]
    result = _score(stamps, matches, accepted=stamps)
    assert (result.answered, result.accepted, result.foreign) == (10, 10, 30)
    assert result.summary.recall_at_1 == 1.0  # the first answer of each frame, its own graph's
    assert any(
        '30 candidates answer no query frame of this run' in line
        for line in report_lines(result, reference_frames=10)
    )


def test_reference_frames_lost_before_the_matcher_are_reported_and_never_score():
    # frames 3 and 7 of the reference pass never reached the matcher: it stored query frames 0 and
    # 1
    templates = np.r_[STAMPS[[0, 1, 2, 4, 5, 6, 8, 9]], STAMPS[[10, 11]]]
    # each query answered by the template at its place; queries 2, 3 matched to the absorbed
    # templates 8, 9
    matches = [
        -1,
        -1,
        8,
        9,
        3,
        4,
        5,
        1,
        6,
        7,
    ]  # template index per query frame 0..9 (0, 1 unanswered)
    result = _score(STAMPS[12:], matches[2:], template_stamps=templates)
    assert (result.reference_lost, result.absorbed, result.answered, result.templates) == (
        2,
        2,
        8,
        10,
    )
    assert result.query_indices.tolist() == list(range(2, 10))
    # correct: queries 4, 5, 6 (templates 3, 4, 5 = frames 4, 5, 6), 8, 9 (frames 8, 9); query 7 ->
    # frame 1: wrong; queries 2, 3 -> the query frames 0 and 1 (same places but the query pass):
    # never correct; positives: the 8 query places with a reference template within 0.5 m (not 3
    # and 7)
    assert result.summary.recall_at_1 == pytest.approx(5 / 8)
    lines = report_lines(result, reference_frames=10)
    assert lines[0].startswith(
        '2 reference frames were lost before the matcher (templates: 8 of 10, plus 2 query'
    )
    assert '2 query frames became templates' in lines[1]


def test_with_template_learning_fewer_templates_are_not_called_lost():
    result = _score(
        STAMPS[10:], np.zeros(10, int), template_stamps=STAMPS[:10:3], template_learning=True
    )
    assert result.reference_lost is None and result.absorbed == 0
    assert report_lines(result, reference_frames=10) == [
        'templates: 4 of 10 reference frames (template learning keeps only novel frames)'
    ]


def test_no_answer_no_template_file_no_ground_truth_each_say_why():
    assert _score([], []).why_unscored == 'no query frame was answered: nothing to score'
    assert (
        'saved no templates'
        in _score(STAMPS[10:], np.arange(10), template_stamps=None).why_unscored
    )
    unknown = Frames(STAMPS, np.r_[POSITIONS[:10], np.full((10, 3), np.nan)])
    result = _score(STAMPS[10:], np.arange(10), frames=unknown)
    assert result.summary is None and 'no ground truth for the query frames' in result.why_unscored


def test_an_interrupted_run_is_scored_over_the_frames_up_to_its_last_answer():
    result = _score(STAMPS[10:14], np.arange(4), interrupted=True)
    assert (result.answered, result.scored_queries) == (4, 4) and result.summary.recall_at_1 == 1.0
    # the 6 query frames after the last answer were not reached: none of them counts as lost
    assert (result.unreached, result.lost) == (6, 0)
    # query frame 12 lost on the way, 13 the last answered: 1 lost, 6 not reached
    gap = _score(STAMPS[[10, 11, 13]], np.array([0, 1, 3]), interrupted=True)
    assert (gap.answered, gap.lost, gap.unreached, gap.scored_queries) == (3, 1, 6, 4)
    # the same answers in a run that ended normally: all 7 without an answer were lost
    assert (_score(STAMPS[[10, 11, 13]], np.array([0, 1, 3])).lost, gap.queries) == (7, 10)


def test_a_run_interrupted_in_its_reference_pass_calls_only_gaps_lost():
    # stopped after reference frame 6: frames 7..9 were never played, frame 2 was lost on the way
    templates = STAMPS[[0, 1, 3, 4, 5, 6]]
    result = _score([], [], template_stamps=templates, interrupted=True)
    assert (result.reference_lost, result.reference_played, result.answered) == (1, 7, 0)
    assert report_lines(result, reference_frames=10)[0] == (
        '1 reference frames were lost before the matcher (templates: 6 of 7 played of 10)'
    )
    # not interrupted, the same templates: all 4 missing reference frames were lost
    assert _score([], [], template_stamps=templates).reference_lost == 4


def test_in_map_mode_the_query_pass_is_scored_and_the_first_passs_answers_only_counted():
    # every frame became a template; the first pass's frames 5..9 were matched too (to 0..4, a
    # false loop closure each, 2 accepted), then each query frame at its place
    first = STAMPS[5:10]
    candidates = np.r_[first, STAMPS[10:]]
    matches = np.r_[np.arange(5), np.arange(10)]
    result = _score(
        candidates, matches, template_stamps=STAMPS, accepted=first[:2], map_mode=True
    )
    assert (result.answered, result.queries, result.foreign, result.absorbed) == (10, 10, 0, 0)
    assert (result.first_pass, result.first_pass_accepted, result.reference_lost) == (5, 2, 0)
    assert result.summary.recall_at_1 == 1.0  # the query pass only
    assert 'map mode: 5 reference frames matched against the map as it grew, 2 accepted' in (
        report_lines(result, reference_frames=10)[0]
    )
    # a match to a query frame's own pass is never right, though it is a template
    wrong = _score(STAMPS[10:], np.r_[np.arange(10, 20)], template_stamps=STAMPS, map_mode=True)
    assert wrong.summary.recall_at_1 == 0.0


def test_the_highest_scoring_wrong_match_is_named_with_where_it_went():
    # localise mode: query 3 matched to reference frame 7 (7 m off) above every other wrong one
    scores = np.r_[0.9, 0.8, 0.7, 0.95, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
    matches = np.r_[0, 1, 2, 7, 4, 5, 6, 7, 8, 0]  # query 9 -> 0 is wrong too, but scores 0.1
    result = score_run(
        candidate_stamps=STAMPS[10:], matches=matches, scores=scores, accepted_stamps=[],
        frames=FRAMES, reference_frames=10, template_stamps=STAMPS[:10],
        template_learning=False, tolerance_m=0.5,
    )
    assert vars(result.highest_wrong) == {
        'query': 3, 'template': 7, 'reference_frame': 7, 'own_frame': -1, 'score': 0.95}
    assert result.highest_wrong.text() == (
        'highest-scoring wrong match (recall@100%P counts the correct ones above it): query 3 -> '
        'template 7 (reference frame 7), score 0.950'
    )
    assert result.summary.recall_at_100p == 0.0  # above every correct one
    # map mode: query 9 matched to the query pass's own frame 2
    own = score_run(
        candidate_stamps=STAMPS[10:], matches=np.r_[np.arange(9), 12],
        scores=np.r_[np.ones(9), 0.5], accepted_stamps=[], frames=FRAMES, reference_frames=10,
        template_stamps=STAMPS, template_learning=False, tolerance_m=0.5, map_mode=True,
    )
    assert (own.highest_wrong.reference_frame, own.highest_wrong.own_frame) == (-1, 2)
    assert "(the query pass's own frame 2, 7 frames back), score 0.500" in own.highest_wrong.text()
    assert own.summary.recall_at_100p == 0.9
