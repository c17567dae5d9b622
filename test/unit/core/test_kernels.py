"""The C kernels compute what the numpy/OpenCV path computes, and reject malformed calls."""
import numpy as np
import pytest

from support.images import place_images, processed, revisit
from salience_ros.core import kernels
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import SeqSLAMMatcher, SeqSLAMOptions, enhance_contrast, path_scores

pytestmark = pytest.mark.skipif(not kernels.available(),
                                reason="C kernels not built (no compiler at install, or SALIENCE_ROS_KERNELS=0)")


@pytest.mark.parametrize("height, width", [(16, 48), (32, 64), (7, 13), (96, 160), (3, 48), (6, 24)])
def test_region_sums_and_differences_match_the_numpy_path(height, width):
    rng = np.random.default_rng(height * width)
    grid = RegionGrid(height, width)
    templates = rng.integers(0, 256, (300, height, width), dtype=np.uint8)
    query = rng.integers(0, 256, (height, width), dtype=np.uint8)
    mask = rng.random(18).astype(np.float32) + 0.05
    matcher = SeqSLAMMatcher(grid, mask=mask)
    matcher.load_templates(templates)
    fast = matcher.region_differences(query), matcher.difference_column(query)
    with kernels.disabled():
        slow = matcher.region_differences(query), matcher.difference_column(query)
    assert np.array_equal(fast[0], slow[0])
    assert np.allclose(fast[1], slow[1], rtol=1e-6)
    weights = grid.expand(mask)
    naive = (np.abs(templates.astype(float) - query) * weights).sum(axis=(1, 2)) / weights.sum() / 32.0
    assert np.allclose(fast[1], naive, rtol=1e-5)


@pytest.mark.parametrize("height, width", [(16, 48), (3, 48), (32, 64)])
def test_every_row_of_the_store_gets_the_same_difference_for_the_same_template(height, width):
    # The last rows (no 32 readable bytes after them) take the portable path; 48-wide
    # layouts use the 8-byte-group kernel, 64x32 the per-region one. Same bits either way.
    rng = np.random.default_rng(width)
    template = rng.integers(0, 256, (height, width), dtype=np.uint8)
    matcher = SeqSLAMMatcher(RegionGrid(height, width), mask=rng.random(18).astype(np.float32) + 0.05)
    matcher.load_templates(np.repeat(template[None], 40, axis=0))
    column = matcher.difference_column(rng.integers(0, 256, (height, width), dtype=np.uint8))
    assert np.all(column == column[0]) and column[0] > 0


def test_large_regions_keep_32_bit_sums():
    grid = RegionGrid(120, 180)  # 2400-pixel regions: sums beyond uint16
    templates = np.zeros((3, 120, 180), dtype=np.uint8)
    query = np.full((120, 180), 255, dtype=np.uint8)
    matcher = SeqSLAMMatcher(grid)
    matcher.load_templates(templates)
    assert np.allclose(matcher.region_differences(query), 255 / 32.0)


def test_threaded_pass_over_a_large_store_equals_the_numpy_path():
    rng = np.random.default_rng(5)
    grid = RegionGrid(16, 48)
    templates = rng.integers(0, 256, (40000, 16, 48), dtype=np.uint8)
    matcher = SeqSLAMMatcher(grid, options=SeqSLAMOptions(offsets=(0, 7)))
    matcher.load_templates(templates)
    query = templates[12345]
    fast = matcher.difference_column(query)
    with kernels.disabled():
        slow = matcher.difference_column(query)
    assert np.allclose(fast, slow, rtol=1e-6)
    assert int(np.argmin(fast)) == 12345 and fast[12345] == 0.0


@pytest.mark.parametrize("window", [1, 2, 5, 10, 11])
def test_enhancement_is_identical_with_missing_entries(window):
    rng = np.random.default_rng(window)
    column = rng.random(1001).astype(np.float32) * 3
    column[[0, 17, 500, 1000]] = np.nan
    column[200:230] = 1.5  # a flat stretch: the floor decides
    fast = enhance_contrast(column, window=window, std_floor=0.1)
    with kernels.disabled():
        slow = enhance_contrast(column, window=window, std_floor=0.1)
    assert np.array_equal(np.isnan(fast), np.isnan(slow))
    assert np.allclose(fast, slow, rtol=1e-6, atol=1e-6, equal_nan=True)


def test_path_scores_are_identical_with_partial_columns():
    rng = np.random.default_rng(9)
    columns = [rng.standard_normal(size).astype(np.float32) for size in (400, 380, 401, 250, 401, 390)]
    starts = [0, 10, 0, 100, 0, 5]
    fast = path_scores(columns, 401, vmin=0.7, vmax=1.4, starts=starts, end_range=(20, 390))
    with kernels.disabled():
        slow = path_scores(columns, 401, vmin=0.7, vmax=1.4, starts=starts, end_range=(20, 390))
    assert np.allclose(fast[0], slow[0], rtol=1e-6, atol=1e-6)
    assert np.array_equal(fast[1], slow[1])


