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

"""Camera windows of whole regions: enumeration, masks, rois and salience."""

import numpy as np
import pytest
from salience_ros.core.field_of_view import (
    region_windows,
    Window,
    window_roi,
    window_salience,
)
from salience_ros.core.regions import RegionGrid

GRID = RegionGrid(32, 64, rows=3, cols=6)


def test_every_rectangle_of_regions_once_and_none_over_the_limit():
    windows = region_windows(GRID)
    # rows: 3 + 2 + 1 spans, columns: 6 + 5 + ... + 1 = 21 spans
    assert len(windows) == 6 * 21 == len(set(windows))
    assert windows[-1] == Window(0, 0, 3, 6)
    small = region_windows(GRID, max_regions=2)
    assert len(small) == 18 + 15 + 12  # single regions, 1x2, 2x1
    assert all(w.rows * w.cols <= 2 for w in small)
    assert Window(1, 2, 1, 2).regions(GRID) == [8, 9]
    assert Window(1, 2, 2, 2).mask(GRID).nonzero()[0].tolist() == [8, 9, 14, 15]


def test_a_window_becomes_the_camera_roi_covering_it_in_input_pixels():
    top_row = Window(0, 0, 1, 6)
    assert top_row.pixels(GRID) == (0, 0, 64, 11)
    # 640 x 480 camera, processed frame 64 x 32 resized from the whole image
    assert window_roi(top_row, GRID, input_size=(640, 480)) == (0, 0, 640, 165)
    # a crop first: the processed frame is resized from the 320 x 160 crop at (100, 40)
    corner = Window(2, 5, 1, 1)
    x, y, w, h = corner.pixels(GRID)
    assert (x, y, w, h) == (53, 21, 11, 11)
    assert window_roi(corner, GRID, input_size=(640, 480), roi=(100, 40, 320, 160)) == (
        100 + 265, 40 + 105, 55, 55,
    )
    with pytest.raises(ValueError, match='not inside the 640x480 image'):
        window_roi(corner, GRID, input_size=(640, 480), roi=(400, 0, 320, 160))


def test_window_salience_is_the_pixel_weighted_mean_weight():
    weights = np.zeros(18)
    weights[:6] = 1.0
    assert window_salience(Window(0, 0, 1, 6), weights, GRID) == 1.0
    assert window_salience(Window(2, 0, 1, 6), weights, GRID) == 0.0
    assert window_salience(Window(0, 0, 3, 6), weights, GRID) == pytest.approx(11 / 32)
    with pytest.raises(ValueError, match='max_regions must be an integer >= 1'):
        region_windows(GRID, max_regions=0)
