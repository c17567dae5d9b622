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

"""The matcher's confident loop closures as supervision."""

import numpy as np
import pytest
from salience_ros.core.loop_closure import (
    closure_score,
    ConfidenceWindow,
    confident_matches,
    CONTRADICTION_COST,
    ISOLATION_COST,
    pseudo_places,
    short_loops_rejected,
)


def _route(count=60, speed=1.0):
    matches = np.round(10 + speed * np.arange(count)).astype(int)
    scores = np.full(count, 0.6)
    scores[:19] = np.nan  # partial sequences: never accepted
    return matches, scores


def test_a_straight_run_of_accepted_matches_is_confident_but_its_ends():
    matches, scores = _route()
    confident = confident_matches(matches, scores, threshold=0.3, neighbours=5)
    assert not confident[:24].any()  # partial, or a partial neighbour
    assert confident[24:55].all() and not confident[55:].any()  # the last 5 lack later neighbours


def test_a_lone_wrong_match_and_its_neighbours_lose_confidence_but_the_run_goes_on():
    matches, scores = _route()
    matches[40] = 3  # a wrong match inside the run
    confident = confident_matches(matches, scores, threshold=0.3, neighbours=5)
    assert not confident[40]
    assert not confident[35:46].any()  # its neighbours' lines go through it
    assert confident[24:35].all() and confident[46:55].all()
    # a weak score breaks the run the same way, and speeds outside the matcher's range are refused
    scores[30] = 0.1
    assert not confident_matches(matches, scores, threshold=0.3)[25:36].any()
    fast = confident_matches(*_route(speed=2.0), threshold=0.3, speeds=(0.8, 1.25))
    assert not fast.any()
    assert confident_matches(*_route(speed=2.0), threshold=0.3, speeds=(0.5, 2.0))[30]


def test_pseudo_places_are_the_confident_matches_places():
    matches = np.array([0, 1, 2, 5])
    confident = np.array([True, False, True, True])
    places = np.array([100, 101, 102, 103, 104, 105])
    assert pseudo_places(matches, confident, places).tolist() == [100, -1, 102, 105]
    with pytest.raises(ValueError, match='names no template'):
        pseudo_places(np.array([9]), np.array([True]), places)
    with pytest.raises(ValueError, match='one per query'):
        confident_matches(np.zeros(3), np.zeros(4), threshold=0.3)


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_the_online_window_decides_every_query_as_the_offline_rule_does(seed):
    rng = np.random.default_rng(seed)
    matches, scores = _route(count=120)
    wrong = rng.choice(np.arange(20, 120), size=12, replace=False)
    matches[wrong] = rng.integers(0, 200, size=wrong.size)  # lone wrong matches
    scores[rng.choice(np.arange(20, 120), size=6, replace=False)] = 0.1  # weak ones
    offline = confident_matches(matches, scores, threshold=0.3, neighbours=4)
    window = ConfidenceWindow(threshold=0.3, neighbours=4)
    decided = {}
    for query, (template, score) in enumerate(zip(matches, scores)):
        decided.update(window.add(query, template, score, query=query))
    assert len(decided) == 120 - 4  # the last 4 wait for their neighbours
    decided.update(window.flush())
    assert sorted(decided) == list(range(120))
    assert [decided[q] is not None for q in range(120)] == offline.tolist()
    assert all(decided[q] in (None, matches[q]) for q in range(120))


def test_a_break_in_the_query_indices_starts_the_window_again():
    matches, scores = _route(count=60)
    window = ConfidenceWindow(threshold=0.3, neighbours=5)
    decided = {}
    for query in range(40):
        decided.update(window.add(query, matches[query], scores[query], query=query))
    assert decided[30] == matches[30] and 35 not in decided
    # queries 40..44 were lost: 35..39 can never have their later neighbours
    for query in range(45, 60):
        decided.update(window.add(query, matches[query], scores[query], query=query))
    assert [decided[q] for q in range(35, 40)] == [None] * 5
    assert all(decided[q] is None for q in range(45, 50))  # the new run's first 5
    assert decided[50] == matches[50] and 55 not in decided
    with pytest.raises(ValueError, match='neighbours'):
        ConfidenceWindow(threshold=0.3, neighbours=0)


