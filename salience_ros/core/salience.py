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
The paper's region-salience learner (section 3.3, Algorithm 1) on the UCS machinery.

A classifier's condition is a binary mask over the grid's regions (1 = the
region is used); there is a single class. It reuses
:class:`~salience_ros.core.ucs.ClassifierPopulation` unchanged for accuracy
(eq. 3), shared fitness (eq. 4-6), the correct-set size estimate, the GA
(tournament, crossover, mutation = flipping a region in or out), subsumption
(a classifier using a subset of another's regions is the more general one) and
deletion. Only matching and covering are specific:

*Matching.* For a training frame, ``D[t, r]`` is its mean absolute difference
to template ``t`` over region ``r`` (patch-std units, see
:meth:`TemplateStore.region_differences`). A classifier using regions ``S``
compares the frame with each template by the pixel-weighted mean of ``D`` over
``S`` and picks its best (lowest) template. It *matches* (joins [M]) when that
best difference is at most ``threshold`` times its mean difference over all
templates, i.e. when its best template stands out from the rest. The threshold
is relative because the absolute level of differences depends on the dataset,
the season change and on which regions are used (sky and snow are flat after
patch normalisation, texture is not): an absolute value in patch-std units that
lets some masks match every frame would let others match none. The ratio to the
frame's own mean is unit-free and asks the same question of every mask: "is the
best template distinctly better than a typical one?". (``threshold_mode =
"absolute"`` keeps the paper's fixed value in patch-std units.) [C] = the
classifiers of [M] whose best template is a correct one (within the ground
truth tolerance): Algorithm 1, lines 3-16. The pixel-weighted sums are scaled by a power of
two per frame and rounded to whole numbers below 2**24, so every condition's sum is exact in
float32 and the C kernel (a running minimum over lookup tables) and numpy (one matrix product
``conditions @ sums.T``) pick the same template.

*Covering.* When [M] has fewer than ``min_match_set`` classifiers, up to
``cover_candidates`` random masks (each region used with probability 1 - P#)
are scored on the frame at once; the first that matches with a correct
template is added (it joins [M] and [C], as UCS covering adds a classifier of
the true class); failing that, the first that matches (joins [M] only); failing
that, the first candidate is added without joining [M].

*Salience.* :meth:`SalienceLearner.region_weights` asks the fit rules what each region
contributes, instead of counting which regions they contain. With a single class every
classifier competes in one niche and a region that neither helps nor hurts (a "hitchhiker":
pure noise diluted among good regions, or one of two equally good ones) rides along in
accurate rules by neutral drift, so membership read-outs (fitness x accuracy of the rules using
a region) gave a pure-noise region a weight near 1 and changed by 0.14 per region from seed
to seed on Nordland. Here, for each training frame, the ``contribution_rules`` fittest
classifiers of [C] are each evaluated with every region added and removed; a region's
contribution is the mean (fitness-weighted) change in the separation of the correct template,
``(mean sum - best correct sum) / std sum`` over templates (the z-score of the match
rule), between the rule with and without it. Contributions are averaged over training (a
running mean that weights iteration k by k, forgetting past ``weight_horizon`` iterations)
and scaled to 0..1 (lowest 0, highest 1): higher = the region separates places better in the
context of the rules that get frames right. The GA runs more often than UCS's default
(theta_GA = 5) so the population visits more rules within the same iterations.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import NamedTuple

import numpy as np

from .regions import RegionGrid
from .seqslam import TemplateStore
from .ucs import _binding
from .ucs.population import (
    ACC,
    ClassifierPopulation,
    EXP,
    FIT,
    pack_bits,
    UCSParameters,
    unpack_bits,
)

__all__ = ['SalienceParameters', 'SalienceLearner', 'learn_salience']

#: Region differences above this (patch-std units; real ones are below 10) are refused: their
#: pixel-weighted sums could overflow float32.
_LARGEST_DIFFERENCE = 1e30


class _FrameTerms(NamedTuple):
    """
    One training frame's terms.

    ``region_major``: (regions, templates) float32 whole numbers, the pixel-weighted region
    differences times ``scale`` (a power of two chosen per frame; lower = more similar);
    ``S``: (regions,) each region's sum over the templates; ``G``: (regions, regions) their
    Gram matrix over the templates (float64, exact).
    """

    region_major: np.ndarray
    S: np.ndarray
    G: np.ndarray
    scale: float


def _limit_log2(templates: int) -> int:
    """
    Return the log2 bound on a frame's scaled template totals.

    A template's rounded total is at most 2**limit (1 + 2**-24) + regions / 2: below 2**24, so
    every condition's float32 sum is exact, and small enough that S and G (at most template
    count x total**2) stay below 2**53, exact in float64.
    """
    return min(23, (52 - (int(templates) - 1).bit_length()) // 2)


def _exponent(largest: float, limit_log2: int) -> int:
    """Return the e with largest x 2**e <= 2**limit_log2, at most 127; 0 for 0 (C's twin)."""
    if not largest > 0.0:
        return 0
    mantissa, power = math.frexp(largest)
    return min(limit_log2 - power + (1 if mantissa == 0.5 else 0), 127)


def _default_ucs() -> UCSParameters:
    # N = 400: the conditions are only 18 bits; each frame costs templates x N work.
    # P# = 0.5: covering masks use half the regions on average, so single regions
    # and small sets are tried as well as large ones. theta_GA = 5: see the module docstring.
    return UCSParameters(population_size=400, p_hash=0.5, theta_ga=5.0)


@dataclass(frozen=True)
class SalienceParameters:
    """
    Options of the salience learner.

    ``ucs``: the shared UCS parameters (N = 400, P# = 0.5; the rest the
    literature defaults of :class:`UCSParameters`).
    ``threshold``: with ``threshold_mode`` "relative" (default) a classifier
    matches a frame when its best template's difference is <= threshold x its
    mean difference over all templates (unit-free, 0..1); with "absolute" when
    the best difference is <= threshold patch standard deviations.
    ``min_match_set``: cover while [M] has fewer classifiers (Algorithm 1, MIN_SIZE).
    ``cover_candidates``: random masks scored per covering.
    ``weight_min_experience``: classifiers younger than this do not count in the weights.
    ``weight_horizon``: iterations after which the salience mean forgets (rate 1 / horizon).
    ``contribution_rules``: fittest rules of [C] whose region contributions are measured per frame.
    """

    ucs: UCSParameters = field(default_factory=_default_ucs)
    threshold: float = 3.0
    threshold_mode: str = 'zscore'
    min_match_set: int = 10
    cover_candidates: int = 16
    weight_min_experience: int = 5
    weight_horizon: int = 5000
    contribution_rules: int = 8

    def __post_init__(self) -> None:
        if not isinstance(self.ucs, UCSParameters):
            raise ValueError(f'ucs must be UCSParameters, got {type(self.ucs).__name__}')
        if self.threshold_mode not in ('zscore', 'relative', 'absolute'):
            raise ValueError(
                "threshold_mode must be 'zscore', 'relative' or 'absolute', got "
                f'{self.threshold_mode!r}'
            )
        if not 0.0 < self.threshold < np.inf:
            raise ValueError(f'threshold must be finite and > 0, got {self.threshold}')
        if int(self.min_match_set) != self.min_match_set or self.min_match_set < 1:
            raise ValueError(f'min_match_set must be an integer >= 1, got {self.min_match_set}')
        if int(self.cover_candidates) != self.cover_candidates or self.cover_candidates < 1:
            raise ValueError(
                f'cover_candidates must be an integer >= 1, got {self.cover_candidates}'
            )
        if self.weight_min_experience < 0:
            raise ValueError(
                f'weight_min_experience must be >= 0, got {self.weight_min_experience}'
            )
        if int(self.contribution_rules) != self.contribution_rules or self.contribution_rules < 1:
            raise ValueError(
                f'contribution_rules must be an integer >= 1, got {self.contribution_rules}'
            )
        if int(self.weight_horizon) != self.weight_horizon or self.weight_horizon < 1:
            raise ValueError(f'weight_horizon must be an integer >= 1, got {self.weight_horizon}')


class SalienceLearner(ClassifierPopulation):
    """
    Learns which regions of ``grid`` recognise places (see the module docstring).

    ``backend``: the UCS steps' backend, "auto" (the C kernels when built), "c" or "numpy";
    both give the same learner for the same seed.
    """

    _kernel_repair = True

    def __init__(
        self,
        grid: RegionGrid,
        *,
        parameters: SalienceParameters = SalienceParameters(),
        seed=0,
        backend: str = 'auto',
    ) -> None:
        if not isinstance(grid, RegionGrid):
            raise ValueError(f'grid must be a RegionGrid, got {type(grid).__name__}')
        if not isinstance(parameters, SalienceParameters):
            raise ValueError(
                f'parameters must be SalienceParameters, got {type(parameters).__name__}'
            )
        super().__init__(grid.size, 1, parameters=parameters.ucs, seed=seed, backend=backend)
        self.grid = grid
        self.salience_parameters = parameters
        self._counts = grid.pixel_counts.astype(np.float32)
        self._zero = np.zeros(self._words, dtype=np.uint64)
        self._frames_matched = 0
        self._salience = np.zeros(grid.size, dtype=np.float64)
        self._salience_samples = 0
        # The C steps of a frame (frame terms, matching, contributions), with the C backend.
        self._steps = (
            _binding.SalienceKernels(self._counts)
            if self._kernel is not None and grid.size <= _binding.BEST_TEMPLATE_REGIONS
            else None
        )
        if self._steps is not None:
            self._steps.bind_training(
                capacity=self._care.shape[0], zero=self._zero, mode=parameters.threshold_mode,
                threshold=parameters.threshold, min_match_set=parameters.min_match_set,
                contribution_rules=parameters.contribution_rules)

    # -- per-frame evaluation ----------------------------------------------------
    def _check(self, region_differences, correct_templates) -> tuple:
        """Return the validated (differences, correct templates, largest difference)."""
        D = np.ascontiguousarray(region_differences, dtype=np.float32)
        if D.ndim != 2 or D.shape[1] != self.grid.size or D.shape[0] < 1:
            raise ValueError(
                f'region_differences must be (templates, {self.grid.size}), got shape {D.shape}'
            )
        largest = float(D.max())
        if not (D.min() >= 0.0 and largest <= _LARGEST_DIFFERENCE):  # NaN fails both
            raise ValueError(
                f'region_differences must be finite, >= 0 and at most {_LARGEST_DIFFERENCE:g}'
            )
        correct = np.asarray(correct_templates)
        if correct.shape != (D.shape[0],) or correct.dtype != bool:
            raise ValueError(
                f'correct_templates must be ({D.shape[0]},) bool, got {correct.shape} '
                f'{correct.dtype}'
            )
        return D, correct, largest

    def _scale_bounds(self, D: np.ndarray, largest_difference: float) -> tuple[float, int]:
        """Return (a bound on every template's pixel-weighted total, the limit's log2)."""
        templates, regions = D.shape
        # rounding included: see _limit_log2
        return largest_difference * float(self._counts.max()) * regions, _limit_log2(templates)

    def _frame_terms(self, D: np.ndarray, largest_difference: float) -> _FrameTerms:
        """Return the frame's terms by numpy (the C steps compute them in salience_train_frame)."""
        largest, limit = self._scale_bounds(D, largest_difference)
        exponent = _exponent(largest, limit)
        weighted = D * self._counts  # pixel-weighted per-region sums
        weighted *= np.float32(2.0**exponent)
        region_major = np.ascontiguousarray(np.rint(weighted, out=weighted).T)
        S = region_major.sum(axis=1, dtype=np.float64)  # whole numbers below 2**53: exact
        exact = region_major.astype(np.float64)
        return _FrameTerms(region_major, S, exact @ exact.T, 2.0**exponent)

    def _best_templates(self, terms: _FrameTerms, conditions: np.ndarray) -> tuple:
        """
        Return each condition's best template and its sum (``terms.region_major`` units), by numpy.

        ``conditions``: bool (n, regions). The sums are whole numbers below 2**24 in float32,
        exact in any order, so this and the C kernel agree to the bit; ties go to the first
        template.
        """
        sums = conditions.astype(np.float32) @ terms.region_major  # (n, templates)
        best = np.argmin(sums, axis=1)
        return best, sums[np.arange(conditions.shape[0]), best].astype(np.float64)

    @staticmethod
    def _mean_and_std(terms: _FrameTerms, conditions: np.ndarray) -> tuple:
        """
        Each condition's mean and standard deviation of its sum over the templates.

        c.S and c.G.c are exact; the rest rounds once an operation, as the C kernel does. The
        variance is at least 1 (one unit of the rounded sums).
        """
        cond = conditions.astype(np.float64)
        templates = terms.region_major.shape[1]
        mean = (cond @ terms.S) / templates
        variance = np.sum((cond @ terms.G) * cond, axis=1) / templates - mean * mean
        return mean, np.sqrt(np.maximum(variance, 1.0))

    def _evaluate(
        self, terms: _FrameTerms, care: np.ndarray, correct: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the (matches, correct) flags of each condition for one frame.

        ``care``: (n, words) uint64 packed conditions (bit r = region r used).
        """
        p = self.salience_parameters
        if self._steps is not None:
            best, matches = self._steps.evaluate(
                terms, np.ascontiguousarray(care), mode=p.threshold_mode, threshold=p.threshold
            )
            return matches.copy(), correct[best]
        conditions = unpack_bits(care, self.n_bits)
        best, best_sum = self._best_templates(terms, conditions)
        pixels = conditions.astype(np.float64) @ self._counts.astype(np.float64)
        if p.threshold_mode == 'zscore':
            mean, std = self._mean_and_std(terms, conditions)
            matches = (mean - best_sum) >= p.threshold * std
        elif p.threshold_mode == 'relative':
            mean, _ = self._mean_and_std(terms, conditions)
            matches = best_sum <= p.threshold * mean
        else:
            matches = best_sum <= p.threshold * pixels * terms.scale
        return matches & (pixels > 0), correct[best]

    def train(self, region_differences, correct_templates) -> None:
        """
        One UCS iteration on a training frame.

        ``region_differences``: (templates, regions) mean absolute differences of
        the frame to each template (patch-std units). ``correct_templates``:
        (templates,) bool, True for the templates of the frame's true place.
        """
        D, correct, largest = self._check(region_differences, correct_templates)
        if self._steps is not None:
            match, in_correct, terms = self._train_in_c(D, correct, largest)
            if match is None:
                return
        else:
            terms = self._frame_terms(D, largest)
            matches, right = self._evaluate(terms, self._care[: self._size], correct)
            match = np.flatnonzero(matches)
            in_correct = right[match]
        if match.size < self.salience_parameters.min_match_set:
            row, joined, was_right = self._cover(terms, correct)
            if joined:
                match = np.append(match, row)
                in_correct = np.append(in_correct, was_right)
        if match.size:
            self._frames_matched += 1
            self._observe_contributions(terms, correct, match[in_correct])
            self._learn(match, in_correct, self._zero)
        else:
            self._iterations += 1
            self._delete_excess()

    def _train_in_c(self, D: np.ndarray, correct: np.ndarray, largest: float) -> tuple:
        """
        Train on the frame in one C call (evaluate, contributions, UCS step) if [M] is big enough.

        Returns (None, None, None) when done, else (nothing changed) the frame's [M] (rows,
        correct flags) and terms, to cover from.
        """
        bound, limit = self._scale_bounds(D, largest)
        correct = np.ascontiguousarray(correct)
        status = self._run_kernel(
            lambda record: self._steps.train_frame(
                record, D, correct, largest=bound, limit_log2=limit),
            self._uniform_bound)
        if status == 1:
            self._frames_matched += 1
            self._update_salience(*self._steps.learned())
            return None, None, None
        if status != 0:
            raise ValueError('the salience kernels refused the frame')  # pragma: no cover
        (region_major, S, G, exponent), match, in_correct = self._steps.fallback()
        return match, in_correct, _FrameTerms(region_major, S, G, 2.0**exponent)

    def _observe_contributions(self, terms: tuple, correct: np.ndarray, rows: np.ndarray) -> None:
        if rows.size == 0 or correct.all() or not correct.any():
            return
        fitness = self._stats[rows, FIT]
        keep = np.argsort(-fitness, kind='stable')[
            : int(self.salience_parameters.contribution_rules)
        ]
        rules, weight = rows[keep], fitness[keep]
        if weight.sum() <= 0.0:
            return
        if self._steps is not None:
            gain = self._steps.contributions(terms, np.flatnonzero(correct), self._care[rules])
        else:
            gain = self._contributions(terms, correct, rules)
        self._update_salience(weight, gain)

    def _update_salience(self, weight: np.ndarray, gain: np.ndarray) -> None:
        """Move the salience towards the rules' fitness-weighted contributions (one frame)."""
        if weight.size == 0 or weight.sum() <= 0.0:
            return
        contribution = (weight @ gain) / weight.sum()
        self._salience_samples += 1
        rate = max(
            2.0 / (self._salience_samples + 1), 1.0 / self.salience_parameters.weight_horizon
        )
        self._salience += min(rate, 1.0) * (contribution - self._salience)

    def _contributions(
        self, terms: _FrameTerms, correct: np.ndarray, rules: np.ndarray
    ) -> np.ndarray:
        """
        Return (rules, regions): each rule's separation with each region less without it.

        0 where the rule without the region has none left (a rule of one region alone).
        """
        n, regions = rules.size, self.n_bits
        base = unpack_bits(self._care[rules], regions)
        every = np.arange(regions)
        with_region = np.repeat(base[:, None, :], regions, axis=1)
        without = with_region.copy()
        with_region[:, every, every] = True
        without[:, every, every] = False
        variants = np.concatenate((with_region.reshape(-1, regions), without.reshape(-1, regions)))
        separation = self._separation(terms, correct, variants)
        gain = separation[: n * regions] - separation[n * regions:]
        usable = without.reshape(-1, regions).any(axis=1)
        return np.where(usable, gain, 0.0).reshape(n, regions)

    def _separation(
        self, terms: _FrameTerms, correct: np.ndarray, conditions: np.ndarray
    ) -> np.ndarray:
        """
        Return the score of each row of ``conditions``.

        Per row: (mean sum - best correct sum) / std sum over templates (higher = better).
        """
        sums = terms.region_major[:, correct].T @ conditions.astype(np.float32).T
        mean, std = self._mean_and_std(terms, conditions)
        return (mean - sums.min(axis=0)) / std

    def _cover(self, terms, correct) -> tuple[int, bool, bool]:
        k = int(self.salience_parameters.cover_candidates)
        candidates = self._rng.random((k, self.n_bits)) >= self.parameters.p_hash
        empty = ~candidates.any(axis=1)
        picks = (self._rng.random(int(empty.sum())) * self.n_bits).astype(np.int64)
        candidates[empty, picks] = True
        matches, right = self._evaluate(terms, pack_bits(candidates, self._words), correct)
        good = matches & right
        pick = (
            int(np.argmax(good)) if good.any() else int(np.argmax(matches)) if matches.any() else 0
        )
        care = pack_bits(candidates[pick], self._words)
        row = self._add(care, self._zero.copy(), 0, self.parameters.initial_fitness)
        return row, bool(matches[pick]), bool(right[pick] and matches[pick])

    def _current_correct_rows(self, x_packed: np.ndarray) -> np.ndarray:
        # Rows moved by correct-set subsumption: no GA this iteration (the set was just merged).
        return np.zeros(0, dtype=np.intp)

    def _repair_children(self, care: np.ndarray, value: np.ndarray) -> None:
        value[:] = 0
        for k in range(care.shape[0]):
            if not care[k].any():
                care[k] = pack_bits(
                    np.arange(self.n_bits) == int(self._rng.random() * self.n_bits), self._words
                )

    # -- results ---------------------------------------------------------------
    @property
    def frames_matched(self) -> int:
        """Training frames on which [M] was not empty."""
        return self._frames_matched

    def region_weights(self) -> np.ndarray:
        """
        One weight per region in 0..1 (float32; higher = more salient).

        The running mean of the regions' contributions scaled from the lowest (0) to the highest
        (1), see the module docstring; uniform ones before any contribution was measured.
        """
        spread = float(np.ptp(self._salience)) if self._salience_samples else 0.0
        if spread <= 0.0:
            return np.ones(self.n_bits, dtype=np.float32)
        return ((self._salience - self._salience.min()) / spread).astype(np.float32)

    def population_weights(self) -> np.ndarray:
        """
        Return the read-out of the population now.

        Per region the sum of fitness x accuracy of the experienced classifiers using it, max 1
        (uniform when none); steadier: :meth:`region_weights`.
        """
        n = self._size
        s = self._stats[:n]
        keep = s[:, EXP] >= self.salience_parameters.weight_min_experience
        score = (s[:, FIT] * s[:, ACC])[keep]
        conditions = unpack_bits(self._care[:n], self.n_bits)[keep].astype(np.float64)
        weights = score @ conditions if keep.any() else np.zeros(self.n_bits)
        if not np.any(weights > 0):
            return np.ones(self.n_bits, dtype=np.float32)
        return (weights / weights.max()).astype(np.float32)

    def state(self) -> dict:
        """Return the population, counters, grid and generator state as arrays (np.savez-safe)."""
        document = self._core_state()
        document['grid'] = np.array(
            [self.grid.height, self.grid.width, self.grid.rows, self.grid.cols], dtype=np.int64
        )
        document['frames_matched'] = np.int64(self._frames_matched)
        document['salience'] = self._salience.copy()
        document['salience_samples'] = np.int64(self._salience_samples)
        return document

    @classmethod
    def from_state(
        cls, state, *, parameters: SalienceParameters = SalienceParameters(), backend: str = 'auto'
    ) -> 'SalienceLearner':
        """Rebuild a learner saved with :meth:`state` (same ``parameters`` as when saved)."""
        try:
            height, width, rows, cols = (int(v) for v in np.asarray(state['grid']))
        except (KeyError, ValueError, TypeError) as error:
            raise ValueError(f'not a salience learner state: {error}') from error
        learner = cls(
            RegionGrid(height, width, rows=rows, cols=cols), parameters=parameters, backend=backend
        )
        learner._load_core_state(state)
        learner._frames_matched = int(state['frames_matched'])
        if 'salience' in state:  # states saved before the running mean have none: it starts afresh
            salience = np.asarray(state['salience'], dtype=np.float64)
            if salience.shape != (learner.grid.size,) or not np.all(np.isfinite(salience)):
                raise ValueError(
                    f'not a salience learner state: salience has shape {salience.shape}'
                )
            learner._salience = salience.copy()
            learner._salience_samples = int(state['salience_samples'])
        return learner


def learn_salience(
    templates: np.ndarray,
    queries: np.ndarray,
    *,
    grid: RegionGrid,
    tolerance: int = 2,
    epochs: int = 2,
    seed: int = 0,
    parameters: SalienceParameters = SalienceParameters(),
    options=None,
    template_index=None,
    query_index=None,
    progress=None,
) -> SalienceLearner:
    """
    Train a :class:`SalienceLearner` on query frames against templates.

    A template is correct for a query when their places (``template_index`` / ``query_index``,
    default the array positions: same index = same place) are within ``tolerance`` frames.
    ``progress()`` is called after each UCS iteration.
    """
    if len(queries) == 0 or len(templates) == 0:
        raise ValueError(
            f'need templates and query frames, got {len(templates)} and {len(queries)}'
        )
    if int(epochs) != epochs or epochs < 1:
        raise ValueError(f'epochs must be an integer >= 1, got {epochs}')
    if tolerance < 0:
        raise ValueError(f'tolerance must be >= 0 frames, got {tolerance}')
    places = np.arange(len(templates)) if template_index is None else np.asarray(template_index)
    where = np.arange(len(queries)) if query_index is None else np.asarray(query_index)
    if places.shape != (len(templates),) or where.shape != (len(queries),):
        raise ValueError(
            'template_index and query_index must give one place per template and per query'
        )
    store = (
        TemplateStore(grid) if options is None else TemplateStore(grid, offsets=options.offsets)
    )
    store.load_templates(np.asarray(templates))
    learner = SalienceLearner(grid, parameters=parameters, seed=seed)
    order_rng = np.random.default_rng(seed)
    inputs = [None] * len(queries)
    for _ in range(int(epochs)):
        for i in order_rng.permutation(len(queries)).tolist():
            if inputs[i] is None:  # the differences do not change between epochs
                inputs[i] = (
                    store.region_differences(queries[i]),
                    np.abs(places - where[i]) <= tolerance,
                )
            learner.train(*inputs[i])
            if progress is not None:
                progress()
    return learner
