"""The C kernels of ``_kernels.c`` (fused region SAD, contrast enhancement, path search).

Built by ``pip install`` as an optional extension and loaded with ctypes; when it is
missing (no C compiler at install) or disabled with ``SALIENCE_ROS_KERNELS=0``,
:func:`available` is False and :mod:`salience_ros.core.seqslam` uses its numpy/OpenCV
path, which computes the same values. Callers pass C-contiguous arrays of the documented
dtypes; these wrappers check shapes and dtypes so a bad call raises ``ValueError``
instead of reading out of bounds.
"""
from __future__ import annotations

import ctypes
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path

import numpy as np

#: Bytes readable past a query's pixels, required by the AVX2 region kernel.
QUERY_PADDING = 32
#: Templates below which one thread does the whole region pass.
_THREADED_TEMPLATES = 16384

_pointer = ctypes.c_void_p
_i64, _i32, _f64 = ctypes.c_int64, ctypes.c_int32, ctypes.c_double


def _load() -> ctypes.CDLL | None:
    if os.environ.get("SALIENCE_ROS_KERNELS", "1") == "0":
        return None
    for path in sorted(Path(__file__).parent.glob("_kernels*.so")):
        try:
            library = ctypes.CDLL(str(path))
        except OSError:
            continue
        library.salience_region_sad.argtypes = [_pointer, _i64, _i32, _pointer, _pointer, _i32, _pointer,
                                                _pointer, _pointer, _pointer]
        library.salience_region_sad.restype = None
        library.salience_path_scores.argtypes = [_pointer, _pointer, _pointer, _i32, _pointer, _i32, _i64, _i64,
                                                 _pointer, _pointer]
        library.salience_path_scores.restype = _i32
        library.salience_enhance.argtypes = [_pointer, _i64, _i32, _f64, _i64, _pointer, _pointer]
        library.salience_enhance.restype = _i32
        return library
    return None


_library = _load()
_enabled = True
_pool: ThreadPoolExecutor | None = None
_threads = max(1, min(os.cpu_count() or 1, 4))


def available() -> bool:
    """True when the C kernels are loaded and enabled."""
    return _library is not None and _enabled


@contextmanager
def disabled():
    """Use the numpy/OpenCV path inside the block (for comparisons and benchmarks)."""
    global _enabled
    previous, _enabled = _enabled, False
    try:
        yield
    finally:
        _enabled = previous


def _split(count: int) -> list[tuple[int, int]]:
    parts = _threads if count >= _THREADED_TEMPLATES else 1
    edges = np.linspace(0, count, parts + 1).astype(np.int64)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def _executor() -> ThreadPoolExecutor:
    global _pool
    if _pool is None:
        _pool = ThreadPoolExecutor(_threads, thread_name_prefix="salience-kernel")
    return _pool


def _run_parts(work, count: int) -> None:
    parts = _split(count)
    if len(parts) <= 1:
        for first, last in parts:
            work(first, last)
        return
    for future in [_executor().submit(work, first, last) for first, last in parts]:
        future.result()


def _require(array: np.ndarray, dtype, ndim: int, name: str) -> None:
    if array.dtype != dtype or array.ndim != ndim or not array.flags.c_contiguous:
        raise ValueError(f"{name} must be a C-contiguous {ndim}-D {np.dtype(dtype).name} array, "
                         f"got {array.ndim}-D {array.dtype}")


