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

"""The UCS C kernels against the numpy reference: identical populations on fixed seeds."""

import numpy as np
import pytest
from salience_ros.core.regions import RegionGrid
from salience_ros.core.salience import _FrameTerms, SalienceLearner, SalienceParameters
from salience_ros.core.ucs import kernels_available, multiplexer, UCS, UCSParameters
from salience_ros.core.ucs.population import pack_bits

pytestmark = pytest.mark.skipif(
    bool(kernels_available()), reason=f'UCS kernels not built: {kernels_available()}'
)


def _assert_same_state(reference, fast):
    a, b = reference.state(), fast.state()
    assert sorted(a) == sorted(b)
    for key in a:
        assert a[key].shape == b[key].shape, key
        assert np.array_equal(a[key], b[key]), f'{key} differs'


def _pair(bits, classes, seed, **parameters):
    return [
        UCS(bits, classes, parameters=UCSParameters(**parameters), seed=seed, backend=backend)
        for backend in ('numpy', 'c')
    ]


@pytest.mark.parametrize(
    'address, population, iterations, order, options',
    [
        (3, 800, 4000, 'cycle', {}),
        (3, 400, 3000, 'random', {'crossover': 'uniform'}),
        (4, 2000, 2500, 'random', {}),
        (3, 300, 3000, 'cycle', {'ga_subsumption': False, 'mam': False, 'p_hash': 0.6}),
        (2, 120, 3000, 'random', {'correct_set_subsumption': False, 'theta_ga': 5.0}),
    ],
)
def test_the_kernels_leave_the_references_population_on_the_multiplexers(
    address, population, iterations, order, options
):
    X, y = multiplexer(address, 3000, seed=address)
    for seed in (0, 1):
        reference, fast = _pair(X.shape[1], 2, seed, population_size=population, **options)
        assert (reference.backend, fast.backend) == ('numpy', 'c')
        reference.fit(X, y, iterations=iterations, order=order)
        fast.fit(X, y, iterations=iterations, order=order)
        assert fast.macro_classifiers > 10
        _assert_same_state(reference, fast)


def test_class_mutation_over_three_classes_and_single_train_steps_agree():
    rng = np.random.default_rng(5)
    X = rng.random((500, 9)) < 0.5
    y = X[:, 0].astype(int) + X[:, 1].astype(int)  # 0, 1 or 2
    reference, fast = _pair(
        9, 3, 3, population_size=200, mutate_class=True, mutation_probability=0.2
    )
    for i in range(1500):
        for model in (reference, fast):
            model.train(X[i % 500], int(y[i % 500]))
    _assert_same_state(reference, fast)


def test_a_state_saved_by_one_backend_continues_on_the_other_as_one_run():
    X, y = multiplexer(3, 1500, seed=9)  # cycled: 3000 iterations = two fits of 1500
    parameters = UCSParameters(population_size=500)
    straight = UCS(11, 2, parameters=parameters, seed=4, backend='c')
    straight.fit(X, y, iterations=3000, order='cycle')
    first = UCS(11, 2, parameters=parameters, seed=4, backend='c')
    first.fit(X, y, iterations=1500, order='cycle')
    second = UCS.from_state(first.state(), parameters=parameters, backend='numpy')
    second.fit(X, y, iterations=1500, order='cycle')
    _assert_same_state(straight, second)


def _frames(count, templates, seed):
    rng = np.random.default_rng(seed)
    base = rng.random((templates, 18)).astype(np.float32) + 0.5
    for frame in range(count):
        differences = base * (0.5 + rng.random((templates, 18)).astype(np.float32))
        place = (frame * 7) % templates
        differences[place, 3:9] *= 0.3  # regions 3..8 recognise the place
        correct = np.zeros(templates, dtype=bool)
        correct[max(0, place - 1):place + 2] = True
        yield differences, correct


@pytest.mark.parametrize(
    'mode, threshold, settings',
    [
        ('zscore', 3.0, {}),
        ('relative', 0.8, {}),
        ('absolute', 0.5, {}),
        # few rules measured (ties in fitness decide), a small [M] enough to skip covering
        ('zscore', 3.0, {'contribution_rules': 2, 'min_match_set': 3}),
    ],
)
def test_the_salience_learner_learns_the_same_on_either_backend(mode, threshold, settings):
    # The C learner trains a frame in one call once [M] is large enough, and covers in Python.
    grid = RegionGrid(32, 64, rows=3, cols=6)
    parameters = SalienceParameters(threshold_mode=mode, threshold=threshold, **settings)
    learners = [
        SalienceLearner(grid, parameters=parameters, seed=2, backend=backend)
        for backend in ('numpy', 'c')
    ]
    for differences, correct in _frames(800, 200, seed=1):
        for learner in learners:
            learner.train(differences, correct)
    assert learners[1].frames_matched > 100
    _assert_same_state(*learners)
    assert np.array_equal(learners[0].region_weights(), learners[1].region_weights())


