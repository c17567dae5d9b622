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
UCS: the supervised, accuracy-based Michigan learning classifier system.

Over 600 lines on purpose: the classifier system is one algorithm whose steps (match, covering,
updates, GA, subsumption, deletion) share the population arrays; split, each piece would need
the others' internals.

Implemented from the descriptions in

* [BG03] E. Bernadó-Mansilla and J. M. Garrell-Guiu, "Accuracy-based learning
  classifier systems: models, analysis and applications to classification
  tasks", Evolutionary Computation 11(3), 2003;
* [OB08] A. Orriols-Puig and E. Bernadó-Mansilla, "Revisiting UCS: description,
  fitness sharing, and comparison with XCS", IWLCS 2007 (LNAI 4998), 2008;
* [BW01] M. V. Butz and S. W. Wilson, "An algorithmic description of XCS",
  Soft Computing 6, 2002 (deletion, subsumption, niche mutation, N for the
  multiplexers); [BSG03] Butz, Sastry and Goldberg, "Tournament selection in
  XCS", GECCO 2003 (tournament of a fraction tau of the set);
* the salience paper's section 2.5 (eq. 3-6) and Algorithm 1.

One training iteration (:meth:`UCS.train`): build the match set [M] of every
classifier whose condition matches the input; [C] = those of [M] predicting the
true class; cover when [C] is empty; update experience, accuracy (eq. 3), the
correct-set size estimate and the shared fitness (eq. 4-6) of [M]; correct-set
subsumption; the GA on [C] when the numerosity-weighted mean time since its last
GA exceeds theta_GA; finally delete until the numerosity sum is <= N.

The population is a struct of arrays, fixed capacity N + 3 (one covering
classifier and two children can exceed N until the deletions at the end of the
iteration). Conditions are ternary strings over binary inputs packed into
``uint64`` words: ``care`` (1 = the bit is specified) and ``value`` (the
specified bit, 0 where not cared). Matching is ``((x ^ value) & care) == 0`` for
all classifiers in one numpy step.

The same machinery (:class:`ClassifierPopulation`) serves the region-salience
learner (:mod:`salience_ros.core.salience`), which supplies its own matching and
covering and uses the care bits as "region used" flags.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    'UCSParameters',
    'UCS',
    'ClassifierPopulation',
    'PopulationArrays',
    'pack_bits',
    'unpack_bits',
    'multiplexer',
    'multiplexer_labels',
]

# Columns of the float64 statistics matrix (one gather/scatter updates a whole set).
EXP, CORRECT, ACC, FIT, NUM, CS, TS = range(7)
_STAT_COLUMNS = 7


