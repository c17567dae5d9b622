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
The region-salience learner.

Synthetic frames with one informative row, saving, the Nordland experiment.
"""

import io
import json
import re

import numpy as np
import pytest
from salience_ros.commands.experiment import learn_salience, run_experiment
from salience_ros.core.regions import RegionGrid, validate_mask
from salience_ros.core.salience import SalienceLearner, SalienceParameters
from salience_ros.core.seqslam import SeqSLAMMatcher
from salience_ros.io import parameters as settings
from salience_ros.io.images import load_frames
from salience_ros.reporting.tables import format_experiment_table as format_table
from support.images import place_images, processed, revisit
from support.paths import needs_shared_data, shared_data

GRID = RegionGrid(32, 64)
NORDLAND = shared_data('nordland')


def _middle_row_informative(places=80, noise=70.0):
    """
    Return reference views and revisits whose top and bottom region rows differ.

    Those rows show unrelated texture.
    """
    images = place_images(places, seed=1)
    seen = revisit(
        images, seed=2, noise=noise, noisy_rows=slice(0, 11)
    )  # grid rows: 0-10, 11-20, 21-31
    seen = revisit(seen, seed=3, noise=0.0, gain=1.0, noisy_rows=slice(21, 32))
    return processed(images), processed(seen)


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_learner_ranks_the_informative_row_highest(seed):
    templates, queries = _middle_row_informative()
    learner = learn_salience(templates, queries, grid=GRID, tolerance=0, epochs=25, seed=seed)
    weights = learner.region_weights().reshape(3, 6)
    assert np.all(weights >= 0) and weights.max() == pytest.approx(1.0)
    assert (
        np.unravel_index(np.argmax(weights), weights.shape)[0] == 1
    )  # top region in the middle row
    others = np.r_[weights[0], weights[2]]
    assert weights[1].mean() > 1.5 * others.mean()
    validate_mask(weights, regions=18)
    assert learner.iterations == 25 * 80


def test_region_differences_are_per_region_means_in_patch_std_units():
    rng = np.random.default_rng(0)
    templates = rng.integers(0, 256, (4, 32, 64), dtype=np.uint8)
    frame = rng.integers(0, 256, (32, 64), dtype=np.uint8)
    matcher = SeqSLAMMatcher(GRID)
    matcher.load_templates(templates)
    D = matcher.region_differences(frame)
    assert D.shape == (4, 18) and D.dtype == np.float32
    labels = GRID.labels
    for t in range(4):
        diff = np.abs(templates[t].astype(float) - frame) / 32.0
        expected = [diff[labels == r].mean() for r in range(18)]
        assert np.allclose(D[t], expected, rtol=1e-5)
    # Pixel-weighted mean over all regions = the uniform-mask difference column.
    counts = GRID.pixel_counts
    assert np.allclose(D @ counts / counts.sum(), matcher.difference_column(frame), rtol=1e-5)


def test_matching_voting_and_covering_on_one_frame():
    learner = SalienceLearner(GRID, parameters=SalienceParameters(min_match_set=1), seed=0)
    D = np.ones((50, 18), dtype=np.float32)
    D[7] = 0.1  # template 7 is far better than the rest in every region
    correct = np.zeros(50, dtype=bool)
    correct[7] = True
    learner.train(D, correct)
    pop = learner.population
    assert learner.macro_classifiers == 1 and pop.care[0].any()
    assert pop.experience[0] == 1 and pop.correct[0] == 1  # covered, matched and right
    learner.train(D, ~correct)  # same frame, template 7 now wrong
    pop = learner.population
    assert pop.experience[0] == 2 and pop.correct[0] == 1 and pop.accuracy[0] == 0.5


def test_invalid_training_input_is_refused():
    learner = SalienceLearner(GRID)
    with pytest.raises(ValueError, match='region_differences'):
        learner.train(np.ones((5, 17)), np.ones(5, bool))
    with pytest.raises(ValueError, match='correct_templates'):
        learner.train(np.ones((5, 18)), np.ones(4, bool))
    with pytest.raises(ValueError, match='finite'):
        learner.train(np.full((5, 18), np.nan), np.ones(5, bool))
    with pytest.raises(ValueError, match='threshold_mode'):
        SalienceParameters(threshold_mode='median')


def test_untrained_weights_are_uniform_and_state_round_trips_through_npz():
    assert np.array_equal(SalienceLearner(GRID).region_weights(), np.ones(18, np.float32))
    templates, queries = _middle_row_informative(places=40)
    learner = learn_salience(templates, queries, grid=GRID, tolerance=0, epochs=3, seed=4)
    buffer = io.BytesIO()
    np.savez(buffer, **learner.state())
    buffer.seek(0)
    with np.load(buffer, allow_pickle=False) as saved:
        restored = SalienceLearner.from_state(dict(saved))
    assert np.array_equal(restored.region_weights(), learner.region_weights())
    assert restored.iterations == learner.iterations and restored.grid == learner.grid
    matcher = SeqSLAMMatcher(GRID)
    matcher.load_templates(templates)
    for i in range(5):  # training continues identically (same generator state)
        D, correct = matcher.region_differences(queries[i]), np.arange(40) == i
        learner.train(D, correct)
        restored.train(D, correct)
    assert np.array_equal(restored.population.fitness, learner.population.fitness)


@pytest.mark.slow
@needs_shared_data('nordland/summer', 'nordland/winter')
def test_nordland_experiment_over_folds_and_seeds(tmp_path, capsys):
    # The route's first 1200 frames (the README's figures are of all 2400): 2 folds of 600, 2
    # seeds.
    options = settings.preprocess_options(settings.default_parameters('camera_node'))
    frames = tuple(
        load_frames(NORDLAND / season, options=options, progress=False)[:1200]
        for season in ('summer', 'winter')
    )
    document = run_experiment(
        None,
        None,
        frames=frames,
        folds=2,
        seeds=2,
        tolerance=2,
        epochs=4,
        out_dir=tmp_path,
        progress=True,
    )
    # the progress (stderr is no terminal: plain lines) counts all the work, learning too, and ends
    # at its total
    lines = capsys.readouterr().err.splitlines()
    assert re.fullmatch(r'experiment: 100%\s*(\d+)/\1 \[.* steps/s\]', lines[-1]), lines[-1]
    assert int(lines[-1].split('/')[1].split()[0]) > 2 * 2 * 4 * 400  # the UCS iterations alone
    runs = document['runs']
    assert [(r['fold'], r['seed']) for r in runs] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    for run in runs:
        # Paper (Eynsham): 43% vs 2.5% recall at 100% precision; here the AUC ratio of the single
        # regions.
        assert run['top_region']['auc'] >= 10 * run['worst_region']['auc']
        # The guard never deploys a mask that lost to uniform on validation; on test it may lose a
        # little.
        assert run['ucs']['recall_at_100p'] >= run['uniform']['recall_at_100p'] - 0.02
        assert run['ucs']['auc'] >= run['uniform']['auc'] - 0.01
        assert run['training_seconds'] < 60
    for name in ('uniform', 'ucs', 'ucs_raw', 'discriminability'):
        values = [r[name]['recall_at_100p'] for r in runs]
        assert document[name]['recall_at_100p'] == pytest.approx(np.mean(values))
        assert document[name]['worst']['recall_at_100p'] == min(values)
    assert document['mask_difference']['raw'] < 0.08  # 0.14 with the old membership read-out
    saved = json.loads((tmp_path / 'experiment.json').read_text(), parse_constant=_no_constant)
    assert len(saved['mask']) == 18 and len(saved['runs']) == 4
    for name in ('experiment.png', 'runs.png', 'salience.png'):
        assert (tmp_path / name).stat().st_size > 5000
    table = format_table(document)
    assert 'discriminability' in table and 'seed-to-seed' in table


def _no_constant(name):
    raise AssertionError(f'not strict JSON: {name}')


@pytest.mark.slow
@needs_shared_data('nordland/summer', 'nordland/winter')
def test_nordland_experiment_learns_from_its_own_loop_closures(capsys):
    # the whole route, as issue 17's bar is set (on its first half, 150 validation frames, one
    # fold's deployed mask lost 0.012 where the learned weights themselves lost 0.013)
    options = settings.preprocess_options(settings.default_parameters('camera_node'))
    frames = tuple(
        load_frames(NORDLAND / season, options=options, progress=False)
        for season in ('summer', 'winter')
    )
    document = run_experiment(
        None, None, frames=frames, folds=2, seeds=1, epochs=2, progress=True,
        supervision='loop-closure',
    )
    lines = capsys.readouterr().err.splitlines()
    assert re.fullmatch(r'experiment: 100%\s*(\d+)/\1 \[.* steps/s\]', lines[-1]), lines[-1]
    assert document['supervision'] == 'loop-closure'
    for fold in document['loop_closures']:
        # most learning frames close a loop, and (Nordland: time-aligned runs) all rightly
        assert fold['confident'] > 0.5 * fold['learning_frames']
        assert fold['right'] == fold['confident']
    for run in document['runs']:
        assert run['training_frames'] < 900  # only the confident ones of the training frames
        assert run['ucs']['recall_at_100p'] >= run['uniform']['recall_at_100p'] - 0.01
