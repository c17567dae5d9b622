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
    The salience learner's C steps (``_salience_steps.c``, ``_matching.c``), buffers reused.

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
        self._grow(0)

    def _grow(self, conditions: int) -> None:
        size = max(64, 2 * conditions)
        self._best = np.empty(size, dtype=np.int64)
        self._best_sum = np.empty(size, dtype=np.float64)
        self._matches = np.empty(size, dtype=np.bool_)
        self._gain = np.empty(size * self.regions, dtype=np.float64)
        self._at.update({name: address(getattr(self, '_' + name))
                         for name in ('best', 'best_sum', 'matches', 'gain')})

    def frame_terms(self, differences: np.ndarray, *, largest: float, limit_log2: int) -> tuple:
        """
        Return one frame's rounded region-major sums, S, G and the exponent of their scale.

        ``differences``: (templates, regions) float32 C-contiguous, finite and >= 0;
        ``largest``: a bound on every template's pixel-weighted total.
        """
        templates = differences.shape[0]
        if self._region_major.shape[1] != templates:
            self._region_major = np.empty((self.regions, templates), dtype=np.float32)
            self._at['region_major'] = address(self._region_major)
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
