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
from salience_ros.core.regions import paper_mask, PAPER_MASKS, RegionGrid, validate_mask


def test_grid_labels_cover_frame_row_major():
    grid = RegionGrid(16, 48)
    assert grid.size == 18
    assert grid.labels.shape == (16, 48)
    assert grid.labels[0, 0] == 0 and grid.labels[0, -1] == 5 and grid.labels[-1, -1] == 17
    assert grid.pixel_counts.sum() == 16 * 48
    assert grid.pixel_counts.max() - grid.pixel_counts.min() <= 48 + 8  # at most a row/col apart


def test_region_slices_match_labels():
    grid = RegionGrid(32, 64)
    rows, cols = grid.region_slices(7)
    assert np.all(grid.labels[rows, cols] == 7)


def test_expand_gives_per_pixel_weights():
    grid = RegionGrid(6, 6, rows=2, cols=3)
    weights = grid.expand([1, 2, 3, 4, 5, 6])
    assert weights.shape == (6, 6)
    assert weights[0, 0] == 1 and weights[5, 5] == 6 and weights.dtype == np.float32


@pytest.mark.parametrize(
    'mask, reason',
    [
        ([1.0] * 17, '17 weights, expected 18'),
        ([1.0] * 17 + [np.nan], 'NaN'),
        ([1.0] * 17 + [np.inf], 'infinite'),
        ([1.0] * 17 + [-0.5], '>= 0'),
        ([0.0] * 18, 'all zero'),
        (['a'] * 18, 'numbers'),
    ],
)
def test_invalid_masks_are_rejected_with_reason(mask, reason):
    with pytest.raises(ValueError, match=reason):
        validate_mask(mask, regions=18)


def test_grid_rejects_bad_shapes():
    with pytest.raises(ValueError):
        RegionGrid(2, 10, rows=3)
    with pytest.raises(ValueError):
        RegionGrid(16, 48, rows=0)


def test_paper_masks_from_ranking():
    learned = np.array([0.2, 1.0, 0.5, 0.0, 0.4, 0.6])
    masks = {name: paper_mask(name, learned) for name in PAPER_MASKS}
    assert masks['uniform'].tolist() == [1] * 6
    assert np.allclose(masks['ucs'], learned)
    assert np.allclose(masks['inverse_ucs'], 1.0 - learned)
    assert masks['binary_inverse_ucs'].tolist() == [1, 0, 1, 1, 1, 1]
    assert masks['top_region'].tolist() == [0, 1, 0, 0, 0, 0]
    assert masks['worst_region'].tolist() == [0, 0, 0, 1, 0, 0]
    with pytest.raises(ValueError, match='uniform'):
        paper_mask('inverse_ucs', np.ones(6))
    with pytest.raises(ValueError, match='unknown mask'):
        paper_mask('best', learned)
