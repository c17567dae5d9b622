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
The UCS population and its steps: parameter update, subsumption, GA and deletion.

:class:`ClassifierPopulation` holds the struct of arrays and runs the steps shared by
:class:`~.classifier.UCS` and the salience learner, on the ``numpy`` reference or the ``c``
kernels (see the package docstring). Every random decision reads the next uniform of the
generator's ``random()`` stream; sums run left to right (``np.cumsum``) and powers through libm
(``math.pow``, a table for the tournament), so the kernels can repeat them bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from . import _binding

#: Backends of :class:`ClassifierPopulation`: "auto" (c when built), "c", "numpy".
BACKENDS = ('auto', 'c', 'numpy')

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

    #: The C learning step repairs GA children as the salience learner does (no values, one
    #: region at least); UCS children need nothing.
    _kernel_repair = False

    def __init__(
        self,
        n_bits: int,
        n_classes: int,
        *,
        parameters: UCSParameters,
        seed,
        backend: str = 'auto',
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f'backend must be one of {", ".join(BACKENDS)}, got {backend!r}')
        if backend == 'c' and _binding.library() is None:
            raise ValueError(f'backend "c": the UCS kernels are missing: {_binding.load_error()}')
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
        # P(a macro-classifier of numerosity k enters the tournament) = 1 - (1 - tau)**k.
        tau = parameters.tournament_fraction
        self._entry = np.array([1.0 - math.pow(1.0 - tau, k) for k in range(capacity + 1)])
        self._kernel = None
        if backend == 'c' or (backend == 'auto' and _binding.library() is not None):
            self._kernel = self._make_kernel()

    # -- the C backend -----------------------------------------------------------
    def _make_kernel(self) -> _binding.Population:
        p, capacity, words = self.parameters, self._care.shape[0], self._words
        self._real = np.array(
            [p.acc0, p.nu, p.beta, p.theta_ga, p.crossover_probability, p.mutation_probability,
             p.theta_sub, p.theta_del, p.delta, p.p_hash, p.initial_fitness], dtype=np.float64)
        self._flags = np.array(
            [p.crossover == 'two_point', p.mutate_class, p.ga_subsumption,
             p.correct_set_subsumption, p.mam, self._kernel_repair], dtype=np.int64)
        self._counters = np.zeros(3, dtype=np.int64)
        self._scratch_rows = np.zeros((2, capacity), dtype=np.int64)
        self._scratch_flags = np.zeros((2, capacity), dtype=np.uint8)
        self._scratch_real = np.zeros(capacity, dtype=np.float64)
        self._scratch_child = np.zeros(4 * words, dtype=np.uint64)
        a = _binding.address
        record = _binding.Population(
            a(self._care), a(self._value), a(self._class), a(self._stats), a(self._counters),
            capacity, words, self.n_bits, self.n_classes, int(p.population_size),
            a(self._real), a(self._flags), a(self._entry), a(self._prefix_masks), None, 0, 0,
            a(self._scratch_rows[0]), a(self._scratch_rows[1]), a(self._scratch_flags[0]),
            a(self._scratch_flags[1]), a(self._scratch_real), a(self._scratch_child))
        self._uniform_bound = int(_binding.library().salience_ucs_uniform_bound(
            self.n_bits, capacity))
        return record

    @property
    def backend(self) -> str:
        """Return the backend in use: "c" or "numpy"."""
        return 'numpy' if self._kernel is None else 'c'

    def _run_kernel(self, step, minimum: int) -> int:
        """
        Call ``step(record)`` with a stream of at least ``minimum`` uniforms; return its result.

        The generator is set back by the uniforms ``step`` left unread, so the next draw
        (numpy or C) reads the very next uniform of the stream.
        """
        uniforms = self._rng.random(max(minimum, self._uniform_bound))
        record = self._kernel
        record.uniforms, record.uniform_count, record.uniform_pos = (
            uniforms.ctypes.data, uniforms.size, 0)
        self._counters[:] = (self._size, self._micro, self._iterations)
        result = step(record)
        self._size, self._micro, self._iterations = (int(v) for v in self._counters)
        unread = uniforms.size - record.uniform_pos
        if unread:
            self._rng.bit_generator.advance((1 << 128) - unread)
        record.uniforms, record.uniform_count = None, 0
        return result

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
        kappa = in_correct.astype(np.float64)
        for j in np.flatnonzero(in_correct & (accuracy <= p.acc0)).tolist():
            kappa[j] = math.pow(accuracy[j] / p.acc0, p.nu)  # libm, as the kernels
        kappa *= s[:, NUM]
        total = float(np.cumsum(kappa)[-1]) if kappa.size else 0.0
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
        mean_stamp = float(np.cumsum(s[:, TS] * num)[-1]) / float(num.sum())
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
        entered = self._rng.random(rows.size) < self._entry[s[:, NUM].astype(np.int64)]
        if not entered.any():
            return int(rows[int(self._rng.random() * rows.size)])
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
                i, j = sorted((rng.random(2) * (self.n_bits + 1)).astype(np.int64).tolist())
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
                    other = 1 + int(rng.random() * (self.n_classes - 1))
                    klass[k] = (klass[k] + other) % self.n_classes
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
            mean = float(np.cumsum(fitness)[-1]) / self._micro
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
        if self._kernel is not None:
            rows = np.ascontiguousarray(match, dtype=np.int64)
            flags = np.ascontiguousarray(in_correct, dtype=np.uint8)
            x = np.ascontiguousarray(x_packed, dtype=np.uint64)
            self._run_kernel(
                lambda record: _binding.library().salience_ucs_learn(
                    record, rows.ctypes.data, flags.ctypes.data, rows.size, x.ctypes.data),
                self._uniform_bound)
            return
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


def kernels_available() -> str:
    """Return "" when the UCS kernels are built and load, else why not."""
    return _binding.load_error()
