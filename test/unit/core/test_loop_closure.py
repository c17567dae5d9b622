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
from salience_ros.core.loop_closure import confident_matches, pseudo_places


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