def test_the_closure_score_counts_new_and_agreeing_closures_and_charges_contradictions():
    matches, scores = _route(count=60)  # confident at 24..54
    labels = np.full(60, np.nan)
    labels[24:40] = matches[24:40]  # the mask in force's own closures: agree
    labels[41] = matches[41] + 10  # the mask in force put frame 41 elsewhere: a contradiction
    figures = closure_score(
        [(matches, scores)],
        [labels],
        template_places=np.arange(200),
        threshold=0.3,
        tolerance=2,
    )
    assert (figures.confident, figures.contradicted, figures.isolated) == (30, 1, 0)
    assert figures.objective == pytest.approx((30 - CONTRADICTION_COST) / 60)
    assert figures.text() == '30/60 confident loop closures, 1 contradicting, 0 isolated'
    # a false match amid full sequences: it and its neighbours lose confidence, it is isolated
    wrong = matches.copy()
    wrong[45] = 150
    figures = closure_score(
        [(wrong, scores)], [labels], template_places=np.arange(200), threshold=0.3, tolerance=2
    )
    assert (figures.confident, figures.contradicted, figures.isolated) == (20, 0, 11)  # 40..50
    assert figures.objective == pytest.approx((20 - ISOLATION_COST * 11) / 60)
    # the labels' own matches score what they found, no more: a blend must find more to win
    own = closure_score(
        [(matches, scores)],
        [np.where(np.isnan(labels), np.nan, matches)],
        template_places=np.arange(200),
        threshold=0.3,
        tolerance=2,
    )
    assert (own.confident, own.contradicted) == (31, 0)
    with pytest.raises(ValueError, match='one per frame'):
        closure_score(
            [(matches, scores)],
            [labels[:10]],
            template_places=np.arange(200),
            threshold=0.3,
            tolerance=2,
        )


def test_the_closure_score_counts_no_match_closing_a_loop_shorter_than_min_loop():
    matches, scores = _route(count=60)  # confident at 24..54 with 5 neighbours
    own = np.arange(60) + 200  # each query's own template index (map mode): loops 190 .. 141
    options = {'template_places': np.arange(300), 'threshold': 0.3, 'tolerance': 2}
    unlabelled = [np.full(60, np.nan)]
    every = closure_score([(matches, scores)], unlabelled, **options)
    assert every.confident == 31
    long_enough = closure_score(
        [(matches, scores)], unlabelled, query_templates=[own], min_loop=141, **options
    )
    assert long_enough == every
    # one short loop in the run: not accepted, so no line through it is confident; it is not
    # isolated itself, its 10 accepted neighbours are
    own[40] = matches[40] + 50
    short = closure_score(
        [(matches, scores)], unlabelled, query_templates=[own], min_loop=100, **options
    )
    assert (short.confident, short.isolated) == (31 - 11, 10)
    none = closure_score(
        [(matches, scores)], unlabelled, query_templates=[own], min_loop=250, **options
    )
    assert (none.confident, none.isolated) == (0, 0)
    assert short_loops_rejected([0.5, 0.6], None, min_loop=10).tolist() == [0.5, 0.6]
    assert short_loops_rejected([0.5, 0.6], [5, 20], min_loop=10).tolist() == [-np.inf, 0.6]
    with pytest.raises(ValueError, match='min_loop'):
        short_loops_rejected([0.5], [3], min_loop=-1)
    with pytest.raises(ValueError, match='loops must be one per match'):
        short_loops_rejected([0.5, 0.6], [3], min_loop=1)
    with pytest.raises(ValueError, match='query templates'):
        closure_score([(matches, scores)], unlabelled, query_templates=[], **options)
