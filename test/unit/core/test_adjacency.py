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

"""AdjacencySalience: region salience from the order of the frames alone."""

from __future__ import annotations

import numpy as np
import pytest
from salience_ros.core.adjacency import AdjacencySalience


def _frame_differences(rng, *, far: int = 40, revisit: int = 0):
    """
    One frame's (adjacent, far) region differences on a route of three region kinds.

    Region 0 tells places apart (close to the adjacent frames, far from the others), region 1 is
    aliased (alike everywhere), region 2 changes from frame to frame (far from every frame).
    ``revisit`` far frames show the frame's own place again (region 0 close there too).
    """
    adjacent = np.column_stack([rng.uniform(0.1, 0.2, 2), rng.uniform(0.1, 0.2, 2),
                                rng.uniform(0.9, 1.0, 2)])
    others = np.column_stack([rng.uniform(0.8, 1.0, far), rng.uniform(0.1, 0.2, far),
                              rng.uniform(0.9, 1.0, far)])
    others[:revisit, 0] = rng.uniform(0.1, 0.2, revisit)
    return adjacent, others


def test_the_region_that_tells_places_apart_gets_the_weight():
    rng = np.random.default_rng(3)
    salience = AdjacencySalience(3)
    assert salience.weights().tolist() == [1.0, 1.0, 1.0]  # before two frames: uniform
    for _ in range(30):
        salience.add(*_frame_differences(rng))
    weights = salience.weights()
    assert salience.frames == 30 and weights.dtype == np.float32
    assert weights[0] == 1.0 and weights[1] < 0.1 and weights[2] < 0.1


def test_a_true_revisit_among_the_far_frames_does_not_take_the_weight_away():
    rng = np.random.default_rng(4)
    robust, least = AdjacencySalience(3), AdjacencySalience(3, quantile=0.0)
    for _ in range(30):
        frame = _frame_differences(rng, far=200, revisit=3)  # 3 templates of the place again
        robust.add(*frame)
        least.add(*frame)
    assert robust.weights()[0] == 1.0 and robust.weights()[1:].max() < 0.1
    # with the most alike far frame (the revisit) no region separates: uniform, nothing learned
    assert least.weights().tolist() == [1.0, 1.0, 1.0]


def test_bad_input_is_a_value_error_naming_it():
    salience = AdjacencySalience(3)
    with pytest.raises(ValueError, match=r'adjacent_differences must be \(frames >= 1, 3\)'):
        salience.add(np.ones((2, 4)), np.ones((5, 3)))
    with pytest.raises(ValueError, match=r'far_differences must be \(frames >= 1, 3\)'):
        salience.add(np.ones((2, 3)), np.ones((0, 3)))
    with pytest.raises(ValueError, match='far_differences must be finite'):
        salience.add(np.ones((2, 3)), np.full((5, 3), np.nan))
    with pytest.raises(ValueError, match='quantile'):
        AdjacencySalience(3, quantile=1.0)
    with pytest.raises(ValueError, match='regions'):
        AdjacencySalience(0)
    assert salience.frames == 0  # nothing was added


def test_a_map_mode_frame_is_split_into_the_two_before_it_and_the_frames_it_meets():
    rng = np.random.default_rng(5)
    by_frame, by_parts = AdjacencySalience(3), AdjacencySalience(3)
    differences = rng.uniform(0, 1, (20, 3))  # a query's differences to its 20 earlier frames
    assert by_frame.add_frame(differences[:12], exclude_recent=12) is None  # meets none
    assert by_frame.add_frame(differences[:1], exclude_recent=0) is None  # none beyond the 2
    gap = by_frame.add_frame(differences, exclude_recent=5)  # meets 0..14, adjacent 18, 19
    assert gap.tolist() == by_parts.add(differences[18:], differences[:15]).tolist()
    assert by_frame.frames == 1
