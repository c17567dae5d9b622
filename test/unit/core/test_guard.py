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
The mask guard.

Validation scoring equals the matcher's, a noisy region is weighted down, alike regions stay
uniform.
"""

import numpy as np
import pytest
from salience_ros.commands.experiment import learn_salience
from salience_ros.core.evaluation import evaluate, Summary
from salience_ros.core.guard import (
    blend,
    choose_mask,
    discriminability_mask,
    finds_more,
    mask_step,
    region_gap,
    step_limited_alpha,
    validation_summary,
    ValidationSet,
)
from salience_ros.core.loop_closure import CLEAR_GAIN, ClosureScore
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import SeqSLAMOptions, TemplateStore
from support.images import place_images, processed, revisit

GRID = RegionGrid(32, 64)
NOISY_REGION = 7  # grid row 1, column 1: image rows 11..20, columns 11..21
OPTIONS = SeqSLAMOptions(ds=5)
COARSE = RegionGrid(
    32, 64, rows=1, cols=4
)  # one region in four pure noise: uniform matching suffers


def _route(
    places: int,
    *,
    noise: float,
    noisy_region: bool,
    seed: int = 0,
    grid: RegionGrid = GRID,
    region: int = NOISY_REGION,
):
    views = place_images(places, seed=seed)
    seen = revisit(views, seed=seed + 1, noise=noise)
    if noisy_region:
        rows, cols = grid.region_slices(region)
        seen[:, rows, cols] = np.random.default_rng(seed + 2).integers(
            0, 256, seen[:, rows, cols].shape
        )
    return processed(views), processed(seen)


def _validation(templates, queries, tolerance=0, grid=GRID):
    store = TemplateStore(grid)
    store.load_templates(templates)
    index = np.arange(len(templates))
    return ValidationSet(
        np.stack([store.region_differences(q) for q in queries]),
        np.abs(index[:, None] - index[None, :]) <= tolerance,
    )


def test_validation_summary_is_the_online_matchers():
    templates, queries = _route(60, noise=45.0, noisy_region=True)
    validation = _validation(templates, queries)
    for mask in (
        np.ones(18),
        np.r_[np.zeros(9), np.ones(9)],
        np.random.default_rng(3).random(18) + 0.1,
    ):
        ours = validation_summary(validation, mask, grid=GRID, options=OPTIONS)
        theirs = evaluate(
            templates,
            queries,
            grid=GRID,
            options=OPTIONS,
            mask=mask,
            tolerance=0,
            keep_matrix=False,
        ).summary
        assert ours.recall_at_1 == pytest.approx(theirs.recall_at_1)
        assert ours.recall_at_100p == pytest.approx(theirs.recall_at_100p, abs=0.02)
        assert ours.auc == pytest.approx(theirs.auc, abs=0.02)
        assert ours.queries == 60


def test_blend_goes_from_the_base_to_the_learned_weights():
    learned = np.r_[np.full(9, 0.5), np.ones(9)]
    assert np.array_equal(blend(learned, 0.0), np.ones(18, np.float32))
    assert np.allclose(blend(learned, 1.0), learned)
    assert np.allclose(blend(learned, 0.5), np.r_[np.full(9, 0.75), np.ones(9)])
    with pytest.raises(ValueError, match='alpha'):
        blend(learned, 1.5)


def test_choose_mask_keeps_the_base_unless_a_blend_clearly_wins():
    figures = {0.0: Summary(0.5, 0.8, 0.8, 100)}

    def score(mask):  # a blend's figures by how far it moved region 0 down
        return figures.get(round(1.0 - float(mask[0]), 3), Summary(0.5, 0.8, 0.8, 100))

    learned = np.r_[0.0, np.ones(17)]
    decision = choose_mask(learned, score)
    assert not decision.changed and np.array_equal(decision.mask, np.ones(18, np.float32))
    figures[0.5] = Summary(0.4, 0.85, 0.85, 100)
    figures[1.0] = Summary(
        0.7, 0.853, 0.85, 100
    )  # within the margin of 0.5's AUC: the smaller step wins
    decision = choose_mask(learned, score)
    assert decision.alpha == 0.5 and decision.chosen.auc == 0.85 and 'blend 0.5' in decision.reason
    figures[1.0] = Summary(0.7, 0.86, 0.85, 100)
    assert choose_mask(learned, score).alpha == 1.0
    figures.clear()
    figures[0.0], figures[0.5] = Summary(0.5, 0.8, 0.8, 100), Summary(0.5, 0.804, 0.8, 100)
    assert not choose_mask(learned, score).changed  # below the margin
    assert choose_mask(learned, score, margin=0.001).changed
    assert not choose_mask(
        learned, score, margin=0.001, positives=100
    ).changed  # less than one frame's worth


def test_a_step_limit_bounds_the_change_of_every_push():
    learned = np.r_[np.zeros(9), np.ones(9)]
    assert mask_step(blend(learned, 1.0), np.ones(18)) == pytest.approx(0.5)
    alpha = step_limited_alpha(learned, base=np.ones(18), max_step=0.05)
    assert alpha == pytest.approx(0.1, abs=1e-6)
    assert step_limited_alpha(learned, base=np.ones(18), max_step=0.6) == 1.0
    with pytest.raises(ValueError, match='max_step'):
        step_limited_alpha(learned, base=np.ones(18), max_step=0.0)

    def score(mask):  # validation AUC rises with the step towards the learned weights
        return Summary(0.5, 0.8 + 0.1 * (1.0 - float(mask[0])), 0.8, 100)

    free = choose_mask(learned, score)
    assert free.alpha == 1.0
    limited = choose_mask(learned, score, max_step=0.05)
    assert limited.alpha == pytest.approx(alpha, abs=1e-6)
    assert mask_step(limited.mask, np.ones(18)) <= 0.05 + 1e-6
    assert 'towards blend 1' in limited.reason
    # pushed again and again, each push within the limit, the mask approaches the winner
    mask, steps = np.ones(18, np.float32), []
    for _ in range(40):
        decision = choose_mask(learned, score, base=mask, max_step=0.05, margin=0.0001)
        if not decision.changed:
            break
        steps.append(mask_step(decision.mask, mask))
        mask = decision.mask
    assert max(steps) <= 0.05 + 1e-6 and mask_step(mask, learned) < 0.05

    def worse(mask):  # the winner is far, every small step loses on validation: nothing is pushed
        moved = 1.0 - float(mask[0])
        return Summary(0.5, 0.9 if moved > 0.5 else 0.69 if moved > 0 else 0.7, 0.8, 100)

    kept = choose_mask(learned, worse, max_step=0.05)
    assert not kept.changed and 'no smaller step' in kept.reason
    assert kept.winner > 0.5 and free.winner == 1.0 and limited.winner == 1.0
    assert choose_mask(learned, lambda mask: Summary(0.5, 0.7, 0.8, 100)).winner == 0.0


def test_discriminability_weights_a_pure_noise_region_down():
    templates, queries = _route(80, noise=30.0, noisy_region=True)
    store = TemplateStore(GRID)
    store.load_templates(templates)
    index = np.arange(80)
    gaps = np.array(
        [region_gap(store.region_differences(q), index == i) for i, q in enumerate(queries)]
    )
    weights = discriminability_mask(gaps)
    assert weights.max() == pytest.approx(1.0) and int(np.argmin(weights)) == NOISY_REGION
    assert weights[NOISY_REGION] < 0.2 < np.delete(weights, NOISY_REGION).min()
    with pytest.raises(ValueError, match='gaps'):
        discriminability_mask(gaps[:1])


def _guarded(templates, queries, *, seed: int = 0):
    """
    Return the learned weights and the guard's choice on the 300 frames UCS did not learn on.

    UCS learns on the first 150 frames (1 x 4 regions), the guard chooses on the 300 others with
    single-frame matching.
    """
    learner = learn_salience(
        templates[:150], queries[:150], grid=COARSE, tolerance=0, epochs=2, seed=seed
    )
    validation = _validation(templates[150:], queries[150:], grid=COARSE)
    options = SeqSLAMOptions(ds=1, exclusion_radius=2)
    weights = learner.region_weights()
    decision = choose_mask(
        weights,
        lambda m: validation_summary(validation, m, grid=COARSE, options=options),
        positives=validation.positives,
    )
    return weights, decision


@pytest.mark.parametrize('seed', [0, 1])
def test_the_guard_deploys_a_mask_that_weights_a_pure_noise_region_down(seed):
    templates, queries = _route(
        450, noise=90.0, noisy_region=True, seed=seed, grid=COARSE, region=1
    )
    weights, decision = _guarded(templates, queries, seed=seed)
    assert int(np.argmin(weights)) == 1 and weights[1] < 0.1
    assert decision.changed, decision.reason
    assert decision.mask[1] < np.delete(decision.mask, 1).min()
    assert decision.chosen.auc > decision.baseline.auc


@pytest.mark.parametrize('seed', [0, 1])
def test_the_guard_keeps_uniform_when_all_regions_are_alike(seed):
    templates, queries = _route(450, noise=90.0, noisy_region=False, seed=seed, grid=COARSE)
    tile = COARSE.region_slices(0)[1]
    for frames in (
        templates,
        queries,
    ):  # every region a copy of the first: no mask can tell them apart
        for region in range(1, 4):
            frames[:, :, COARSE.region_slices(region)[1]] = frames[:, :, tile]
    _, decision = _guarded(templates, queries, seed=seed)
    assert not decision.changed, decision.reason
    assert np.array_equal(decision.mask, np.ones(4, np.float32))


def test_without_ground_truth_a_blend_must_find_more_confident_loop_closures_to_win():
    # w8 of the map-mode worlds bench: both 0/50 confident, the blend only fewer isolated
    base = ClosureScore(confident=0, contradicted=0, isolated=8, frames=50)
    fewer_isolated = ClosureScore(confident=0, contradicted=0, isolated=1, frames=50)
    assert fewer_isolated.objective > base.objective + 0.005  # the objective alone would push
    assert not finds_more(fewer_isolated, base) and finds_more(Summary(0.5, 0.8, 0.8, 50), base)
    learned = np.r_[0.0, np.ones(17)]
    kept = choose_mask(learned, lambda mask: base if mask[0] == 1.0 else fewer_isolated)
    assert not kept.changed and np.array_equal(kept.mask, np.ones(18, np.float32))
    assert f'no blend finds {CLEAR_GAIN} or more confident loop closures beyond' in kept.reason
    assert kept.kept == 'clear_gain'
    found = ClosureScore(confident=CLEAR_GAIN, contradicted=0, isolated=1, frames=50)
    pushed = choose_mask(learned, lambda mask: base if mask[0] == 1.0 else found)
    assert pushed.changed and pushed.chosen == found
    # a closure fewer is within what one aliased stretch adds; as many costs as closures gained
    # in isolated matches is no win either
    for thin in (
        ClosureScore(confident=CLEAR_GAIN - 1, contradicted=0, isolated=1, frames=50),
        ClosureScore(confident=CLEAR_GAIN, contradicted=0, isolated=8 + CLEAR_GAIN, frames=50),
    ):
        assert not choose_mask(learned, lambda mask: base if mask[0] == 1.0 else thin).changed
