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
The ctypes binding of ``_kernels.c``: loading, the population record, the raw calls.

The shared object is built by ``pip install`` as the optional extension
``salience_ros.core.ucs._kernels`` (no Python API; loaded with ctypes), as the SeqSLAM kernels
are. :class:`Population` mirrors the C struct: pointers into the arrays a
:class:`~.population.ClassifierPopulation` owns (fixed capacity, never reallocated), its
parameters, and the stream of uniforms of the current call.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

from ..kernel_library import KernelLibrary

_pointer = ctypes.c_void_p
_i64 = ctypes.c_int64


class Population(ctypes.Structure):
    """The C ``Population``: field for field, in order."""

    _fields_ = [
        ('care', _pointer),
        ('value', _pointer),
        ('klass', _pointer),
        ('stats', _pointer),
        ('counters', _pointer),
        ('capacity', _i64),
        ('words', _i64),
        ('n_bits', _i64),
        ('n_classes', _i64),
        ('limit', _i64),
        ('real', _pointer),
        ('flag', _pointer),
        ('entry', _pointer),
        ('prefix', _pointer),
        ('uniforms', _pointer),
        ('uniform_count', _i64),
        ('uniform_pos', _i64),
        ('rows', _pointer),
        ('correct_rows', _pointer),
        ('in_correct', _pointer),
        ('gone', _pointer),
        ('scratch', _pointer),
        ('child', _pointer),
    ]


class SalienceFrame(ctypes.Structure):
    """The C ``SalienceFrame`` (``_salience_steps.c``): field for field, in order."""

    _fields_ = [
        *((name, _pointer) for name in (
            'counts', 'region_major', 'tables', 'S', 'G', 'rows', 'best_sum', 'weights', 'gain',
            'best', 'match_rows', 'correct_index', 'rules', 'matches', 'match_flags',
            'rule_care', 'zero')),
        ('regions', _i64),
        ('mode', ctypes.c_int32),
        ('threshold', ctypes.c_double),
        ('min_match_set', _i64),
        ('contribution_rules', _i64),
        ('exponent', _i64),
        ('match_count', _i64),
        ('rule_count', _i64),
    ]


_SIGNATURES = {
    'salience_ucs_uniform_bound': ([_i64, _i64], _i64),
    'salience_ucs_learn': (
        [ctypes.POINTER(Population), _pointer, _pointer, _i64, _pointer],
        ctypes.c_int32,
    ),
    'salience_frame_terms': (
        [_pointer, _pointer, _i64, _i64, ctypes.c_double, ctypes.c_int32, _pointer, _pointer,
         _pointer, _pointer],
        ctypes.c_int32,
    ),
    'salience_evaluate': (
        [_pointer, _i64, _i64, _pointer, _i64, _i64, _pointer, _pointer, _pointer,
         ctypes.c_double, ctypes.c_int32, ctypes.c_double, _pointer, _pointer, _pointer,
         _pointer],
        ctypes.c_int32,
    ),
    'salience_contributions': (
        [_pointer, _i64, _i64, _pointer, _i64, _pointer, _i64, _i64, _pointer, _pointer,
         _pointer],
        ctypes.c_int32,
    ),
    'salience_train_frame': (
        [ctypes.POINTER(Population), ctypes.POINTER(SalienceFrame), _pointer, _pointer, _i64,
         ctypes.c_double, ctypes.c_int32],
        ctypes.c_int32,
    ),
    'salience_ucs_fit': (
        [ctypes.POINTER(Population), _pointer, _pointer, _pointer, _i64, _pointer],
        _i64,
    ),
}

_kernels = KernelLibrary(Path(__file__).parent, _SIGNATURES)


def library() -> ctypes.CDLL | None:
    """Return the loaded kernels (loaded on first use), or None when they are missing."""
    return _kernels.library()


def load_error() -> str:
    """Why :func:`library` is None ("" when it loaded)."""
    return _kernels.load_error()


#: Scratch layout of ``salience_best_templates`` (``_matching.c``, called by
#: ``salience_evaluate``): regions per lookup table (GROUP, 64 rows each), templates per tile.
_GROUP, _TILE = 6, 512
#: Templates per block of ``salience_frame_terms``' Gram matrix.
_GRAM_BLOCK = 256
#: The most regions the best-template kernel takes (four tables).
BEST_TEMPLATE_REGIONS = 4 * _GROUP


#: ``salience_evaluate``'s threshold modes.
EVALUATE_MODES = {'zscore': 0, 'relative': 1, 'absolute': 2}