def region_sad(templates: np.ndarray, query: np.ndarray, bounds: np.ndarray, weights: np.ndarray,
               sums: np.ndarray | None, difference: np.ndarray) -> None:
    """Per-region SAD of each template row to ``query``, and their weighted sum.

    ``templates``: (count, pixels) uint8, region r in columns bounds[r]..bounds[r+1]-1.
    ``query``: (pixels + QUERY_PADDING,) uint8. ``weights``: (regions,) float32.
    Writes ``sums`` ((count, regions) uint16 or int32, grey levels; may be None) and
    ``difference`` ((count,) float32, sum of weights x sums). Runs on several threads
    for large stores.
    """
    _require(templates, np.uint8, 2, "templates")
    count, pixels = templates.shape
    regions = weights.size
    _require(query, np.uint8, 1, "query")
    _require(bounds, np.int32, 1, "bounds")
    _require(weights, np.float32, 1, "weights")
    _require(difference, np.float32, 1, "difference")
    if not 0 < regions <= 256:
        raise ValueError(f"the kernels handle 1 to 256 regions, got {regions}")
    if query.size < pixels + QUERY_PADDING or bounds.size != regions + 1 or int(bounds[-1]) > pixels:
        raise ValueError("query must be padded and bounds must fit the template rows")
    if difference.size != count or (sums is not None and sums.shape != (count, regions)):
        raise ValueError("output shapes do not match the templates")
    if sums is not None and (sums.dtype not in (np.uint16, np.int32) or not sums.flags.c_contiguous):
        raise ValueError("sums must be C-contiguous uint16 or int32")
    wide = sums is not None and sums.dtype == np.int32

    def work(first: int, last: int) -> None:
        row = 0 if sums is None else sums.ctypes.data + first * regions * sums.itemsize
        _library.salience_region_sad(templates.ctypes.data + first * pixels, last - first, pixels,
                                     query.ctypes.data, bounds.ctypes.data, regions, weights.ctypes.data,
                                     None if wide or sums is None else row, row if wide else None,
                                     difference.ctypes.data + 4 * first)

    _run_parts(work, count)


def path_scores(columns: list[np.ndarray], starts: list[int], offsets: np.ndarray, lo: int, hi: int
                ) -> tuple[np.ndarray, np.ndarray]:
    """Best straight-path mean over the slopes ``offsets`` ((slopes, frames) int64) for end templates lo..hi-1.

    See :func:`salience_ros.core.seqslam.path_scores`; returns (best, best_velocity) float32.
    """
    frames = len(columns)
    for column in columns:
        _require(column, np.float32, 1, "column")
    _require(offsets, np.int64, 2, "offsets")
    if offsets.shape[1] != frames or len(starts) != frames or hi < lo:
        raise ValueError("offsets, starts and columns must agree in frames")
    if offsets.shape[0] > 256 or frames > 1024:
        raise ValueError(f"the kernels search at most 256 slopes over 1024 frames, got {offsets.shape}")
    pointers = (ctypes.c_void_p * frames)(*[c.ctypes.data for c in columns])
    start_array = np.asarray(starts, dtype=np.int64)
    sizes = np.array([c.size for c in columns], dtype=np.int64)
    best = np.empty(hi - lo, dtype=np.float32)
    best_velocity = np.empty(hi - lo, dtype=np.float32)

    def work(first: int, last: int) -> None:
        _library.salience_path_scores(pointers, start_array.ctypes.data, sizes.ctypes.data, frames,
                                      offsets.ctypes.data, offsets.shape[0], lo + first, lo + last,
                                      best.ctypes.data + 4 * first, best_velocity.ctypes.data + 4 * first)

    _run_parts(work, hi - lo)
    return best, best_velocity


_scratch = threading.local()


def _scratch_doubles(size: int) -> np.ndarray:
    """A per-thread float64 work buffer of at least ``size`` (reused: no page faults per call)."""
    buffer = getattr(_scratch, "buffer", None)
    if buffer is None or buffer.size < size:
        buffer = _scratch.buffer = np.empty(max(size, 1024), dtype=np.float64)
    return buffer


def enhance(column: np.ndarray, *, window: int, std_floor: float, median_stride: int = 1,
            out: np.ndarray | None = None) -> np.ndarray:
    """Local contrast enhancement of a float32 column (window >= 1); see ``seqslam.enhance_contrast``.

    The floor's median std is taken over every ``median_stride``-th template.
    """
    _require(column, np.float32, 1, "column")
    out = np.empty_like(column) if out is None else out
    _require(out, np.float32, 1, "out")
    if out.size != column.size:
        raise ValueError("out must match the column")
    scratch = _scratch_doubles(5 * column.size + 3)
    if _library.salience_enhance(column.ctypes.data, column.size, window, std_floor, median_stride,
                                 out.ctypes.data, scratch.ctypes.data) != 0:
        raise ValueError(f"window must be >= 1 template and median_stride >= 1, got {window}, {median_stride}")
    return out
