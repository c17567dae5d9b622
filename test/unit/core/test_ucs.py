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
UCS: the pieces on hand-made cases, then the multiplexer benchmarks of the UCS literature.

Budgets: Bernadó-Mansilla & Garrell (2003) and Orriols-Puig & Bernadó-Mansilla
(2008) report UCS reaching 100% on the 11-multiplexer within about 10-20k and
on the 20-multiplexer within about 50-100k explore iterations (figures read
from their learning curves, not a table). Here, with N = 800 / 2000 (the XCS
population sizes of Butz & Wilson for these problems), seed 0 reaches 100% at
about 6k (11-mux) and 35k (20-mux) iterations; the tests give 15k and 60k.
"""

import io
import time

import numpy as np
import pytest
from salience_ros.core.ucs import (
    multiplexer,
    multiplexer_labels,
    pack_bits,
    UCS,
    UCSParameters,
    unpack_bits,
)
from salience_ros.core.ucs.population import ACC, CORRECT, CS, EXP, FIT, NUM


def _all_11mux():
    X = ((np.arange(2048)[:, None] >> np.arange(10, -1, -1)) & 1).astype(bool)
    return X, multiplexer_labels(X, 3)


def test_multiplexer_labels():
    X = np.zeros((2, 6), dtype=bool)
    X[0, [0, 1, 5]] = True  # address 11 -> data bit 3 (column 5), set
    X[1, [1, 2]] = True  # address 01 -> data bit 1 (column 3), clear
    assert multiplexer_labels(X, 2).tolist() == [1, 0]


def test_pack_round_trip():
    rng = np.random.default_rng(0)
    bits = rng.random((5, 130)) < 0.5
    packed = pack_bits(bits, 3)
    assert packed.dtype == np.uint64 and packed.shape == (5, 3)
    assert np.array_equal(unpack_bits(packed, 130), bits)


def test_11_multiplexer_all_2048_instances_correct_within_15k_iterations():
    X, y = _all_11mux()
    model = UCS(11, 2, parameters=UCSParameters(population_size=800), seed=0)
    rng = np.random.default_rng(100)
    train = rng.random((15_000, 11)) < 0.5
    start = time.perf_counter()
    model.fit(train, multiplexer_labels(train, 3), iterations=15_000, order='cycle')
    rate = 15_000 / (time.perf_counter() - start)
    assert np.array_equal(model.predict(X), y)
    assert model.iterations == 15_000 and model.micro_classifiers <= 800
    assert model.macro_classifiers < 200  # generalised: far fewer than 2048 instances
    assert rate > 1000, f'{rate:.0f} iterations/s'


@pytest.mark.slow
def test_20_multiplexer_2000_held_out_instances_correct_within_60k_iterations():
    X_test, y_test = multiplexer(4, 2000, seed=99)
    model = UCS(20, 2, parameters=UCSParameters(population_size=2000), seed=0)
    rng = np.random.default_rng(1000)
    train = rng.random((60_000, 20)) < 0.5
    model.fit(train, multiplexer_labels(train, 4), iterations=60_000, order='cycle')
    assert np.array_equal(model.predict(X_test), y_test)
    assert model.micro_classifiers <= 2000


def _blank(n_inputs=4, **parameters):
    return UCS(n_inputs, 2, parameters=UCSParameters(**parameters), seed=0)


def _put(model, care, value, klass, *, exp=0, correct=0, fitness=0.01, num=1, cs=1.0):
    words = model._words
    row = model._add(
        pack_bits(np.asarray(care, bool), words)[0] if np.ndim(care) else care,
        pack_bits(np.asarray(value, bool), words)[0],
        klass,
        fitness,
    )
    s = model._stats[row]
    s[EXP], s[CORRECT], s[NUM], s[CS] = exp, correct, num, cs
    s[ACC] = correct / exp if exp else 1.0
    model._micro += num - 1
    return row


def test_accuracy_and_shared_fitness_update_by_hand():
    model = _blank(theta_ga=1e9, correct_set_subsumption=False, mam=False)
    # Three classifiers all matching x = 1010: two of class 1 (= [C]), one of class 0.
    a = _put(model, [1, 0, 0, 0], [1, 0, 0, 0], 1, exp=9, correct=9, fitness=0.5, num=2, cs=3.0)
    b = _put(model, [0, 0, 1, 0], [0, 0, 1, 0], 1, exp=3, correct=2, fitness=0.3, num=1, cs=2.0)
    c = _put(model, [0, 1, 0, 0], [0, 0, 0, 0], 0, exp=4, correct=1, fitness=0.2, num=1, cs=1.0)
    model.train([1, 0, 1, 0], 1)
    s = model._stats
    # Experience +1; correct +1 for [C]; accuracy = correct / experience (eq. 3).
    assert s[[a, b, c], EXP].tolist() == [10, 4, 5]
    assert s[[a, b, c], CORRECT].tolist() == [10, 3, 1]
    assert np.allclose(s[[a, b, c], ACC], [1.0, 0.75, 0.2])
    # kappa (eq. 4): a: 1 > acc0 -> 1; b: (0.75/0.99)^10; c: not in [C] -> 0.
    kb = (0.75 / 0.99) ** 10
    total = 1.0 * 2 + kb * 1
    # Relative accuracy (eq. 5) and F += beta (kappa' - F) (eq. 6).
    assert s[a, FIT] == pytest.approx(0.5 + 0.2 * (2 / total - 0.5))
    assert s[b, FIT] == pytest.approx(0.3 + 0.2 * (kb / total - 0.3))
    assert s[c, FIT] == pytest.approx(0.2 + 0.2 * (0.0 - 0.2))
    # cs += beta (|[C]| - cs) with |[C]| = 3 micro-classifiers; untouched outside [C].
    assert s[a, CS] == pytest.approx(3.0) and s[b, CS] == pytest.approx(2.2) and s[c, CS] == 1.0
    assert model.macro_classifiers == 3  # [C] was not empty: no covering


def test_covering_creates_a_matching_classifier_of_the_true_class():
    model = UCS(1000, 3, parameters=UCSParameters(p_hash=0.33), seed=1)
    x = np.random.default_rng(2).random(1000) < 0.5
    model.train(x, 2)
    pop = model.population
    assert model.macro_classifiers == 1 and pop.klass.tolist() == [2]
    assert np.all(pop.value[0] == (x & pop.care[0]))  # matches x
    assert 0.6 < pop.care[0].mean() < 0.74  # P(care) = 1 - P# = 0.67
    assert pop.experience[0] == 1 and pop.correct[0] == 1 and pop.accuracy[0] == 1.0
    model.train(x, 2)  # [C] not empty now: no new cover
    assert model.macro_classifiers == 1


def test_correct_set_subsumption_absorbs_more_specific_classifiers():
    model = _blank(theta_ga=1e9)
    general = _put(model, [1, 0, 0, 0], [1, 0, 0, 0], 1, exp=50, correct=50, fitness=0.5, num=2)
    _put(
        model, [1, 1, 0, 0], [1, 0, 0, 0], 1, exp=5, correct=5, num=3
    )  # more specific, same class
    _put(model, [0, 1, 0, 0], [0, 0, 0, 0], 1, exp=5, correct=5, num=1)  # not covered by `general`
    model.train([1, 0, 1, 0], 1)
    pop = model.population
    assert model.macro_classifiers == 2
    assert pop.numerosity[np.flatnonzero(pop.care[:, 0] & ~pop.care[:, 1])[0]] == 5
    assert model.micro_classifiers == pop.numerosity.sum() == 6
    assert general == 0


def test_ga_subsumption_needs_experience_accuracy_and_generality():
    model = _blank()
    parent = _put(model, [1, 0, 0, 0], [1, 0, 0, 0], 1, exp=30, correct=30)
    child_care, child_value = (
        pack_bits(np.array([1, 1, 0, 0], bool), 1)[0],
        pack_bits(np.array([1, 1, 0, 0], bool), 1)[0],
    )
    assert model._subsumes(parent, child_care, child_value, 1)
    assert not model._subsumes(parent, child_care, child_value, 0)  # other class
    other = pack_bits(np.array([0, 1, 0, 0], bool), 1)[0]
    assert not model._subsumes(parent, other, other, 1)  # not more specific
    model._stats[parent, EXP] = 10
    assert not model._subsumes(parent, child_care, child_value, 1)  # too young


def test_deletion_keeps_numerosity_at_most_n():
    model = UCS(11, 2, parameters=UCSParameters(population_size=60), seed=3)
    rng = np.random.default_rng(4)
    X = rng.random((1500, 11)) < 0.5
    y = multiplexer_labels(X, 3)
    for x, label in zip(X, y):
        model.train(x, label)
        assert model.micro_classifiers <= 60
    pop = model.population
    assert pop.numerosity.sum() == model.micro_classifiers and np.all(pop.numerosity >= 1)
    assert np.all((pop.value & ~pop.care) == False)  # noqa: E712


def _trained(seed, iterations=3000):
    model = UCS(11, 2, parameters=UCSParameters(population_size=400), seed=seed)
    X, y = multiplexer(3, 500, seed=5)
    return model.fit(X, y, iterations=iterations)


def test_same_seed_same_population_and_state_round_trip():
    first, second, other = _trained(7), _trained(7), _trained(8)
    a, b = first.state(), second.state()
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert (
        not np.array_equal(first.population.fitness, other.population.fitness)
        or first.macro_classifiers != other.macro_classifiers
    )
    buffer = io.BytesIO()
    np.savez(buffer, **a)
    buffer.seek(0)
    with np.load(buffer, allow_pickle=False) as loaded:
        restored = UCS.from_state(dict(loaded), parameters=UCSParameters(population_size=400))
    X, y = multiplexer(3, 300, seed=6)
    assert np.array_equal(restored.predict(X), first.predict(X))
    restored.fit(X, y, iterations=200)
    first.fit(X, y, iterations=200)
    assert np.array_equal(restored.population.fitness, first.population.fitness)


@pytest.mark.parametrize(
    'call, message',
    [
        (lambda: UCS(0, 2), 'input bits'),
        (lambda: UCS(4, 1), 'at least 2 classes'),
        (lambda: UCSParameters(beta=0.0), 'beta'),
        (lambda: UCSParameters(crossover='three_point'), 'crossover'),
        (lambda: UCSParameters(population_size=1.5), 'population_size'),
        (lambda: UCS(4, 2).train([1, 0, 1], 0), 'shape'),
        (lambda: UCS(4, 2).train([1, 0, 2, 0], 0), '0/1'),
        (lambda: UCS(4, 2).train([1, 0, 1, 0], 2), 'labels must be in'),
        (lambda: UCS(4, 2).fit(np.zeros((3, 4), bool), [0, 1, 0], iterations=-1), 'iterations'),
        (lambda: UCS(4, 2).fit(np.zeros((3, 4), bool), [0, 1], iterations=5), 'y must be'),
        (
            lambda: UCS(4, 2).fit(
                np.zeros((3, 4), bool), [0, 1, 0], iterations=5, order='shuffle'
            ),
            'order',
        ),
    ],
)
def test_invalid_inputs_are_refused_with_the_reason(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_options_are_keyword_only():
    with pytest.raises(TypeError):
        UCS(4, 2, UCSParameters())  # noqa
    with pytest.raises(TypeError):
        UCS(4, 2).fit(np.zeros((2, 4), bool), [0, 1], 10)  # noqa
