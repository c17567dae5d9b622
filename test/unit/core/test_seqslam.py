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
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import (
    distinctiveness,
    enhance_contrast,
    kernels_available,
    select_backend,
    SeqSLAMMatcher,
    SeqSLAMOptions,
    sequence_scores,
    TemplateStore,
    velocity_offsets,
)
from support.images import place_images, processed, revisit

GRID = RegionGrid(32, 64)


def _matcher(templates, **options):
    matcher = SeqSLAMMatcher(GRID, options=SeqSLAMOptions(**options))
    matcher.load_templates(templates)
    return matcher


def test_difference_column_is_masked_mean_absolute_difference():
    rng = np.random.default_rng(3)
    templates = rng.integers(0, 256, (5, 32, 64), dtype=np.uint8)
    query = rng.integers(0, 256, (32, 64), dtype=np.uint8)
    mask = rng.random(18) + 0.1
    matcher = _matcher(templates)
    matcher.set_mask(mask)
    weights = GRID.expand(mask)
    naive = [
        (np.abs(t.astype(float) - query) * weights).sum() / weights.sum() / 32.0 for t in templates
    ]
    assert np.allclose(matcher.difference_column(query), naive, rtol=1e-5)
    assert np.allclose(matcher.templates(), templates)


def test_offsets_take_the_minimum_over_horizontal_shifts():
    rng = np.random.default_rng(4)
    template = rng.integers(0, 256, (1, 32, 64), dtype=np.uint8)
    turned = np.roll(template[0], 32, axis=1)  # the same place seen facing the other way
    forward = _matcher(template)
    both = _matcher(template, offsets=(0, 32))
    assert forward.difference_column(turned)[0] > 1.0
    assert both.difference_column(turned)[0] == 0.0


def test_contrast_enhancement_floors_flat_stretches():
    column = np.r_[np.full(20, 5.0), np.linspace(0, 10, 30)]
    enhanced = enhance_contrast(column, window=10, std_floor=0.1)
    assert np.all(np.isfinite(enhanced))
    assert np.abs(enhanced[:15]).max() < 1e-3
    with_nan = enhance_contrast(np.r_[column, np.nan], window=10, std_floor=0.1)
    assert np.isnan(with_nan[-1]) and np.allclose(with_nan[:-1], enhanced, atol=1e-5)


def test_velocity_offsets_are_exhaustive_integer_slopes():
    paths = velocity_offsets(11, vmin=0.8, vmax=1.2)
    assert [p[0] for p in paths] == [8, 9, 10, 11, 12]
    assert all(p[-1] == 0 for p in paths)
    assert velocity_offsets(1, vmin=0.8, vmax=1.2)[0].tolist() == [0]


def test_sequence_scores_find_the_diagonal():
    rng = np.random.default_rng(5)
    enhanced = rng.normal(0, 1, (60, 10)).astype(np.float32)
    for t in range(10):
        enhanced[30 - 9 + t, t] = -5.0  # a path at speed 1 ending at template 30
    scores, velocity = sequence_scores(enhanced, vmin=0.8, vmax=1.25)
    best, margin = distinctiveness(scores, exclusion_radius=5)
    assert best == 30 and velocity[30] == pytest.approx(1.0) and margin > 2.0


BACKENDS = [
    pytest.param(
        'kernels', marks=pytest.mark.skipif(not kernels_available(), reason='no C kernels')
    ),
    'numpy',
]


@pytest.mark.parametrize('backend', BACKENDS)
@pytest.mark.parametrize('templates, frames', [(9, 6), (5, 4), (40, 12), (3, 1)])
def test_path_scores_equal_a_brute_force_sum_where_paths_leave_the_columns(
    backend, templates, frames
):
    # Short stores: most paths start before template 0, and a column overlaps a path's
    # stretch by only a few entries (once added as a scalar by OpenCV's 1-D arithmetic).
    rng = np.random.default_rng(templates * frames)
    columns = [rng.standard_normal(templates).astype(np.float32) for _ in range(frames)]
    slopes = np.stack(velocity_offsets(frames, vmin=0.8, vmax=1.25))
    expected = np.empty(templates, dtype=np.float32)
    for end in range(templates):
        sums = []
        for back in slopes:
            total = np.float32(0.0)
            for column, offset in zip(columns, back):
                if 0 <= end - offset < templates:
                    total = np.float32(total + column[end - offset])
            sums.append(total)
        expected[end] = min(sums) / np.float32(frames)
    best = select_backend(backend).path_scores(columns, templates, vmin=0.8, vmax=1.25)[0]
    assert np.allclose(best, expected, rtol=1e-6, atol=1e-6)


def test_synthetic_route_with_known_offset_is_recovered():
    places = place_images(220, seed=7)
    templates = processed(places[:200])
    queries = processed(revisit(places[20:220], seed=8))[:180]  # query k is template k + 20
    matcher = _matcher(templates, ds=10)
    matches = [matcher.match(q) for q in queries]
    found = np.array([m.template_index for m in matches])
    expected = np.arange(180) + 20
    assert np.mean(found[10:] == expected[10:]) > 0.97
    assert [m.query_index for m in matches[:3]] == [0, 1, 2]
    assert matches[-1].frames == 10


