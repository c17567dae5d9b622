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

import dataclasses

import numpy as np
import pytest
from salience_ros.core.evaluation import Summary
from salience_ros.core.guard import choose_mask, GuardDecision
from salience_ros.core.loop_closure import ClosureScore
from salience_ros.core.placement import check_placement, placement_controls


def test_placement_controls_are_the_same_weights_on_other_regions():
    weights = np.linspace(0.1, 1.0, 18).astype(np.float32)
    controls = placement_controls(weights, 5, rng=np.random.default_rng(3))
    assert len(controls) == 5
    for control in controls:
        assert np.array_equal(np.sort(control), np.sort(weights))  # the same values, the spread
        assert not np.array_equal(control, weights)  # placed elsewhere
    again = placement_controls(weights, 5, rng=np.random.default_rng(3))
    assert all(np.array_equal(a, b) for a, b in zip(controls, again))  # seeded: reproducible
    assert placement_controls(weights, 0, rng=np.random.default_rng(0)) == []
    flat = placement_controls(np.ones(18), 2, rng=np.random.default_rng(0))
    assert all(np.array_equal(c, np.ones(18)) for c in flat)  # nothing to move: itself


@pytest.mark.parametrize('count', [-1, 1.5, True, 'two'])
def test_placement_controls_refuse_a_count_that_is_not_a_whole_number(count):
    with pytest.raises((ValueError, TypeError)):
        placement_controls(np.linspace(0.1, 1, 18), count, rng=np.random.default_rng(0))


def _pushed(confident: int) -> GuardDecision:
    """Return a push of blend 0.5 with ``confident`` closures over a mask in force with 10."""
    return GuardDecision(
        np.full(18, 0.5, np.float32), 0.5, ClosureScore(10, 0, 0, 50),
        ((0.5, ClosureScore(confident, 0, 0, 50)),), 'blend 0.5 wins', winner=0.5,
    )


def test_a_push_stands_only_when_it_beats_every_control_by_the_margin():
    base = np.ones(18)
    stands = check_placement(
        _pushed(16), [ClosureScore(11, 0, 0, 50), ClosureScore(15, 0, 0, 50)], base_mask=base,
        margin=0.005,
    )
    assert stands.changed and stands.alpha == 0.5 and len(stands.controls) == 2
    # one control finds as many closures: the placement of the weights did not win it
    kept = check_placement(
        _pushed(16), [ClosureScore(11, 0, 0, 50), ClosureScore(16, 0, 0, 50)], base_mask=base,
        margin=0.005,
    )
    assert not kept.changed and kept.kept == 'control' and np.array_equal(kept.mask, base)
    assert kept.winner == 0.5 and 'its weights on other regions do as well' in kept.reason
    assert '16/50 confident loop closures' in kept.reason and 'the best of 2' in kept.reason
    # a control with as many closures but more isolated matches scores lower: the push stands
    assert check_placement(
        _pushed(16), [ClosureScore(16, 0, 3, 50)], base_mask=base, margin=0.005
    ).changed
    # a push held to a step towards the winner: the winner's figures meet the controls
    step = dataclasses.replace(
        _pushed(16), alpha=0.25, tried=((0.25, ClosureScore(11, 0, 0, 50)),
                                        (0.5, ClosureScore(16, 0, 0, 50))),
    )
    held = check_placement(step, [ClosureScore(14, 0, 0, 50)], base_mask=base, margin=0.005)
    assert held.changed and held.alpha == 0.25


def test_no_push_or_no_controls_leave_the_decision_as_it_is():
    kept = choose_mask(np.linspace(0.1, 1, 18), lambda mask: Summary(0.5, 0.7, 0.8, 100))
    assert check_placement(kept, [Summary(0.9, 0.99, 0.99, 100)], base_mask=np.ones(18),
                           margin=0.005) is kept
    pushed = _pushed(16)
    assert check_placement(pushed, [], base_mask=np.ones(18), margin=0.005) is pushed
    with pytest.raises(ValueError, match='margin'):
        check_placement(pushed, [ClosureScore(1, 0, 0, 50)], base_mask=np.ones(18), margin=1.0)
