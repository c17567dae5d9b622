"""The C kernels of ``_kernels.c`` (region SAD, contrast enhancement, path search, and
:func:`match_frame`, all three for one query frame in one threaded pass).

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
        try:
            signatures = {
                "salience_region_sad": ([_pointer, _i64, _i32, _pointer, _pointer, _i32, _pointer, _pointer,
                                         _pointer, _pointer], None),
                "salience_path_partial": ([_pointer, _pointer, _pointer, _i32, _pointer, _i32, _i32, _i64, _i64,
                                           _pointer, _pointer], _i32),
                "salience_window_stats": ([_pointer, _i64, _i32, _i64, _i64, _pointer, _pointer, _pointer], _i32),
                "salience_contrast_floor": ([_pointer, _pointer, _i64, _i64, _f64, _pointer], _f64),
                "salience_contrast_apply": ([_pointer, _pointer, _pointer, _i64, _i64, _f64, _pointer], None),
                "salience_enhance": ([_pointer, _i64, _i32, _f64, _i64, _pointer, _pointer], _i32),
            }
            for name, (arguments, result) in signatures.items():
                function = getattr(library, name)
                function.argtypes, function.restype = arguments, result
        except AttributeError:  # a stale build from an older source: use the numpy path
            continue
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
    """work(first, last) over the stretches of _split(count), on the pool when there are several."""
    _run_each(lambda part, first, last: work(first, last), _split(count))


def _run_each(work, parts: list[tuple[int, int]]) -> None:
    """work(part, first, last) for each stretch, on the pool when there are several."""
    if len(parts) <= 1:
        for part, (first, last) in enumerate(parts):
            work(part, first, last)
        return
    for future in [_executor().submit(work, part, first, last) for part, (first, last) in enumerate(parts)]:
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
    _check_region_arguments(templates, query, bounds, weights, difference)
    count, pixels = templates.shape
    regions = weights.size
    if sums is not None and (sums.shape != (count, regions) or sums.dtype not in (np.uint16, np.int32)
                             or not sums.flags.c_contiguous):
        raise ValueError("sums must be C-contiguous uint16 or int32 of shape (templates, regions)")
    wide = sums is not None and sums.dtype == np.int32

    def work(first: int, last: int) -> None:
        row = 0 if sums is None else sums.ctypes.data + first * regions * sums.itemsize
        _region_rows(templates, query, bounds, weights, difference, first, last,
                     None if wide or sums is None else row, row if wide else None)

    _run_parts(work, count)


def _check_region_arguments(templates, query, bounds, weights, difference) -> None:
    _require(templates, np.uint8, 2, "templates")
    _require(query, np.uint8, 1, "query")
    _require(bounds, np.int32, 1, "bounds")
    _require(weights, np.float32, 1, "weights")
    _require(difference, np.float32, 1, "difference")
    if not 0 < weights.size <= 256:
        raise ValueError(f"the kernels handle 1 to 256 regions, got {weights.size}")
    pixels = templates.shape[1]
    if query.size < pixels + QUERY_PADDING or bounds.size != weights.size + 1 or int(bounds[-1]) > pixels:
        raise ValueError("query must be padded and bounds must fit the template rows")
    if difference.size != templates.shape[0]:
        raise ValueError("output shapes do not match the templates")


def _region_rows(templates, query, bounds, weights, difference, first: int, last: int, sums16=None,
                 sums32=None) -> None:
    pixels = templates.shape[1]
    _library.salience_region_sad(templates.ctypes.data + first * pixels, last - first, pixels, query.ctypes.data,
                                 bounds.ctypes.data, weights.size, weights.ctypes.data, sums16, sums32,
                                 difference.ctypes.data + 4 * first)


def _path_arguments(older: list[np.ndarray], starts: list[int], offsets: np.ndarray):
    """ctypes arguments for the older frames' columns (all but the newest of offsets' frames)."""
    for column in older:
        _require(column, np.float32, 1, "column")
    _require(offsets, np.int64, 2, "offsets")
    if len(starts) != len(older) or offsets.shape[1] != len(older) + 1:
        raise ValueError("offsets, starts and columns must agree in frames")
    if offsets.shape[0] > 256 or offsets.shape[1] > 1024:
        raise ValueError(f"the kernels search at most 256 slopes over 1024 frames, got {offsets.shape}")
    pointers = (ctypes.c_void_p * max(len(older), 1))(*[c.ctypes.data for c in older])
    start_array = np.asarray(list(starts) or [0], dtype=np.int64)
    sizes = np.array([c.size for c in older] or [0], dtype=np.int64)
    return len(older), pointers, start_array, sizes


def _path_partial(arguments, offsets: np.ndarray, lo: int, hi: int, partial: np.ndarray, velocity: np.ndarray
                  ) -> None:
    older, pointers, start_array, sizes = arguments
    _library.salience_path_partial(pointers, start_array.ctypes.data, sizes.ctypes.data, older, offsets.ctypes.data,
                                   offsets.shape[1], offsets.shape[0], lo, hi, partial.ctypes.data,
                                   velocity.ctypes.data)


def add_newest(partial: np.ndarray, newest: np.ndarray, start: int, lo: int, frames: int) -> np.ndarray:
    """Finish the sequence search in place: partial[e - lo] += newest[e - start] where that
    entry exists (the newest frame's offset is 0 on every slope), then / frames."""
    first, last = max(lo, start), min(lo + partial.size, start + newest.size)
    if last > first:
        target = partial[first - lo:last - lo]
        np.add(target, newest[first - start:last - start], out=target)
    partial /= np.float32(frames)
    return partial


def path_scores(columns: list[np.ndarray], starts: list[int], offsets: np.ndarray, lo: int, hi: int
                ) -> tuple[np.ndarray, np.ndarray]:
    """Best straight-path mean over the slopes ``offsets`` ((slopes, frames) int64) for end templates lo..hi-1.

    See :func:`salience_ros.core.seqslam.path_scores`; returns (best, best_velocity) float32.
    """
    if hi < lo or not columns:
        raise ValueError(f"need columns and an end range, got {len(columns)} columns, {lo}..{hi}")
    arguments = _path_arguments(columns[:-1], starts[:-1], offsets)
    best = np.empty(hi - lo, dtype=np.float32)
    best_velocity = np.empty(hi - lo, dtype=np.float32)

    def work(first: int, last: int) -> None:
        _path_partial(arguments, offsets, lo + first, lo + last, best[first:last], best_velocity[first:last])

    _run_parts(work, hi - lo)
    return add_newest(best, columns[-1], starts[-1], lo, len(columns)), best_velocity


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


def _window_stats(difference: np.ndarray, window: int, first: int, last: int, mean: np.ndarray,
                  spread: np.ndarray) -> None:
    if last > first:
        scratch = _scratch_doubles(3 * (last - first + window + 1))
        _library.salience_window_stats(difference.ctypes.data, difference.size, window, first, last,
                                       mean.ctypes.data, spread.ctypes.data, scratch.ctypes.data)


def match_frame(templates: np.ndarray, query: np.ndarray, bounds: np.ndarray, weights: np.ndarray, *,
                older: list[np.ndarray], starts: list[int], offsets: np.ndarray, lo: int, window: int,
                std_floor: float, median_stride: int, difference: np.ndarray, enhanced: np.ndarray,
                best: np.ndarray, velocity: np.ndarray, mean: np.ndarray, spread: np.ndarray) -> None:
    """One query frame against the template rows ``templates`` (templates lo.. of the store).

    Writes the masked difference column (as :func:`region_sad`), its contrast-enhanced
    column (as :func:`enhance`; ``window`` 0 copies it), and the sequence search over the
    ``older`` enhanced columns and the new one (as :func:`path_scores`: best mean per end
    template and its slope). ``mean`` and ``spread`` (float64) are work buffers; all arrays
    have one entry a template row. On several threads each takes a stretch of templates
    and does both its SAD and its older frames' path sums, one thread starting with the
    path search while the other streams its SAD, so the compute hides behind the memory.
    """
    _check_region_arguments(templates, query, bounds, weights, difference)
    count = templates.shape[0]
    for name, array, dtype in (("enhanced", enhanced, np.float32), ("best", best, np.float32),
                               ("velocity", velocity, np.float32), ("mean", mean, np.float64),
                               ("spread", spread, np.float64)):
        _require(array, dtype, 1, name)
        if array.size != count:
            raise ValueError(f"{name} must have one entry a template row ({count}), got {array.size}")
    if window < 0 or median_stride < 1 or not std_floor >= 0:
        raise ValueError(f"need window >= 0, median_stride >= 1 and std_floor >= 0, got {window}, "
                         f"{median_stride}, {std_floor}")
    arguments = _path_arguments(older, starts, offsets)
    half, rest = window // 2, window - window // 2
    parts = _split(count)
    if not parts:
        raise ValueError("no template rows to match against")

    def own_stats(first: int, last: int) -> tuple[int, int]:
        """Entries whose window lies inside this part's rows (or is clipped by the column's ends)."""
        low = first if first == 0 else min(first + half, last)
        high = last if last == count else max(last - rest, low)
        return low, high

    def path(first: int, last: int) -> None:
        _path_partial(arguments, offsets, lo + first, lo + last, best[first:last], velocity[first:last])

    def differences(first: int, last: int) -> None:
        _region_rows(templates, query, bounds, weights, difference, first, last)
        if window > 0:
            _window_stats(difference, window, *own_stats(first, last), mean, spread)

    def work(part: int, first: int, last: int) -> None:
        for step in (differences, path) if part % 2 else (path, differences):
            step(first, last)

    _run_each(work, parts)
    if window == 0:
        np.copyto(enhanced, difference)
    else:
        for before, after in zip(parts[:-1], parts[1:]):  # windows across two parts
            _window_stats(difference, window, own_stats(*before)[1], own_stats(*after)[0], mean, spread)
        scratch = _scratch_doubles(count // median_stride + 2)
        floor = _library.salience_contrast_floor(difference.ctypes.data, spread.ctypes.data, count, median_stride,
                                                 std_floor, scratch.ctypes.data)
        _library.salience_contrast_apply(difference.ctypes.data, mean.ctypes.data, spread.ctypes.data, 0, count,
                                         floor, enhanced.ctypes.data)
    add_newest(best, enhanced, lo, lo, len(older) + 1)
