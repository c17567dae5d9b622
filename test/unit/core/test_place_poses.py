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

"""Template poses, the match pose's covariance and the match image (numpy only)."""

from __future__ import annotations

import numpy as np
import pytest
from salience_ros.core.match_image import GAP_PX, match_image, panel_scale
from salience_ros.core.place_poses import (
    match_covariance,
    sequence_spread,
    sequence_templates,
    TemplatePoses,
)
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import TemplateStore

IDENTITY = (0.0, 0.0, 0.0, 1.0)


def test_template_poses_keep_known_and_unknown_rows_in_order():
    poses = TemplatePoses()
    assert [poses.append() for _ in range(3)] == [0, 1, 2]
    poses.set(1, (1.0, 2.0, 3.0, *IDENTITY), 'map')
    assert poses.known.tolist() == [False, True, False]
    assert poses.pose(0) is None
    pose, frame = poses.pose(1)
    assert pose.tolist() == [1.0, 2.0, 3.0, *IDENTITY] and frame == 'map'
    again = TemplatePoses(poses.poses(), poses.frame_ids())
    assert again.known.tolist() == [False, True, False] and again.frame_ids() == ['', 'map', '']


@pytest.mark.parametrize(
    'pose, reason',
    [
        ((0.0,) * 7, 'unit quaternion'),
        ((np.nan,) + (0.0,) * 6, 'finite'),
        ((0.0,) * 3, '7 numbers'),
    ],
)
def test_a_bad_pose_is_refused_with_its_reason(pose, reason):
    poses = TemplatePoses()
    poses.append()
    with pytest.raises(ValueError, match=reason):
        poses.set(0, pose, 'map')
    assert poses.pose(0) is None


def test_sequence_templates_follow_the_path_back_and_stop_at_the_first():
    assert sequence_templates(10, velocity=1.0, frames=4).tolist() == [10, 9, 8, 7]
    assert sequence_templates(10, velocity=2.0, frames=3).tolist() == [10, 8, 6]
    assert sequence_templates(2, velocity=1.0, frames=5).tolist() == [2, 1, 0]


def test_spread_is_the_mean_step_and_the_covariance_follows_the_documented_formula():
    positions = [[0, 0, 0], [3, 4, 0], [np.nan] * 3, [6, 8, 0]]
    assert sequence_spread(positions) == pytest.approx(5.0)
    assert sequence_spread([[1, 1, 1]]) == 0.0
    covariance = match_covariance(score=0.5, spread=5.0, min_sigma_m=0.5)
    k = 1 + 1 / 0.5
    assert covariance.shape == (6, 6)
    assert np.allclose(np.diag(covariance), [(k * 5.0) ** 2] * 3 + [(k * 0.1) ** 2] * 3)
    assert np.count_nonzero(covariance - np.diag(np.diag(covariance))) == 0
    tight = match_covariance(score=float('inf'), spread=0.0, min_sigma_m=0.5)
    assert np.allclose(np.diag(tight)[:3], 0.25)
    with pytest.raises(ValueError, match='score'):
        match_covariance(score=float('nan'), spread=1.0, min_sigma_m=0.5)
    with pytest.raises(ValueError, match='min_sigma_m'):
        match_covariance(score=1.0, spread=1.0, min_sigma_m=0.0)


def test_the_store_gives_back_one_template_as_stored():
    grid = RegionGrid(32, 64)
    store = TemplateStore(grid)
    rng = np.random.default_rng(3)
    frames = rng.integers(0, 256, size=(3, 32, 64), dtype=np.uint8)
    for frame in frames:
        store.add_template(frame)
    assert np.array_equal(store.template(1), frames[1])
    with pytest.raises(ValueError, match='outside'):
        store.template(3)


def test_match_image_layout_panels_gap_tint_and_borders():
    grid = RegionGrid(32, 64)
    query = np.full((32, 64), 100, dtype=np.uint8)
    template = np.full((32, 64), 200, dtype=np.uint8)
    mask = np.ones(18)
    mask[0] = 0.0
    image = match_image(query, template, grid=grid, mask=mask)
    scale = panel_scale(64)
    assert scale == 4
    assert image.shape == (32 * scale, 2 * 64 * scale + GAP_PX, 3) and image.dtype == np.uint8
    assert (image[:, 64 * scale:64 * scale + GAP_PX] == 255).all()
    inside_zero = image[10, 10]  # region 0: weight 0, red tint
    inside_full = image[10, 64 * scale - 10]  # region 5: full weight, green tint
    assert inside_zero[0] > inside_zero[1] and inside_full[1] > inside_full[0]
    right = image[10, 64 * scale + GAP_PX + 50]
    assert right[1] > inside_full[1]  # the brighter template on the right
    column = (64 // 6 + 1) * scale  # a border column between regions 0 and 1 (rounded edges)
    assert any((image[5, c] == (255, 255, 0)).all() for c in range(column - scale, column + scale))
    with pytest.raises(ValueError, match='template'):
        match_image(query, template[:, :10], grid=grid, mask=mask)
