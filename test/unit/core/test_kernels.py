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
The differential test.

The C kernel backend computes what the numpy/OpenCV backend computes (the reference of
``salience_ros.core.seqslam.scoring``), and its binding rejects malformed calls.
"""

import numpy as np
import pytest
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import (
    _binding,
    KernelBackend,
    kernels_available,
    NumpyBackend,
    select_backend,
    SeqSLAMMatcher,
    SeqSLAMOptions,
)
from support.images import place_images, processed, revisit

pytestmark = pytest.mark.skipif(
    not kernels_available(),
    reason='C kernels not built (no compiler at install, or SALIENCE_ROS_KERNELS=0)',
)


def test_auto_selects_the_kernels_when_they_are_available():
    assert isinstance(select_backend('auto'), KernelBackend)
    assert SeqSLAMMatcher(RegionGrid(16, 48)).backend.name == 'kernels'


@pytest.mark.parametrize(
    'height, width', [(16, 48), (32, 64), (7, 13), (96, 160), (3, 48), (6, 24)]
)
def test_region_sums_and_differences_match_the_numpy_path(height, width):
    rng = np.random.default_rng(height * width)
    grid = RegionGrid(height, width)
    templates = rng.integers(0, 256, (300, height, width), dtype=np.uint8)
    query = rng.integers(0, 256, (height, width), dtype=np.uint8)
    mask = rng.random(18).astype(np.float32) + 0.05
    fast, slow = (SeqSLAMMatcher(grid, mask=mask, backend=name) for name in ('kernels', 'numpy'))
    fast.load_templates(templates)
    slow.load_templates(templates)
    fast = fast.region_differences(query), fast.difference_column(query)
    slow = slow.region_differences(query), slow.difference_column(query)
    assert np.array_equal(fast[0], slow[0])
    assert np.allclose(fast[1], slow[1], rtol=1e-6)
    weights = grid.expand(mask)
    naive = (
        (np.abs(templates.astype(float) - query) * weights).sum(axis=(1, 2)) / weights.sum() / 32.0
    )
    assert np.allclose(fast[1], naive, rtol=1e-5)


@pytest.mark.parametrize('height, width', [(16, 48), (3, 48), (32, 64)])
def test_every_row_of_the_store_gets_the_same_difference_for_the_same_template(height, width):
    # The last rows (no 32 readable bytes after them) take the portable path; 48-wide
    # layouts use the 8-byte-group kernel, 64x32 the per-region one. Same bits either way.
    rng = np.random.default_rng(width)
    template = rng.integers(0, 256, (height, width), dtype=np.uint8)
    matcher = SeqSLAMMatcher(
        RegionGrid(height, width), mask=rng.random(18).astype(np.float32) + 0.05, backend='kernels'
    )
    matcher.load_templates(np.repeat(template[None], 40, axis=0))
    column = matcher.difference_column(rng.integers(0, 256, (height, width), dtype=np.uint8))
    assert np.all(column == column[0]) and column[0] > 0


def test_large_regions_keep_32_bit_sums():
    grid = RegionGrid(120, 180)  # 2400-pixel regions: sums beyond uint16
    templates = np.zeros((3, 120, 180), dtype=np.uint8)
    query = np.full((120, 180), 255, dtype=np.uint8)
    matcher = SeqSLAMMatcher(grid, backend='kernels')
    matcher.load_templates(templates)
    assert np.allclose(matcher.region_differences(query), 255 / 32.0)


def test_threaded_pass_over_a_large_store_equals_the_numpy_path():
    rng = np.random.default_rng(5)
    grid = RegionGrid(16, 48)
    templates = rng.integers(0, 256, (40000, 16, 48), dtype=np.uint8)
    fast, slow = (
        SeqSLAMMatcher(grid, options=SeqSLAMOptions(offsets=(0, 7)), backend=name)
        for name in ('kernels', 'numpy')
    )
    fast.load_templates(templates)
    slow.load_templates(templates)
    query = templates[12345]
    fast, slow = fast.difference_column(query), slow.difference_column(query)
    assert np.allclose(fast, slow, rtol=1e-6)
    assert int(np.argmin(fast)) == 12345 and fast[12345] == 0.0


@pytest.mark.parametrize('window', [1, 2, 5, 10, 11])
def test_enhancement_is_identical_with_missing_entries(window):
    rng = np.random.default_rng(window)
    column = rng.random(1001).astype(np.float32) * 3
    column[[0, 17, 500, 1000]] = np.nan
    column[200:230] = 1.5  # a flat stretch: the floor decides
    fast = select_backend('kernels').enhance(column, window=window, std_floor=0.1)
    slow = select_backend('numpy').enhance(column, window=window, std_floor=0.1)
    assert np.array_equal(np.isnan(fast), np.isnan(slow))
    assert np.allclose(fast, slow, rtol=1e-6, atol=1e-6, equal_nan=True)


def test_path_scores_are_identical_with_partial_columns():
    rng = np.random.default_rng(9)
    columns = [
        rng.standard_normal(size).astype(np.float32) for size in (400, 380, 401, 250, 401, 390)
    ]
    starts = [0, 10, 0, 100, 0, 5]
    fast, slow = (
        select_backend(name).path_scores(
            columns, 401, vmin=0.7, vmax=1.4, starts=starts, end_range=(20, 390)
        )
        for name in ('kernels', 'numpy')
    )
    assert np.allclose(fast[0], slow[0], rtol=1e-6, atol=1e-6)
    assert np.array_equal(fast[1], slow[1])


def test_matches_agree_on_a_revisit_and_after_a_mask_change():
    places = place_images(120, seed=41)
    templates, queries = processed(places), processed(revisit(places, seed=42))

    def run(backend):
        matcher = SeqSLAMMatcher(RegionGrid(32, 64), options=SeqSLAMOptions(ds=8), backend=backend)
        matcher.load_templates(templates)
        results = []
        for k, query in enumerate(queries):
            if k == 60:
                matcher.set_mask(np.linspace(0.1, 1.0, 18))
            match = matcher.match(query)
            results.append((match.template_index, match.score))
        return results

    fast, slow = run('kernels'), run('numpy')
    assert [f[0] for f in fast] == [s[0] for s in slow]
    assert np.allclose(
        [f[1] for f in fast], [s[1] for s in slow], rtol=1e-4, atol=1e-5, equal_nan=True
    )


@pytest.mark.parametrize('search_radius', [0, 300])
def test_threaded_frame_pass_matches_the_numpy_path_on_a_large_store(search_radius):
    # 40 000 templates: the C pass splits the store over threads, each doing its SAD,
    # window statistics and older frames' path sums; the windows across the split, the
    # contrast floor and the newest frame are finished after the join.
    rng = np.random.default_rng(11)
    templates = rng.integers(0, 256, (40000, 16, 48), dtype=np.uint8)
    route = np.clip(
        templates[20000:20030].astype(np.int16) + rng.integers(-25, 26, (30, 16, 48)), 0, 255
    )

    def run(backend):
        matcher = SeqSLAMMatcher(
            RegionGrid(16, 48),
            options=SeqSLAMOptions(ds=10, search_radius=search_radius),
            mask=np.linspace(0.2, 1.0, 18),
            backend=backend,
        )
        matcher.load_templates(templates)
        found = [matcher.match(frame.astype(np.uint8)) for frame in route]
        return found, matcher.last_difference

    fast, fast_column = run('kernels')
    slow, slow_column = run('numpy')
    assert [m.template_index for m in fast] == [m.template_index for m in slow]
    assert [m.template_index for m in fast[12:]] == list(range(20012, 20030))
    assert [m.velocity for m in fast] == [m.velocity for m in slow]
    assert np.allclose(
        [m.sequence_difference for m in fast], [m.sequence_difference for m in slow], rtol=1e-5
    )
    assert np.allclose(
        [m.score for m in fast], [m.score for m in slow], rtol=1e-4, atol=1e-5, equal_nan=True
    )
    assert [m.frames for m in fast] == [m.frames for m in slow]
    assert np.allclose(fast_column, slow_column, rtol=1e-6, equal_nan=True)


@pytest.mark.parametrize('seed', range(4))
def test_random_small_stores_match_alike_on_both_paths(seed):
    # Short stores, where paths leave the columns; the C pass split even for them.
    split = KernelBackend(threaded_templates=32)
    rng = np.random.default_rng(seed)
    for _ in range(10):
        height, width, count = (
            int(rng.integers(3, 30)),
            int(rng.integers(6, 80)),
            int(rng.integers(1, 200)),
        )
        options = SeqSLAMOptions(
            ds=int(rng.integers(1, 12)),
            contrast_window=int(rng.integers(0, 15)),
            search_radius=int(rng.choice([0, 5, 30])),
            offsets=(0,) if rng.random() < 0.6 else (0, int(rng.integers(1, width))),
        )
        templates = rng.integers(0, 256, (count, height, width), dtype=np.uint8)
        first = int(rng.integers(0, max(count - 15, 1)))
        queries = np.clip(
            templates[first:first + 15].astype(np.int16)
            + rng.integers(-30, 31, (min(15, count - first), height, width)),
            0,
            255,
        ).astype(np.uint8)
        mask = rng.random(18) + 0.05

        def run(backend):
            matcher = SeqSLAMMatcher(
                RegionGrid(height, width), options=options, mask=mask, backend=backend
            )
            matcher.load_templates(templates)
            return [matcher.match(query) for query in queries]

        fast, slow = run(split), run('numpy')
        assert [m.template_index for m in fast] == [m.template_index for m in slow]
        assert [(m.frames, m.partial) for m in fast] == [(m.frames, m.partial) for m in slow]
        assert np.allclose(
            [m.sequence_difference for m in fast],
            [m.sequence_difference for m in slow],
            rtol=1e-4,
            atol=1e-5,
        )


def test_malformed_calls_raise_instead_of_reading_out_of_bounds():
    templates = np.zeros((4, 768), dtype=np.uint8)
    bounds = np.arange(0, 769, 48, dtype=np.int32)
    weights = np.ones(16, dtype=np.float32)
    difference = np.empty(4, dtype=np.float32)
    backend = select_backend('kernels')
    with pytest.raises(ValueError, match='padded'):
        backend.region_sad(
            templates, np.zeros(768, dtype=np.uint8), bounds, weights, None, difference
        )
    with pytest.raises(ValueError, match='uint8'):
        backend.region_sad(
            templates.astype(np.int16),
            np.zeros(800, dtype=np.uint8),
            bounds,
            weights,
            None,
            difference,
        )
    with pytest.raises(ValueError, match='window'):
        _binding.enhance(np.zeros(5, dtype=np.float32), window=0, std_floor=0.1)
    column = np.zeros(4, dtype=np.float32)
    query = [np.zeros(800, dtype=np.uint8)]
    frame = {
        'older': [column],
        'starts': [0],
        'lo': 0,
        'vmin': 0.8,
        'vmax': 1.25,
        'window': 3,
        'std_floor': 0.1,
        'difference': difference,
        'enhanced': column.copy(),
    }
    backend.match_frame(templates, query, bounds, weights, **frame)  # well formed
    with pytest.raises(ValueError, match='enhanced must have one entry a template row'):
        backend.match_frame(
            templates, query, bounds, weights, **(frame | {'enhanced': column[:3]})
        )
    with pytest.raises(ValueError, match='agree in frames'):
        backend.match_frame(templates, query, bounds, weights, **(frame | {'starts': [0, 0]}))


def test_the_environment_disables_the_kernels_and_bad_names_are_refused(monkeypatch):
    monkeypatch.setenv('SALIENCE_ROS_KERNELS', '0')
    assert not kernels_available()
    assert isinstance(select_backend('auto'), NumpyBackend)
    with pytest.raises(ValueError, match='disabled by SALIENCE_ROS_KERNELS=0'):
        select_backend('kernels')
    with pytest.raises(ValueError, match="'auto', 'numpy' or 'kernels'"):
        select_backend('opencv')
