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
    'salience_best_templates': (
        [_pointer, _i64, _i64, _pointer, _i64, _i64, _pointer, _pointer, _pointer, _pointer],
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


#: Scratch layout of ``salience_best_templates`` (``_matching.c``): regions per lookup table
#: (GROUP, 64 rows each), templates per tile (TILE), lanes of the running minimum (LANES).
_GROUP, _TILE, _LANES = 6, 256, 8
#: The most regions the best-template kernel takes (four tables).
BEST_TEMPLATE_REGIONS = 4 * _GROUP


def best_templates(region_major: np.ndarray, care: np.ndarray, tables=None) -> tuple:
    """
    Return each condition's best template and its sum, by the C kernel, and the tables used.

    ``region_major``: (regions, templates) float64 C-contiguous; ``care``: (conditions, words)
    uint64 condition bits. ``tables``: scratch of an earlier call to reuse (None: made here).
    Returns (best int64, best_sum float64, tables); the numpy twin is
    ``SalienceLearner._best_templates``' own path.
    """
    regions, templates = region_major.shape
    if regions > BEST_TEMPLATE_REGIONS:
        raise ValueError(f'the best-template kernel takes at most {BEST_TEMPLATE_REGIONS} '
                         f'regions, got {regions}')
    rows = -(-regions // _GROUP) * 64 + 1
    if tables is None or tables.shape != (rows, _TILE):
        tables = np.empty((rows, _TILE), dtype=np.float64)
    conditions, words = care.shape
    state = np.empty((conditions, 2 * _LANES), dtype=np.float64)
    best = np.empty(conditions, dtype=np.int64)
    best_sum = np.empty(conditions, dtype=np.float64)
    library().salience_best_templates(
        address(region_major), templates, regions, address(care), conditions, words,
        address(tables), address(state), address(best), address(best_sum))
    return best, best_sum, tables


def address(array: np.ndarray) -> int:
    """Return the data pointer of a C-contiguous array (ValueError otherwise)."""
    if not array.flags.c_contiguous:
        raise ValueError('the kernels need C-contiguous arrays')
    return array.ctypes.data