def test_an_unknown_backend_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match="backend must be one of auto, c, numpy, got 'fast'"):
        UCS(11, 2, backend='fast')


def _learner_pair(grid, **parameters):
    return [
        SalienceLearner(grid, parameters=SalienceParameters(**parameters), seed=3, backend=b)
        for b in ('numpy', 'c')
    ]


def _numpy_frame_terms(learner, D, largest):
    return learner._frame_terms(D, largest)


def _c_frame_terms(learner, D, largest):
    """Return the C learner's frame terms, as ``salience_train_frame`` computes them first."""
    bound, limit = learner._scale_bounds(D, largest)
    region_major, S, G, exponent = learner._steps.frame_terms(D, largest=bound, limit_log2=limit)
    return _FrameTerms(region_major, S, G, 2.0**exponent)


@pytest.mark.parametrize(
    'rows, cols, templates, magnitude',
    [
        (3, 6, 1031, 1.0),  # tiles and lanes with remainders
        (4, 6, 7, 1.0),  # 24 regions: four lookup tables; fewer templates than a lane
        (1, 5, 600, 1e-30),  # one table; tiny differences: the scale is large
        (3, 6, 1, 1e25),  # one template; huge differences: the scale is small
    ],
)
def test_the_salience_frame_steps_agree_with_their_numpy_twins_to_the_bit(
    rows, cols, templates, magnitude
):
    grid = RegionGrid(30, 60, rows=rows, cols=cols)
    rng = np.random.default_rng(templates)
    D = (rng.random((templates, grid.size)) * magnitude).astype(np.float32)
    D[templates // 2] = D[0]  # a tie: the first of equal templates wins
    D[:, 0] = 0.0  # a region that never differs
    correct = np.zeros(templates, dtype=bool)
    correct[templates // 3:templates // 3 + 3] = True
    care = rng.random((300, grid.size)) < 0.5
    care[0] = False  # a condition of no region
    care[1] = True
    reference, fast = _learner_pair(grid)
    assert fast._steps is not None and reference._steps is None
    largest = float(D.max())
    numpy_terms, c_terms = reference._frame_terms(D, largest), _c_frame_terms(fast, D, largest)
    for a, b in zip(numpy_terms, c_terms):
        assert np.array_equal(a, b)
    assert c_terms.region_major.max() < 2**24 and np.all(c_terms.region_major % 1 == 0)
    packed = pack_bits(care, reference._words)
    numpy_flags, c_flags = (
        learner._evaluate(terms, packed, correct)
        for learner, terms in ((reference, numpy_terms), (fast, c_terms))
    )
    for numpy_flag, c_flag in zip(numpy_flags, c_flags):
        assert np.array_equal(numpy_flag, c_flag)
    assert not c_flags[0][0]
    for mode, threshold in (('relative', 0.9), ('absolute', 0.5 * magnitude)):
        pair = _learner_pair(grid, threshold_mode=mode, threshold=threshold)
        flags = [learner._evaluate(terms(learner, D, largest), packed, correct)
                 for learner, terms in zip(pair, (_numpy_frame_terms, _c_frame_terms))]
        assert np.array_equal(flags[0][0], flags[1][0]), mode
    fast._care[: len(care)] = reference._care[: len(care)] = packed[: fast._care.shape[0]]
    rules = np.arange(8)
    np.testing.assert_array_equal(
        reference._contributions(numpy_terms, correct, rules),
        fast._steps.contributions(c_terms, np.flatnonzero(correct), fast._care[rules]),
    )


def test_the_salience_learner_refuses_differences_that_could_overflow():
    learner = SalienceLearner(RegionGrid(30, 60, rows=3, cols=6))
    correct = np.ones(4, dtype=bool)
    for bad in (np.inf, np.nan, 1e31, -1.0):
        D = np.ones((4, 18), dtype=np.float32)
        D[2, 5] = bad
        with pytest.raises(ValueError, match='finite, >= 0 and at most 1e'):
            learner.train(D, correct)