@dataclass(frozen=True)
class UCSParameters:
    """
    Every UCS parameter, with its literature default and source.

    ``population_size`` (N): maximum sum of numerosities. 2000 is the XCS value for the
    20-multiplexer [BW01]; 800 is the one for the 11-multiplexer. ``acc0`` = 0.99, ``nu`` = 10,
    ``beta`` = 0.2: accuracy threshold, accuracy exponent and learning rate of eq. 4-6 [OB08;
    salience paper 3.3]. ``theta_ga`` = 25: GA when the mean time since the last GA in [C] exceeds
    it [OB08, BW01]. ``tournament_fraction`` (tau) = 0.4: fraction of [C]'s micro-classifiers in
    the tournament [OB08, BSG03]. ``crossover_probability`` (chi) = 0.8 and ``crossover``
    "two_point" (or "uniform") [OB08]. ``mutation_probability`` (mu) = 0.04 per bit: niche
    mutation, a cared bit becomes don't-care and a don't-care takes the input's value [BW01, OB08].
    ``mutate_class`` = False: the class is not mutated, so children of [C] keep its class; True
    mutates it with probability mu to a random other class (an option of [BG03]). ``theta_sub`` =
    20: experience needed to subsume; a subsumer also needs acc > acc0 [OB08]. ``ga_subsumption``,
    ``correct_set_subsumption`` = True [OB08]. ``theta_del`` = 20, ``delta`` = 0.1: deletion vote
    cs * num, raised by mean(F/num) / (F/num) for experienced classifiers with F/num < delta * mean
    [BW01, OB08]. ``p_hash`` (P#) = 0.33: covering don't-care probability [BW01, multiplexer runs].
    ``initial_fitness`` = 0.01: fitness of covered and GA classifiers. With fitness sharing a
    niche's fitness sums to about 1, so the salience paper's F = 1 (section 2.5) would let an
    untried classifier outvote a whole niche; 0.01 is the XCS value F_I [BW01]. ``vote_exponent`` =
    1: test-mode vote weight of a macro-classifier is F**exponent, summed per class over [M]. F is
    the shared fitness, which already grows with numerosity (eq. 5), so it is not multiplied by num
    again [OB08, sharing]. ``mam`` = True: moyenne adaptive modifiée for the cs estimate while exp
    < 1/beta [BW01].
    """

    population_size: int = 2000
    acc0: float = 0.99
    nu: float = 10.0
    beta: float = 0.2
    theta_ga: float = 25.0
    tournament_fraction: float = 0.4
    crossover_probability: float = 0.8
    crossover: str = 'two_point'
    mutation_probability: float = 0.04
    mutate_class: bool = False
    theta_sub: float = 20.0
    ga_subsumption: bool = True
    correct_set_subsumption: bool = True
    theta_del: float = 20.0
    delta: float = 0.1
    p_hash: float = 0.33
    initial_fitness: float = 0.01
    vote_exponent: float = 1.0
    mam: bool = True

    def __post_init__(self) -> None:
        if int(self.population_size) != self.population_size or self.population_size < 2:
            raise ValueError(
                f'population_size must be an integer >= 2, got {self.population_size}'
            )
        for name in (
            'acc0',
            'tournament_fraction',
            'crossover_probability',
            'mutation_probability',
            'delta',
            'p_hash',
        ):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f'{name} must be in [0, 1], got {value}')
        if not 0.0 < self.beta <= 1.0:
            raise ValueError(f'beta must be in (0, 1], got {self.beta}')
        if self.tournament_fraction == 0.0:
            raise ValueError('tournament_fraction must be > 0')
        for name in ('nu', 'theta_ga', 'theta_sub', 'theta_del', 'vote_exponent'):
            if not 0.0 <= getattr(self, name) < np.inf:
                raise ValueError(f'{name} must be finite and >= 0, got {getattr(self, name)}')
        if not 0.0 < self.initial_fitness < np.inf:
            raise ValueError(f'initial_fitness must be finite and > 0, got {self.initial_fitness}')
        if self.crossover not in ('two_point', 'uniform'):
            raise ValueError(f"crossover must be 'two_point' or 'uniform', got {self.crossover!r}")


@dataclass(frozen=True)
class PopulationArrays:
    """
    A copy of the population, one row per macro-classifier.

    ``care``/``value``: (n, bits) bool conditions (value is False where not cared);
    ``klass``: predicted class; ``experience``, ``correct``: counts; ``accuracy``
    = correct / experience; ``fitness``: shared fitness; ``numerosity``;
    ``cs``: correct-set size estimate (micro-classifiers); ``timestamp``: iteration of the last GA.
    """

    care: np.ndarray
    value: np.ndarray
    klass: np.ndarray
    experience: np.ndarray
    correct: np.ndarray
    accuracy: np.ndarray
    fitness: np.ndarray
    numerosity: np.ndarray
    cs: np.ndarray
    timestamp: np.ndarray


def pack_bits(bits: np.ndarray, words: int) -> np.ndarray:
    """Pack (..., n) bools little-endian into (..., words) ``uint64``."""
    bits = np.asarray(bits, dtype=bool)
    pad = words * 64 - bits.shape[-1]
    if pad:
        bits = np.concatenate((bits, np.zeros(bits.shape[:-1] + (pad,), dtype=bool)), axis=-1)
    packed = np.packbits(bits, axis=-1, bitorder='little')
    return np.ascontiguousarray(packed).view('<u8').astype(np.uint64, copy=False)


def unpack_bits(words: np.ndarray, n: int) -> np.ndarray:
    """Inverse of :func:`pack_bits`: (..., words) ``uint64`` -> (..., n) bool."""
    words = np.ascontiguousarray(np.asarray(words, dtype='<u8'))
    as_bytes = words.view(np.uint8)
    return np.unpackbits(as_bytes, axis=-1, bitorder='little')[..., :n].astype(bool)