def test_matches_agree_on_a_revisit_and_after_a_mask_change():
    places = place_images(120, seed=41)
    templates, queries = processed(places), processed(revisit(places, seed=42))

    def run():
        matcher = SeqSLAMMatcher(RegionGrid(32, 64), options=SeqSLAMOptions(ds=8))
        matcher.load_templates(templates)
        results = []
        for k, query in enumerate(queries):
            if k == 60:
                matcher.set_mask(np.linspace(0.1, 1.0, 18))
            match = matcher.match(query)
            results.append((match.template_index, match.score))
        return results

    fast = run()
    with kernels.disabled():
        slow = run()
    assert [f[0] for f in fast] == [s[0] for s in slow]
    assert np.allclose([f[1] for f in fast], [s[1] for s in slow], rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("search_radius", [0, 300])
def test_threaded_frame_pass_matches_the_numpy_path_on_a_large_store(search_radius):
    # 40 000 templates: the C pass splits the store over threads, each doing its SAD,
    # window statistics and older frames' path sums; the windows across the split, the
    # contrast floor and the newest frame are finished after the join.
    rng = np.random.default_rng(11)
    templates = rng.integers(0, 256, (40000, 16, 48), dtype=np.uint8)
    route = np.clip(templates[20000:20030].astype(np.int16) + rng.integers(-25, 26, (30, 16, 48)), 0, 255)

    def run():
        matcher = SeqSLAMMatcher(RegionGrid(16, 48), options=SeqSLAMOptions(ds=10, search_radius=search_radius),
                                 mask=np.linspace(0.2, 1.0, 18))
        matcher.load_templates(templates)
        found = [matcher.match(frame.astype(np.uint8)) for frame in route]
        return found, matcher.last_difference

    fast, fast_column = run()
    with kernels.disabled():
        slow, slow_column = run()
    assert [m.template_index for m in fast] == [m.template_index for m in slow]
    assert [m.template_index for m in fast[12:]] == list(range(20012, 20030))
    assert [m.velocity for m in fast] == [m.velocity for m in slow]
    assert np.allclose([m.sequence_difference for m in fast], [m.sequence_difference for m in slow], rtol=1e-5)
    assert np.allclose([m.score for m in fast], [m.score for m in slow], rtol=1e-4, atol=1e-5)
    assert np.allclose(fast_column, slow_column, rtol=1e-6, equal_nan=True)


@pytest.mark.parametrize("seed", range(4))
def test_random_small_stores_match_alike_on_both_paths(seed, monkeypatch):
    # Short stores, where paths leave the columns; the C pass split even for them.
    monkeypatch.setattr(kernels, "_THREADED_TEMPLATES", 32)
    rng = np.random.default_rng(seed)
    for _ in range(10):
        height, width, count = int(rng.integers(3, 30)), int(rng.integers(6, 80)), int(rng.integers(1, 200))
        options = SeqSLAMOptions(ds=int(rng.integers(1, 12)), contrast_window=int(rng.integers(0, 15)),
                                 search_radius=int(rng.choice([0, 5, 30])),
                                 offsets=(0,) if rng.random() < 0.6 else (0, int(rng.integers(1, width))))
        templates = rng.integers(0, 256, (count, height, width), dtype=np.uint8)
        first = int(rng.integers(0, max(count - 15, 1)))
        queries = np.clip(templates[first:first + 15].astype(np.int16)
                          + rng.integers(-30, 31, (min(15, count - first), height, width)), 0, 255).astype(np.uint8)
        mask = rng.random(18) + 0.05

        def run():
            matcher = SeqSLAMMatcher(RegionGrid(height, width), options=options, mask=mask)
            matcher.load_templates(templates)
            return [matcher.match(query) for query in queries]

        fast = run()
        with kernels.disabled():
            slow = run()
        assert [m.template_index for m in fast] == [m.template_index for m in slow]
        assert np.allclose([m.sequence_difference for m in fast], [m.sequence_difference for m in slow],
                           rtol=1e-4, atol=1e-5)


def test_malformed_calls_raise_instead_of_reading_out_of_bounds():
    templates = np.zeros((4, 768), dtype=np.uint8)
    bounds = np.arange(0, 769, 48, dtype=np.int32)
    weights = np.ones(16, dtype=np.float32)
    difference = np.empty(4, dtype=np.float32)
    with pytest.raises(ValueError, match="padded"):
        kernels.region_sad(templates, np.zeros(768, dtype=np.uint8), bounds, weights, None, difference)
    with pytest.raises(ValueError, match="uint8"):
        kernels.region_sad(templates.astype(np.int16), np.zeros(800, dtype=np.uint8), bounds, weights, None,
                           difference)
    with pytest.raises(ValueError, match="window"):
        kernels.enhance(np.zeros(5, dtype=np.float32), window=0, std_floor=0.1)
    column = np.zeros(4, dtype=np.float32)
    frame = dict(older=[column], starts=[0], offsets=np.zeros((1, 2), dtype=np.int64), lo=0, window=3,
                 std_floor=0.1, median_stride=1, difference=difference, enhanced=column.copy(), best=column.copy(),
                 velocity=column.copy(), mean=np.zeros(4), spread=np.zeros(4))
    kernels.match_frame(templates, np.zeros(800, dtype=np.uint8), bounds, weights, **frame)  # well formed
    with pytest.raises(ValueError, match="best must have one entry a template row"):
        kernels.match_frame(templates, np.zeros(800, dtype=np.uint8), bounds, weights, **(frame | {"best": column[:3]}))
    with pytest.raises(ValueError, match="agree in frames"):
        kernels.match_frame(templates, np.zeros(800, dtype=np.uint8), bounds, weights,
                            **(frame | {"offsets": np.zeros((1, 3), dtype=np.int64)}))