class SalienceKernels:
    """
    The salience learner's C steps, buffers reused.

    ``_frame_terms.c``, ``_salience_steps.c`` and ``_matching.c``.

    ``counts``: pixels per region (at most :data:`BEST_TEMPLATE_REGIONS` regions). What a call
    returns is a view of these buffers: valid until the next call of the same step. The numpy
    twins are ``SalienceLearner._frame_terms``, ``._evaluate`` and ``._contributions``.
    """

    def __init__(self, counts: np.ndarray) -> None:
        regions = int(np.size(counts))
        if regions > BEST_TEMPLATE_REGIONS:
            raise ValueError(f'the salience kernels take at most {BEST_TEMPLATE_REGIONS} '
                             f'regions, got {regions}')
        self.regions = regions
        self._library = library()
        self._counts = np.ascontiguousarray(counts, dtype=np.float32)
        self._tables = np.empty((-(-regions // _GROUP) * 64 + 1, _TILE), dtype=np.float32)
        self._rows = np.empty((-(-regions // 3) * 3 + regions // 2 + 1, _GRAM_BLOCK), np.float64)
        self._S = np.empty(regions, dtype=np.float64)
        self._G = np.empty((regions, regions), dtype=np.float64)
        self._at = {name: address(getattr(self, '_' + name))
                    for name in ('counts', 'tables', 'rows', 'S', 'G')}
        self._region_major = np.empty((regions, 0), dtype=np.float32)
        self._correct_index = np.empty(0, dtype=np.int64)
        self._at.update(region_major=address(self._region_major),
                        correct_index=address(self._correct_index))
        self._frame = None
        self._grow(0)

    def _grow(self, conditions: int) -> None:
        size = max(64, 2 * conditions)
        self._best = np.empty(size, dtype=np.int64)
        self._best_sum = np.empty(size, dtype=np.float64)
        self._matches = np.empty(size, dtype=np.bool_)
        rules = self._frame.contribution_rules if self._frame is not None else 0
        self._gain = np.empty(max(size, rules) * self.regions, dtype=np.float64)
        self._match_rows = np.empty(size, dtype=np.int64)
        self._match_flags = np.empty(size, dtype=np.bool_)
        self._at.update({name: address(getattr(self, '_' + name)) for name in (
            'best', 'best_sum', 'matches', 'gain', 'match_rows', 'match_flags')})
        self._bind_frame()

    def _fit_templates(self, templates: int) -> None:
        if self._region_major.shape[1] != templates:
            self._region_major = np.empty((self.regions, templates), dtype=np.float32)
            self._correct_index = np.empty(templates, dtype=np.int64)
            self._at['region_major'] = address(self._region_major)
            self._at['correct_index'] = address(self._correct_index)
            self._bind_frame()

    def _bind_frame(self) -> None:
        """Point the training frame's record at the buffers (once bound, see bind_training)."""
        frame = self._frame
        if frame is not None:
            for name in ('counts', 'region_major', 'tables', 'S', 'G', 'rows', 'best_sum',
                         'gain', 'best', 'match_rows', 'correct_index', 'matches',
                         'match_flags'):
                setattr(frame, name, self._at[name])

    def bind_training(self, *, capacity: int, zero: np.ndarray, mode: str, threshold: float,
                      min_match_set: int, contribution_rules: int) -> None:
        """
        Set up :meth:`train_frame` for a population of ``capacity`` rows and these settings.

        ``zero``: the learner's input bits (uint64, none set), kept by reference.
        """
        rules = max(1, min(int(contribution_rules), int(capacity)))
        if self._best.size < capacity:
            self._grow(capacity)
        self._zero = np.ascontiguousarray(zero, dtype=np.uint64)
        self._rules = np.empty(rules, dtype=np.int64)
        self._weights = np.empty(rules, dtype=np.float64)
        self._rule_care = np.empty((rules, self._zero.size), dtype=np.uint64)
        self._gain = np.empty(max(self._gain.size, rules * self.regions), dtype=np.float64)
        self._at['gain'] = address(self._gain)
        self._frame = SalienceFrame(
            rules=address(self._rules), weights=address(self._weights),
            rule_care=address(self._rule_care), zero=address(self._zero), regions=self.regions,
            mode=EVALUATE_MODES[mode], threshold=float(threshold),
            min_match_set=int(min_match_set), contribution_rules=rules)
        self._bind_frame()

    def train_frame(self, record, differences: np.ndarray, correct: np.ndarray, *,
                    largest: float, limit_log2: int) -> int:
        """
        One training frame in C (``salience_train_frame``); return its status.

        1: learned (see :meth:`learned`); 0: [M] too small, nothing changed (see
        :meth:`fallback`); -1: refused. ``differences`` as :meth:`frame_terms`; ``correct``:
        (templates,) bool C-contiguous.
        """
        templates = differences.shape[0]
        self._fit_templates(templates)
        return self._library.salience_train_frame(
            record, self._frame, address(differences), address(correct), templates,
            float(largest), int(limit_log2))

    def learned(self) -> tuple:
        """After a learned frame: the measured rules' (weights, gains), weights before the step."""
        k = self._frame.rule_count
        return self._weights[:k], self._gain[: k * self.regions].reshape(k, self.regions)

    def fallback(self) -> tuple:
        """After status 0: the frame's (region_major, S, G, exponent) and [M]'s (rows, correct)."""
        frame, n = self._frame, self._frame.match_count
        terms = (self._region_major, self._S, self._G, int(frame.exponent))
        return terms, self._match_rows[:n].copy(), self._match_flags[:n].copy()

    def frame_terms(self, differences: np.ndarray, *, largest: float, limit_log2: int) -> tuple:
        """
        Return one frame's rounded region-major sums, S, G and the exponent of their scale.

        ``differences``: (templates, regions) float32 C-contiguous, finite and >= 0;
        ``largest``: a bound on every template's pixel-weighted total.
        """
        templates = differences.shape[0]
        self._fit_templates(templates)
        at = self._at
        exponent = self._library.salience_frame_terms(
            address(differences), at['counts'], templates, self.regions, float(largest),
            int(limit_log2), at['region_major'], at['S'], at['G'], at['rows'])
        return self._region_major, self._S, self._G, int(exponent)

    def _prepare(self, terms, rows: int) -> tuple:
        """Make room for ``rows`` results; return (templates, region_major, S, G addresses)."""
        if rows > self._best.size:
            self._grow(rows)
        return (terms.region_major.shape[1], *self._terms_at(terms))

    def _terms_at(self, terms) -> tuple:
        """Return the addresses of a frame's (region_major, S, G): cached for these buffers."""
        region_major, S, G = terms.region_major, terms.S, terms.G
        if region_major is self._region_major and S is self._S and G is self._G:
            return self._at['region_major'], self._at['S'], self._at['G']
        regions = self.regions
        if (region_major.dtype != np.float32 or region_major.shape[0] != regions
                or S.shape != (regions,) or G.shape != (regions, regions)
                or S.dtype != np.float64 or G.dtype != np.float64):
            raise ValueError('terms do not fit these kernels')
        return address(region_major), address(S), address(G)

    def evaluate(self, terms, care: np.ndarray, *, mode: str, threshold: float) -> tuple:
        """
        Return each condition's best template and whether it matches.

        ``terms``: a frame's (``region_major``, ``S``, ``G``, ``scale``), as :meth:`frame_terms`
        gives them; ``care``: (conditions, words) uint64 C-contiguous condition bits.
        """
        conditions, words = care.shape
        templates, region_major, S, G = self._prepare(terms, conditions)
        at = self._at
        self._library.salience_evaluate(
            region_major, templates, self.regions, address(care),
            conditions, words, S, G, at['counts'], float(terms.scale),
            EVALUATE_MODES[mode], float(threshold), at['tables'], at['best'], at['best_sum'],
            at['matches'])
        return self._best[:conditions], self._matches[:conditions]

    def contributions(self, terms, correct: np.ndarray, care: np.ndarray) -> np.ndarray:
        """
        Return (rules, regions): each rule's separation with each region less without it.

        ``terms`` as :meth:`evaluate`; ``correct``: int64 indices of the frame's correct
        templates; ``care``: (rules, words) uint64 condition bits.
        """
        correct = np.ascontiguousarray(correct, dtype=np.int64)
        care = np.ascontiguousarray(care, dtype=np.uint64)
        rules, words = care.shape
        templates, region_major, S, G = self._prepare(terms, rules)
        self._library.salience_contributions(
            region_major, templates, self.regions, address(correct), correct.size,
            address(care), rules, words, S, G, self._at['gain'])
        return self._gain[: rules * self.regions].reshape(rules, self.regions)


def address(array: np.ndarray) -> int:
    """Return the data pointer of a C-contiguous array (ValueError otherwise)."""
    if not array.flags.c_contiguous:
        raise ValueError('the kernels need C-contiguous arrays')
    return array.ctypes.data