def _evidence_by_brute_force(columns: list[np.ndarray], match) -> int:
    """
    Return the frames whose difference column has an entry on the match's straight path.

    From the columns alone (NaN = not compared; shorter = the store was smaller).
    """
    span = len(columns) - 1
    total = int(round(match.velocity * span))
    back = np.rint(np.arange(span, -1, -1) * total / max(span, 1)).astype(int) if span else [0]
    path = [match.template_index - b for b in back]
    return sum(
        1 for column, t in zip(columns, path) if 0 <= t < column.size and np.isfinite(column[t])
    )


@pytest.mark.parametrize('backend', BACKENDS)
def test_the_first_ds_minus_1_matches_are_partial_with_a_nan_score(backend):
    # Issue 12, item 11: a match from fewer than ds frames had a score like any other, and at
    # start-up some were wrong and confident. Now it is partial: no score (NaN), never accepted.
    places = place_images(60, seed=51)
    templates, queries = processed(places), processed(revisit(places, seed=52))
    matcher = SeqSLAMMatcher(GRID, options=SeqSLAMOptions(ds=8), backend=backend)
    matcher.load_templates(templates)
    matches = [matcher.match(q) for q in queries]
    start, rest = matches[:7], matches[7:]
    assert all(m.partial and np.isnan(m.score) and m.ds == 8 for m in start)
    assert all(1 <= m.frames <= k + 1 for k, m in enumerate(start))
    assert not any(m.score >= 0.0 for m in start)  # NaN passes no threshold
    assert not any(m.partial for m in rest) and all(m.frames == 8 and m.score >= 0.0 for m in rest)
    assert np.mean([m.template_index == k for k, m in enumerate(rest, 7)]) > 0.95
    assert all(
        0 <= m.template_index < 60 and np.isfinite(m.sequence_difference) for m in start
    )  # the best guess
    matcher.reset_sequence()  # a reset starts over
    again = matcher.match(queries[30])
    assert again.partial and again.frames == 1 and np.isnan(again.score)
    one = _matcher(templates, ds=1)  # ds 1: one frame is a full sequence
    assert all(not m.partial and m.score >= 0 for m in (one.match(q) for q in queries[:3]))


@pytest.mark.parametrize('backend', BACKENDS)
def test_a_far_full_search_winner_after_a_lost_track_is_partial(backend):
    # Tracked by the local search, then the route jumps 150 places ahead: the track is lost,
    # the matcher falls back to the full search, and the older frames' columns cover only the
    # templates around the old place. A winner near the new place has 1..ds-1 frames of evidence:
    # partial, NaN, and it does not localise the robot until a full sequence backs it.
    places = place_images(400, seed=91)
    templates = processed(places)
    route = np.r_[np.arange(0, 150), np.arange(300, 400)]
    queries = processed(revisit(places[route], seed=92))
    matcher = SeqSLAMMatcher(
        GRID, options=SeqSLAMOptions(ds=10, search_radius=30), backend=backend
    )
    matcher.load_templates(templates)
    columns, matches, localised = [], [], []
    for q in queries:
        match = matcher.match(q)
        columns = (columns + [matcher.last_difference])[-10:]
        assert match.frames == _evidence_by_brute_force(columns, match)
        matches.append(match)
        localised.append(matcher.localised)
    far = [k for k in range(150, 250) if matches[k].template_index >= 300 and matches[k].partial]
    assert far and 150 < far[0] < 180, far  # the first far winners after the jump are partial
    assert all(np.isnan(matches[k].score) and not localised[k] for k in far)
    assert matches[far[-1] + 1].frames == 10 and not matches[far[-1] + 1].partial
    assert all(m.template_index == t for m, t in zip(matches[far[-1] + 1:], route[far[-1] + 1:]))
    assert [k for k, m in enumerate(matches) if m.partial] == list(
        range(9)
    ) + far  # start-up, then the jump


def test_zeroing_the_informative_region_hurts():
    places = place_images(150, seed=11)
    noisy_rows = slice(11, 32)  # only the top third is the same on the revisit
    templates = processed(places)
    queries = processed(revisit(places, seed=12, noisy_rows=noisy_rows))
    informative = np.r_[np.ones(6), np.zeros(12)]
    blind = np.r_[np.zeros(6), np.ones(12)]

    def recall(mask):
        matcher = _matcher(templates, ds=5)
        matcher.set_mask(mask)
        found = np.array([matcher.match(q).template_index for q in queries])
        return np.mean(np.abs(found - np.arange(150)) <= 1)

    assert recall(informative) > 0.9
    assert recall(blind) < 0.3


