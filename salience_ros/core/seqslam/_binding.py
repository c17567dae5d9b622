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
The ctypes binding of ``_kernels.c``.

Loading, signatures, and the raw calls with their argument checks.

The shared object is built by ``pip install`` as the optional extension
``salience_ros.core.seqslam._kernels`` (no Python API; loaded with ctypes). Nothing here
chooses a backend or splits work over threads (:mod:`.backends` does); the checks make a
malformed call raise ``ValueError`` instead of reading out of bounds. Units and
directions are those of the numpy reference (:mod:`.scoring`).
"""

from __future__ import annotations

import ctypes
from pathlib import Path
import threading

import numpy as np

from ..kernel_library import KernelLibrary

#: Bytes readable past a query's pixels, required by the AVX2 region kernel.
QUERY_PADDING = 32

_pointer = ctypes.c_void_p
_i64, _i32, _f64 = ctypes.c_int64, ctypes.c_int32, ctypes.c_double
_SIGNATURES = {
    'salience_region_sad': (
        [_pointer, _i64, _i32, _pointer, _pointer, _i32, _pointer, _pointer, _pointer, _pointer],
        None,
    ),
    'salience_path_partial': (
        [_pointer, _pointer, _pointer, _i32, _pointer, _i32, _i32, _i64, _i64, _pointer, _pointer],
        _i32,
    ),
    'salience_window_stats': (
        [_pointer, _i64, _i32, _i64, _i64, _pointer, _pointer, _pointer],
        _i32,
    ),
    'salience_contrast_floor': ([_pointer, _pointer, _i64, _i64, _f64, _pointer], _f64),
    'salience_contrast_apply': ([_pointer, _pointer, _pointer, _i64, _i64, _f64, _pointer], None),
    'salience_enhance': ([_pointer, _i64, _i32, _f64, _i64, _pointer, _pointer], _i32),
}

_kernels = KernelLibrary(Path(__file__).parent, _SIGNATURES)


def library() -> ctypes.CDLL | None:
    """Return the loaded kernels (loaded on first use), or None when they are missing."""
    return _kernels.library()


def load_error() -> str:
    """Why :func:`library` is None ("" when it loaded)."""
    return _kernels.load_error()


def require(array: np.ndarray, dtype, ndim: int, name: str) -> None:
    """Raise ValueError unless ``array`` is a C-contiguous ``ndim``-D array of ``dtype``."""
    if array.dtype != dtype or array.ndim != ndim or not array.flags.c_contiguous:
        raise ValueError(
            f'{name} must be a C-contiguous {ndim}-D {np.dtype(dtype).name} array, '
            f'got {array.ndim}-D {array.dtype}'
        )


def check_region_arguments(templates, query, bounds, weights, difference, sums=None) -> None:
    """Check the arguments of a region pass (see :func:`region_rows`)."""
    require(templates, np.uint8, 2, 'templates')
    require(query, np.uint8, 1, 'query')
    require(bounds, np.int32, 1, 'bounds')
    require(weights, np.float32, 1, 'weights')
    require(difference, np.float32, 1, 'difference')
    if not 0 < weights.size <= 256:
        raise ValueError(f'the kernels handle 1 to 256 regions, got {weights.size}')
    pixels = templates.shape[1]
    if (
        query.size < pixels + QUERY_PADDING
        or bounds.size != weights.size + 1
        or int(bounds[-1]) > pixels
    ):
        raise ValueError('query must be padded and bounds must fit the template rows')
    if difference.size != templates.shape[0]:
        raise ValueError('output shapes do not match the templates')
    if sums is not None and (
        sums.shape != (templates.shape[0], weights.size)
        or sums.dtype not in (np.uint16, np.int32)
        or not sums.flags.c_contiguous
    ):
        raise ValueError('sums must be C-contiguous uint16 or int32 of shape (templates, regions)')


def region_rows(
    templates, query, bounds, weights, difference, first: int, last: int, sums=None
) -> None:
    """
    Run ``salience_region_sad`` on template rows first..last-1.

    Arguments checked by :func:`check_region_arguments`.

    ``templates``: (count, pixels) uint8, region r in columns bounds[r]..bounds[r+1]-1.
    ``query``: (pixels + QUERY_PADDING,) uint8. ``weights``: (regions,) float32. Writes
    ``sums`` ((count, regions) uint16 or int32, grey levels; may be None) and ``difference``
    ((count,) float32, the sum of weights x sums) for those rows.
    """
    pixels, regions = templates.shape[1], weights.size
    row = None if sums is None else sums.ctypes.data + first * regions * sums.itemsize
    wide = sums is not None and sums.dtype == np.int32
    library().salience_region_sad(
        templates.ctypes.data + first * pixels,
        last - first,
        pixels,
        query.ctypes.data,
        bounds.ctypes.data,
        regions,
        weights.ctypes.data,
        None if wide else row,
        row if wide else None,
        difference.ctypes.data + 4 * first,
    )


def path_arguments(older: list[np.ndarray], starts: list[int], offsets: np.ndarray):
    """
    Return the checked ctypes arguments of :func:`path_partial` for the older frames' columns.

    All but the newest of ``offsets``' frames; ``offsets``: (slopes, frames) int64.
    """
    for column in older:
        require(column, np.float32, 1, 'column')
    require(offsets, np.int64, 2, 'offsets')
    if len(starts) != len(older) or offsets.shape[1] != len(older) + 1:
        raise ValueError('offsets, starts and columns must agree in frames')
    if offsets.shape[0] > 256 or offsets.shape[1] > 1024:
        raise ValueError(
            f'the kernels search at most 256 slopes over 1024 frames, got {offsets.shape}'
        )
    pointers = (ctypes.c_void_p * max(len(older), 1))(*[c.ctypes.data for c in older])
    start_array = np.asarray(list(starts) or [0], dtype=np.int64)
    sizes = np.array([c.size for c in older] or [0], dtype=np.int64)
    return len(older), pointers, start_array, sizes, offsets


def path_partial(arguments, lo: int, hi: int, partial: np.ndarray, velocity: np.ndarray) -> None:
    """
    ``salience_path_partial``.

    For end templates lo..hi-1, the best older-frame sum over the slopes into ``partial`` and its
    slope (templates per frame) into ``velocity`` (float32, hi - lo).
    """
    older, pointers, start_array, sizes, offsets = arguments
    library().salience_path_partial(
        pointers,
        start_array.ctypes.data,
        sizes.ctypes.data,
        older,
        offsets.ctypes.data,
        offsets.shape[1],
        offsets.shape[0],
        lo,
        hi,
        partial.ctypes.data,
        velocity.ctypes.data,
    )


_scratch = threading.local()


def _scratch_doubles(size: int) -> np.ndarray:
    """
    Return a per-thread float64 work buffer of at least ``size``.

    Reused: no page faults per call.
    """
    buffer = getattr(_scratch, 'buffer', None)
    if buffer is None or buffer.size < size:
        buffer = _scratch.buffer = np.empty(max(size, 1024), dtype=np.float64)
    return buffer


def enhance(
    column: np.ndarray,
    *,
    window: int,
    std_floor: float,
    median_stride: int = 1,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """
    ``salience_enhance`` of a float32 column (window >= 1) on this thread.

    See ``scoring.enhance_contrast``.

    The floor's median std is taken over every ``median_stride``-th template.
    """
    require(column, np.float32, 1, 'column')
    out = np.empty_like(column) if out is None else out
    require(out, np.float32, 1, 'out')
    if out.size != column.size:
        raise ValueError('out must match the column')
    scratch = _scratch_doubles(5 * column.size + 3)
    if (
        library().salience_enhance(
            column.ctypes.data,
            column.size,
            window,
            std_floor,
            median_stride,
            out.ctypes.data,
            scratch.ctypes.data,
        )
        != 0
    ):
        raise ValueError(
            f'window must be >= 1 template and median_stride >= 1, got {window}, {median_stride}'
        )
    return out


def window_stats(
    difference: np.ndarray,
    window: int,
    first: int,
    last: int,
    mean: np.ndarray,
    spread: np.ndarray,
) -> None:
    """
    ``salience_window_stats``.

    Local mean and std (float64) of entries first..last-1 of ``difference``.
    """
    if last > first:
        scratch = _scratch_doubles(3 * (last - first + window + 1))
        library().salience_window_stats(
            difference.ctypes.data,
            difference.size,
            window,
            first,
            last,
            mean.ctypes.data,
            spread.ctypes.data,
            scratch.ctypes.data,
        )


def contrast_floor(
    difference: np.ndarray, spread: np.ndarray, median_stride: int, std_floor: float
) -> float:
    """
    ``salience_contrast_floor``.

    std_floor x the median local std (every median_stride-th entry), >= 1e-9.
    """
    scratch = _scratch_doubles(difference.size // median_stride + 2)
    return library().salience_contrast_floor(
        difference.ctypes.data,
        spread.ctypes.data,
        difference.size,
        median_stride,
        std_floor,
        scratch.ctypes.data,
    )


def contrast_apply(
    difference: np.ndarray,
    mean: np.ndarray,
    spread: np.ndarray,
    floor: float,
    enhanced: np.ndarray,
) -> None:
    """
    ``salience_contrast_apply`` over the whole column.

    (d - mean) / max(spread, floor) into ``enhanced``.
    """
    library().salience_contrast_apply(
        difference.ctypes.data,
        mean.ctypes.data,
        spread.ctypes.data,
        0,
        difference.size,
        floor,
        enhanced.ctypes.data,
    )