class ClassifierPopulation:
    """
    The UCS machinery shared by :class:`UCS` and the salience learner.

    Holds the struct-of-arrays population and does parameter update, correct-set
    and GA subsumption, the GA (tournament selection, crossover, niche mutation)
    and deletion. Subclasses decide matching and covering.
    """

    def __init__(self, n_bits: int, n_classes: int, *, parameters: UCSParameters, seed) -> None:
        if not isinstance(parameters, UCSParameters):
            raise ValueError(f'parameters must be UCSParameters, got {type(parameters).__name__}')
        if int(n_bits) != n_bits or n_bits < 1:
            raise ValueError(f'the number of input bits must be an integer >= 1, got {n_bits}')
        if int(n_classes) != n_classes or n_classes < 1:
            raise ValueError(f'the number of classes must be an integer >= 1, got {n_classes}')
        self.parameters = parameters
        self.n_bits = int(n_bits)
        self.n_classes = int(n_classes)
        self._words = -(-self.n_bits // 64)
        self._rng = np.random.default_rng(seed)
        capacity = int(parameters.population_size) + 3
        self._care = np.zeros((capacity, self._words), dtype=np.uint64)
        self._value = np.zeros((capacity, self._words), dtype=np.uint64)
        self._class = np.zeros(capacity, dtype=np.int64)
        self._stats = np.zeros((capacity, _STAT_COLUMNS), dtype=np.float64)
        self._size = 0
        self._micro = 0
        self._iterations = 0
        self._full_word = pack_bits(np.ones(self.n_bits, dtype=bool), self._words)
        # Two-point crossover segment masks: bits [0, k) for k = 0..n_bits.
        prefix = np.arange(self.n_bits + 1)[:, None] > np.arange(self.n_bits)[None, :]
        self._prefix_masks = pack_bits(prefix, self._words)

    # -- views -------------------------------------------------------------
    @property
    def iterations(self) -> int:
        """Training iterations done."""
        return self._iterations

    @property
    def macro_classifiers(self) -> int:
        """Distinct classifiers in the population."""
        return self._size

    @property
    def micro_classifiers(self) -> int:
        """Sum of numerosities (<= N after every iteration)."""
        return self._micro

    @property
    def population(self) -> PopulationArrays:
        """Return a copy of the population's arrays (see :class:`PopulationArrays`)."""
        n = self._size
        s = self._stats[:n]
        return PopulationArrays(
            care=unpack_bits(self._care[:n], self.n_bits),
            value=unpack_bits(self._value[:n], self.n_bits),
            klass=self._class[:n].copy(),
            experience=s[:, EXP].astype(np.int64),
            correct=s[:, CORRECT].astype(np.int64),
            accuracy=s[:, ACC].copy(),
            fitness=s[:, FIT].copy(),
            numerosity=s[:, NUM].astype(np.int64),
            cs=s[:, CS].copy(),
            timestamp=s[:, TS].astype(np.int64),
        )

    # -- saving ------------------------------------------------------------
    def _core_state(self) -> dict:
        n = self._size
        return {
            'care': self._care[:n].copy(),
            'value': self._value[:n].copy(),
            'klass': self._class[:n].copy(),
            'stats': self._stats[:n].copy(),
            'iterations': np.int64(self._iterations),
            'rng_state': _rng_state_array(self._rng),
        }

    def _load_core_state(self, state: dict) -> None:
        care = np.asarray(state['care'], dtype=np.uint64)
        n = care.shape[0]
        if care.shape[1:] != (self._words,) or n > self._care.shape[0]:
            raise ValueError(
                f'state population {care.shape} does not fit {self._words} words, '
                f'capacity {self._care.shape[0]}'
            )
        stats = np.asarray(state['stats'], dtype=np.float64)
        if stats.shape != (n, _STAT_COLUMNS):
            raise ValueError(
                f'state stats have shape {stats.shape}, expected {(n, _STAT_COLUMNS)}'
            )
        self._care[:n] = care
        self._value[:n] = np.asarray(state['value'], dtype=np.uint64)
        self._class[:n] = np.asarray(state['klass'], dtype=np.int64)
        self._stats[:n] = stats
        self._size = n
        self._micro = int(round(stats[:, NUM].sum()))
        self._iterations = int(state['iterations'])
        _set_rng_state(self._rng, np.asarray(state['rng_state']))

    # -- population edits ----------------------------------------------------
    def _add(self, care: np.ndarray, value: np.ndarray, klass: int, fitness: float) -> int:
        i = self._size
        self._care[i] = care
        self._value[i] = value
        self._class[i] = klass
        row = self._stats[i]
        row[:] = 0.0
        row[ACC] = 1.0
        row[FIT] = fitness
        row[NUM] = 1.0
        row[CS] = 1.0
        row[TS] = self._iterations
        self._size += 1
        self._micro += 1
        return i

    def _remove(self, i: int) -> None:
        last = self._size - 1
        if i != last:
            self._care[i] = self._care[last]
            self._value[i] = self._value[last]
            self._class[i] = self._class[last]
            self._stats[i] = self._stats[last]
        self._size = last

    def _remove_many(self, rows: np.ndarray) -> None:
        keep = np.ones(self._size, dtype=bool)
        keep[rows] = False
        n = int(keep.sum())
        for array in (self._care, self._value, self._class, self._stats):
            array[:n] = array[: self._size][keep]
        self._size = n

    # -- update (eq. 3-6) -----------------------------------------------------
    def _update(self, match: np.ndarray, in_correct: np.ndarray) -> np.ndarray:
        """Update [M] (row indices ``match``; ``in_correct`` flags [C]); return [C]'s rows."""
        p = self.parameters
        s = self._stats[match]
        s[:, EXP] += 1.0
        s[:, CORRECT] += in_correct
        accuracy = s[:, CORRECT] / s[:, EXP]
        s[:, ACC] = accuracy
        kappa = np.where(accuracy > p.acc0, 1.0, (accuracy / p.acc0) ** p.nu)
        kappa *= in_correct
        kappa *= s[:, NUM]
        total = kappa.sum()
        if total > 0.0:
            kappa /= total
        s[:, FIT] += p.beta * (kappa - s[:, FIT])
        correct_rows = match[in_correct]
        c = s[in_correct]
        correct_size = c[:, NUM].sum()
        if p.mam:
            rate = np.maximum(p.beta, 1.0 / c[:, EXP])
        else:
            rate = p.beta
        c[:, CS] += rate * (correct_size - c[:, CS])
        s[in_correct] = c
        self._stats[match] = s
        return correct_rows

    # -- subsumption -----------------------------------------------------------
    def _could_subsume(self, rows) -> np.ndarray:
        s = self._stats[rows]
        return (s[..., EXP] > self.parameters.theta_sub) & (s[..., ACC] > self.parameters.acc0)

    def _correct_set_subsumption(self, correct_rows: np.ndarray) -> None:
        able = self._could_subsume(correct_rows)
        if not able.any():
            return
        candidates = correct_rows[able]
        generality = np.bitwise_count(self._care[candidates]).sum(axis=1)
        # Most general subsumer: fewest cared bits; ties to the first (random order of rows).
        subsumer = int(candidates[np.argmin(generality)])
        care, value = self._care[subsumer], self._value[subsumer]
        others = correct_rows[correct_rows != subsumer]
        if others.size == 0:
            return
        other_care = self._care[others]
        covers = np.all((care & ~other_care) == 0, axis=1) & np.all(
            ((self._value[others] ^ value) & care) == 0, axis=1
        )
        covers &= np.any(other_care != care, axis=1)
        covers &= self._class[others] == self._class[subsumer]
        if not covers.any():
            return
        gone = others[covers]
        self._stats[subsumer, NUM] += self._stats[gone, NUM].sum()
        self._remove_many(gone)

    def _subsumes(self, parent: int, care: np.ndarray, value: np.ndarray, klass: int) -> bool:
        if self._class[parent] != klass or not self._could_subsume(parent):
            return False
        pc = self._care[parent]
        return bool(
            np.all((pc & ~care) == 0)
            and np.all(((self._value[parent] ^ value) & pc) == 0)
            and np.any(pc != care)
        )

    # -- GA --------------------------------------------------------------------
    def _run_ga_if_due(self, correct_rows: np.ndarray, x_packed: np.ndarray) -> None:
        s = self._stats[correct_rows]
        num = s[:, NUM]
        mean_stamp = float(s[:, TS] @ num) / float(num.sum())
        if self._iterations - mean_stamp <= self.parameters.theta_ga:
            return
        self._stats[correct_rows, TS] = self._iterations
        self._genetic_algorithm(correct_rows, x_packed)

    def _select(self, rows: np.ndarray) -> int:
        """
        Tournament: each micro-classifier of [C] enters with probability tau.

        Best fitness wins.
        """
        s = self._stats[rows]
        tau = self.parameters.tournament_fraction
        entered = self._rng.random(rows.size) < 1.0 - (1.0 - tau) ** s[:, NUM]
        if not entered.any():
            return int(rows[self._rng.integers(rows.size)])
        fitness = np.where(entered, s[:, FIT], -np.inf)
        return int(rows[np.argmax(fitness)])

    def _genetic_algorithm(self, correct_rows: np.ndarray, x_packed: np.ndarray) -> None:
        p, rng = self.parameters, self._rng
        a, b = self._select(correct_rows), self._select(correct_rows)
        care = np.stack((self._care[a], self._care[b]))
        value = np.stack((self._value[a], self._value[b]))
        klass = [int(self._class[a]), int(self._class[b])]
        if rng.random() < p.crossover_probability:
            if p.crossover == 'two_point':
                i, j = sorted(rng.integers(0, self.n_bits + 1, size=2))
                segment = self._prefix_masks[j] & ~self._prefix_masks[i]
            else:
                segment = pack_bits(rng.random(self.n_bits) < 0.5, self._words)
            swap_care = (care[0] ^ care[1]) & segment
            swap_value = (value[0] ^ value[1]) & segment
            care ^= swap_care
            value ^= swap_value
        flips = pack_bits(rng.random((2, self.n_bits)) < p.mutation_probability, self._words)
        care ^= flips
        value = (value & ~flips) | (x_packed & flips & care)
        value &= care
        if p.mutate_class and self.n_classes > 1:
            for k in range(2):
                if rng.random() < p.mutation_probability:
                    klass[k] = int((klass[k] + rng.integers(1, self.n_classes)) % self.n_classes)
        self._repair_children(care, value)
        for k in range(2):
            self._insert_child(care[k], value[k], klass[k], (a, b))

    def _repair_children(self, care: np.ndarray, value: np.ndarray) -> None:
        """Fix (2, words) child conditions in place before insertion (UCS: nothing to fix)."""

    def _insert_child(
        self, care: np.ndarray, value: np.ndarray, klass: int, parents: tuple[int, int]
    ) -> None:
        if self.parameters.ga_subsumption:
            for parent in parents:
                if self._subsumes(parent, care, value, klass):
                    self._stats[parent, NUM] += 1.0
                    self._micro += 1
                    return
        n = self._size
        same = np.all(self._care[:n] == care, axis=1) & np.all(self._value[:n] == value, axis=1)
        same &= self._class[:n] == klass
        if same.any():
            self._stats[int(np.argmax(same)), NUM] += 1.0
            self._micro += 1
            return
        self._add(care, value, klass, self.parameters.initial_fitness)

    # -- deletion --------------------------------------------------------------
    def _delete_excess(self) -> None:
        p, limit = self.parameters, int(self.parameters.population_size)
        while self._micro > limit:
            s = self._stats[: self._size]
            num, fitness = s[:, NUM], s[:, FIT]
            mean = fitness.sum() / self._micro
            per_micro = fitness / num
            vote = s[:, CS] * num
            weak = (s[:, EXP] > p.theta_del) & (per_micro < p.delta * mean)
            if weak.any():
                vote[weak] *= mean / np.maximum(per_micro[weak], 1e-300)
            cumulative = np.cumsum(vote)
            pick = int(
                np.searchsorted(cumulative, self._rng.random() * cumulative[-1], side='right')
            )
            pick = min(pick, self._size - 1)
            self._micro -= 1
            if num[pick] > 1.0:
                s[pick, NUM] -= 1.0
            else:
                self._remove(pick)

    # -- one iteration given [M] ------------------------------------------------
    def _learn(self, match: np.ndarray, in_correct: np.ndarray, x_packed: np.ndarray) -> None:
        """Update, subsume, GA and delete for one instance whose [M]/[C] are known."""
        self._iterations += 1
        correct_rows = self._update(match, in_correct)
        if correct_rows.size:
            if self.parameters.correct_set_subsumption:
                before = self._size
                self._correct_set_subsumption(correct_rows)
                if self._size != before:
                    correct_rows = None
            if correct_rows is None:
                correct_rows = self._current_correct_rows(x_packed)
            if correct_rows.size:
                self._run_ga_if_due(correct_rows, x_packed)
        self._delete_excess()

    def _current_correct_rows(
        self, x_packed: np.ndarray
    ) -> np.ndarray:  # pragma: no cover - overridden
        raise NotImplementedError


def _rng_state_array(rng: np.random.Generator) -> np.ndarray:
    """
    Return the PCG64 state as a uint64 vector for np.savez.

    State hi/lo, inc hi/lo, has_uint32, uinteger.
    """
    state = rng.bit_generator.state
    if state['bit_generator'] != 'PCG64':
        raise ValueError(f'only PCG64 generators can be saved, got {state["bit_generator"]}')
    mask = (1 << 64) - 1
    s, inc = state['state']['state'], state['state']['inc']
    return np.array(
        [s >> 64, s & mask, inc >> 64, inc & mask, state['has_uint32'], state['uinteger']],
        dtype=np.uint64,
    )


def _set_rng_state(rng: np.random.Generator, words: np.ndarray) -> None:
    w = [int(v) for v in np.asarray(words, dtype=np.uint64)]
    if len(w) != 6:
        raise ValueError(f'rng_state must have 6 words, got {len(w)}')
    rng.bit_generator.state = {
        'bit_generator': 'PCG64',
        'state': {'state': (w[0] << 64) | w[1], 'inc': (w[2] << 64) | w[3]},
        'has_uint32': w[4],
        'uinteger': w[5],
    }


class UCS(ClassifierPopulation):
    """
    UCS over ``n_inputs`` binary inputs and ``n_classes`` classes (labels 0..n_classes-1).

    ``train(x, label)`` is one explore iteration; ``fit`` runs many;
    ``predict`` is test mode (no learning): the class with the largest sum of
    F**vote_exponent over [M]; an input no classifier matches gets the most
    frequent training label.
    """

    def __init__(
        self, n_inputs: int, n_classes: int, *, parameters: UCSParameters = UCSParameters(), seed=0
    ) -> None:
        super().__init__(n_inputs, n_classes, parameters=parameters, seed=seed)
        if self.n_classes < 2:
            raise ValueError(f'UCS needs at least 2 classes, got {n_classes}')
        self._label_counts = np.zeros(self.n_classes, dtype=np.int64)

    @property
    def n_inputs(self) -> int:
        return self.n_bits

    # -- input checks ----------------------------------------------------------
    def _pack_inputs(self, X, *, name: str = 'X') -> np.ndarray:
        X = np.asarray(X)
        if X.ndim != 2 or X.shape[1] != self.n_bits:
            raise ValueError(
                f'{name} must be (samples, {self.n_bits}) binary, got shape {X.shape}'
            )
        if X.dtype != bool:
            if not np.all((X == 0) | (X == 1)):
                raise ValueError(f'{name} must hold only 0/1 or bools')
            X = X.astype(bool)
        return pack_bits(X, self._words)

    def _check_labels(self, y, count: int) -> np.ndarray:
        y = np.asarray(y)
        if y.shape != (count,):
            raise ValueError(f'y must be ({count},) labels, got shape {y.shape}')
        if not np.issubdtype(y.dtype, np.integer):
            if not np.all(np.equal(np.mod(y, 1), 0)):
                raise ValueError('labels must be integers')
        y = y.astype(np.int64)
        if count and (y.min() < 0 or y.max() >= self.n_classes):
            raise ValueError(
                f'labels must be in 0..{self.n_classes - 1}, got {y.min()}..{y.max()}'
            )
        return y

    # -- matching / covering -----------------------------------------------------
    def _match_rows(self, x_packed: np.ndarray) -> np.ndarray:
        n = self._size
        if self._words == 1:
            mismatch = (self._value[:n, 0] ^ x_packed[0]) & self._care[:n, 0]
            return np.flatnonzero(mismatch == 0)
        mismatch = (self._value[:n] ^ x_packed) & self._care[:n]
        return np.flatnonzero(~mismatch.any(axis=1))

    def _current_correct_rows(self, x_packed: np.ndarray) -> np.ndarray:
        rows = self._match_rows(x_packed)
        return rows[self._class[rows] == self._label]

    def _cover(self, x_packed: np.ndarray, label: int) -> int:
        care = pack_bits(self._rng.random(self.n_bits) >= self.parameters.p_hash, self._words)
        return self._add(care, x_packed & care, label, self.parameters.initial_fitness)

    def _train_packed(self, x_packed: np.ndarray, label: int) -> None:
        self._label = label
        self._label_counts[label] += 1
        match = self._match_rows(x_packed)
        in_correct = self._class[match] == label
        if not in_correct.any():
            match = np.append(match, self._cover(x_packed, label))
            in_correct = np.append(in_correct, True)
        self._learn(match, in_correct, x_packed)

    # -- public API --------------------------------------------------------------
    def train(self, x, label: int) -> None:
        """
        Run one explore iteration on input ``x`` with its class ``label``.

        ``x``: n_inputs bools or 0/1.
        """
        x_packed = self._pack_inputs(np.asarray(x).reshape(1, -1), name='x')[0]
        self._train_packed(x_packed, int(self._check_labels(np.asarray([label]), 1)[0]))

    def fit(self, X, y, *, iterations: int, order: str = 'random') -> 'UCS':
        """
        Run ``iterations`` explore iterations over the instances ``X`` with labels ``y``.

        ``order``: "random" draws an instance uniformly each iteration (the
        multiplexer protocol); "cycle" goes through them in order, repeatedly.
        """
        packed = self._pack_inputs(X)
        labels = self._check_labels(y, packed.shape[0])
        if int(iterations) != iterations or iterations < 0:
            raise ValueError(f'iterations must be an integer >= 0, got {iterations}')
        if packed.shape[0] == 0:
            raise ValueError('X has no instances')
        if order == 'random':
            picks = self._rng.integers(0, packed.shape[0], size=int(iterations))
        elif order == 'cycle':
            picks = np.arange(int(iterations)) % packed.shape[0]
        else:
            raise ValueError(f"order must be 'random' or 'cycle', got {order!r}")
        label_list = labels.tolist()
        for k in picks.tolist():
            self._train_packed(packed[k], label_list[k])
        return self

    def class_votes(self, X, *, chunk: int = 4096) -> np.ndarray:
        """Test-mode votes, (samples, n_classes) sums of F**vote_exponent over [M]."""
        packed = self._pack_inputs(X)
        n = self._size
        weight = self._stats[:n, FIT] ** self.parameters.vote_exponent
        onehot = np.zeros((n, self.n_classes))
        onehot[np.arange(n), self._class[:n]] = weight
        votes = np.zeros((packed.shape[0], self.n_classes))
        care, value = self._care[:n], self._value[:n]
        for start in range(0, packed.shape[0], chunk):
            block = packed[start:start + chunk]
            mismatch = (block[:, None, :] ^ value[None]) & care[None]
            matched = ~mismatch.any(axis=2)
            votes[start:start + chunk] = matched @ onehot
        return votes

    def predict(self, X) -> np.ndarray:
        """Test mode: the most voted class of each row of ``X`` (int64)."""
        votes = self.class_votes(X)
        labels = np.argmax(votes, axis=1)
        unmatched = ~np.any(votes > 0, axis=1)
        labels[unmatched] = int(np.argmax(self._label_counts))
        return labels.astype(np.int64)

    def state(self) -> dict:
        """
        Return the population, counters and generator state as numpy arrays.

        np.savez-safe, no pickle.
        """
        document = self._core_state()
        document['label_counts'] = self._label_counts.copy()
        document['shape'] = np.array([self.n_bits, self.n_classes], dtype=np.int64)
        return document

    @classmethod
    def from_state(cls, state, *, parameters: UCSParameters = UCSParameters()) -> 'UCS':
        n_bits, n_classes = (int(v) for v in np.asarray(state['shape']))
        model = cls(n_bits, n_classes, parameters=parameters)
        model._load_core_state(state)
        model._label_counts = np.asarray(state['label_counts'], dtype=np.int64).copy()
        return model


def multiplexer(address_bits: int, count: int, *, seed) -> tuple[np.ndarray, np.ndarray]:
    """
    ``count`` random instances of the (k + 2**k)-bit multiplexer: (X bool, y int64).

    The first k bits address one of the 2**k data bits; the class is that bit.
    """
    k = int(address_bits)
    if k < 1:
        raise ValueError(f'address_bits must be >= 1, got {address_bits}')
    rng = np.random.default_rng(seed)
    X = rng.random((int(count), k + 2**k)) < 0.5
    return X, multiplexer_labels(X, k)


def multiplexer_labels(X: np.ndarray, address_bits: int) -> np.ndarray:
    """Classes of multiplexer inputs ``X`` (first bit of the address most significant)."""
    k = int(address_bits)
    X = np.asarray(X, dtype=bool)
    address = X[:, :k].astype(np.int64) @ (1 << np.arange(k - 1, -1, -1))
    return X[np.arange(X.shape[0]), k + address].astype(np.int64)