def test_mask_change_applies_from_the_next_frame_and_bad_masks_keep_the_old():
    places = place_images(80, seed=21)
    templates = processed(places)
    queries = processed(revisit(places, seed=22))
    matcher = _matcher(templates, ds=5)
    for q in queries[:10]:
        matcher.match(q)
    before = matcher.mask
    with pytest.raises(ValueError, match='all zero'):
        matcher.set_mask(np.zeros(18))
    assert np.array_equal(matcher.mask, before)
    new_mask = np.r_[np.zeros(17), 1.0]
    matcher.set_mask(new_mask)
    fresh = _matcher(templates, ds=5)
    fresh.set_mask(new_mask)
    for q in queries[:10]:
        fresh.match(q)
    first = matcher.match(queries[10])
    assert np.allclose(matcher.last_difference, fresh.difference_column(queries[10]))
    old = _matcher(templates, ds=5)
    for q in queries[:11]:
        old.match(q)
    assert not np.allclose(matcher.last_difference, old.last_difference)  # the new mask is in use
    for q in queries[11:15]:  # the old frames leave the ds = 5 window
        matcher.match(q), fresh.match(q)
    a, b = matcher.match(queries[15]), fresh.match(queries[15])
    assert first.frames == 5
    assert (a.template_index, a.score) == (b.template_index, pytest.approx(b.score, rel=1e-5))
    assert not a.partial


def test_template_learning_skips_repeated_frames():
    places = processed(place_images(10, seed=31))
    matcher = SeqSLAMMatcher(GRID, options=SeqSLAMOptions(novelty_threshold=0.3))
    created = [matcher.learn_template(f)[1] for f in np.repeat(places, 3, axis=0)]
    assert matcher.template_count == 10
    assert created == [True, False, False] * 10


def test_map_mode_excludes_recent_templates():
    frames = processed(place_images(30, seed=41))
    matcher = SeqSLAMMatcher(GRID, options=SeqSLAMOptions(ds=3))
    assert matcher.match(frames[0], exclude_recent=5) is None
    for f in frames[:20]:
        matcher.add_template(f)
    match = matcher.match(frames[19], exclude_recent=5)
    assert match.template_index < 15


@pytest.mark.parametrize('bad', [np.zeros((32, 64), np.float32), np.zeros((16, 48), np.uint8)])
def test_matcher_rejects_wrong_frames(bad):
    matcher = _matcher(np.zeros((3, 32, 64), np.uint8))
    with pytest.raises(ValueError):
        matcher.match(bad)


@pytest.mark.parametrize(
    'options', [{'ds': 0}, {'vmin': 2.0, 'vmax': 1.0}, {'offsets': ()}, {'contrast_window': -1}]
)
def test_options_validate(options):
    with pytest.raises(ValueError):
        SeqSLAMOptions(**options)


def test_local_search_tracks_the_route_and_relocalises_after_a_jump():
    places = place_images(400, seed=91)
    templates = processed(places)
    route = np.r_[
        np.arange(0, 150), np.arange(300, 400)
    ]  # the query route jumps ahead at frame 150
    queries = processed(revisit(places[route], seed=92))
    full = _matcher(templates, ds=10)
    local = _matcher(templates, ds=10, search_radius=30)
    a = np.array([full.match(q).template_index for q in queries])
    b = []
    for q in queries:
        b.append(local.match(q).template_index)
        assert local.last_difference.shape == (400,)
    b = np.array(b)
    assert local.localised
    assert np.mean(a == route) > 0.9 and np.mean(b == route) > 0.9
    assert np.all(
        b[170:] == route[170:]
    )  # found again after the jump, by the full search it fell back to
    assert np.mean(a[10:150] == b[10:150]) > 0.95


@pytest.mark.parametrize('backend', BACKENDS)
def test_the_store_gives_the_matchers_region_differences_and_with_options_copies_it(backend):
    rng = np.random.default_rng(6)
    templates = rng.integers(0, 256, (30, 32, 64), dtype=np.uint8)
    query = rng.integers(0, 256, (32, 64), dtype=np.uint8)
    store = TemplateStore(GRID, offsets=(0, 5), backend=backend)
    assert [store.add_template(t) for t in templates] == list(range(30))
    matcher = SeqSLAMMatcher(GRID, options=SeqSLAMOptions(offsets=(0, 5)), backend=backend)
    matcher.load_templates(templates)
    assert (
        store.grid == GRID
        and store.template_count == 30
        and store.stored_bytes == matcher.stored_bytes
    )
    assert np.array_equal(store.templates(), templates)
    for per_offset in (False, True):
        assert np.array_equal(
            store.region_differences(query, templates=20, per_offset=per_offset),
            matcher.region_differences(query, templates=20, per_offset=per_offset),
        )
    assert (
        store.region_differences(query).shape == (30, 18)
        and store.region_differences(query).dtype == np.float32
    )
    other = matcher.with_options(offsets=(0,), ds=3)
    assert other.backend is matcher.backend and other.template_count == 30
    assert np.array_equal(other.templates(), templates)
    other.add_template(query)
    assert matcher.template_count == 30  # a copy
    with pytest.raises(ValueError, match='offset 64 px'):
        TemplateStore(GRID, offsets=(64,))
