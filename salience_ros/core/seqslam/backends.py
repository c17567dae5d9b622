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
One interface for the matcher's heavy steps, on numpy/OpenCV or on the C kernels, chosen once.

:class:`Backend`: the region SAD pass over stored template rows, contrast enhancement,
the sequence (path) search, and :meth:`Backend.match_frame`, all three for one query
frame. :class:`NumpyBackend` runs the reference (:mod:`.scoring`, OpenCV absolute
differences); :class:`KernelBackend` the C kernels (:mod:`._binding`), on a thread pool
for large stores. Both give the same values (``test/unit/core/test_kernels.py``). A matcher or a
store calls :func:`select_backend` once, at construction.

Arrays are in the store's layout (:class:`~salience_ros.core.seqslam.store.TemplateStore`):
template rows of uint8 with each region's pixels contiguous (region r in bytes
bounds[r]..bounds[r+1]-1), queries in the same order followed by ``QUERY_PADDING`` zeros.
Differences are in patch-std units (lower is more similar), enhanced differences in local
standard deviations, sequence scores their path means (lower is better).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
import os
import threading

import cv2
import numpy as np

from . import _binding
from ._binding import QUERY_PADDING
from .scoring import add_newest, enhance_contrast, median_stride, offset_table, path_scores

__all__ = [
    'QUERY_PADDING',
    'Backend',
    'NumpyBackend',
    'KernelBackend',
    'select_backend',
    'kernels_available',
]

#: Templates compared per block by the numpy/OpenCV region pass, so a block stays in cache.
_CHUNK_TEMPLATES = 1024
#: Threads of the kernels' pool (one pool per process).
_THREADS = max(1, min(os.cpu_count() or 1, 4))


class Backend:
    """
    The matcher's heavy steps.

    Subclasses implement :meth:`region_sad`, :meth:`enhance` and :meth:`path_scores`;
    :meth:`difference_column` and :meth:`match_frame` compose them.
    """

    name = 'abstract'

    def region_sad(
        self,
        stored: np.ndarray,
        query: np.ndarray,
        bounds: np.ndarray,
        weights: np.ndarray,
        sums: np.ndarray | None,
        difference: np.ndarray,
    ) -> None:
        """
        One pass over ``stored`` ((rows, pixels) uint8).

        Each row's per-region SAD to ``query`` into ``sums`` ((rows, regions) uint16 or int32 grey
        levels; skipped when None) and the weighted sum of them (``weights``: (regions,) float32)
        into ``difference`` ((rows,) float32).
        """
        raise NotImplementedError

    def enhance(
        self, column: np.ndarray, *, window: int, std_floor: float, out: np.ndarray | None = None
    ) -> np.ndarray:
        """As :func:`.scoring.enhance_contrast`."""
        raise NotImplementedError

    def path_scores(
        self,
        columns: list[np.ndarray],
        templates: int,
        *,
        vmin: float,
        vmax: float,
        starts: list[int] | None = None,
        end_range: tuple[int, int] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """As :func:`.scoring.path_scores`."""
        raise NotImplementedError

    def difference_column(
        self,
        stored: np.ndarray,
        queries: list[np.ndarray],
        bounds: np.ndarray,
        weights: np.ndarray,
        *,
        sums: np.ndarray | None = None,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """
        Weighted difference column of ``stored``.

        The minimum over ``queries`` (one per offset) of :meth:`region_sad`; ``sums`` ((offsets,
        rows, regions)) receives every offset's region sums. ``out``: a (rows,) float32 buffer to
        write into when it fits.
        """
        column = None
        for k, query in enumerate(queries):
            fits = k == 0 and out is not None and out.shape == (stored.shape[0],)
            difference = out if fits else np.empty(stored.shape[0], dtype=np.float32)
            self.region_sad(
                stored, query, bounds, weights, None if sums is None else sums[k], difference
            )
            column = difference if column is None else np.minimum(column, difference, out=column)
        return column

    def match_frame(
        self,
        stored: np.ndarray,
        queries: list[np.ndarray],
        bounds: np.ndarray,
        weights: np.ndarray,
        *,
        older: list[np.ndarray],
        starts: list[int],
        lo: int,
        vmin: float,
        vmax: float,
        window: int,
        std_floor: float,
        difference: np.ndarray,
        enhanced: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        One query frame against ``stored`` (templates lo.. of the store, one query per offset).

        Writes the difference column into ``difference`` ((rows,) float32); returns its
        enhanced column (``enhanced`` when it could be written there), and the sequence
        search over the ``older`` enhanced columns (starting at templates ``starts``) and the
        new one: the best mean per end template lo..lo+rows-1 and its slope, as
        :meth:`path_scores`. The returned arrays may be work buffers of this backend, valid
        until its next call on this thread.
        """
        self.difference_column(stored, queries, bounds, weights, out=difference)
        enhanced = self.enhance(difference, window=window, std_floor=std_floor, out=enhanced)
        hi = lo + stored.shape[0]
        best, velocity = self.path_scores(
            [*older, enhanced], hi, vmin=vmin, vmax=vmax, starts=[*starts, lo], end_range=(lo, hi)
        )
        return enhanced, best, velocity

    def __repr__(self) -> str:
        return f'{type(self).__name__}()'


class NumpyBackend(Backend):
    """The numpy reference (:mod:`.scoring`), OpenCV absolute differences for the region pass."""

    name = 'numpy'

    def region_sad(self, stored, query, bounds, weights, sums, difference) -> None:
        chunk = _CHUNK_TEMPLATES
        tiled = np.tile(query[: stored.shape[1]], (min(chunk, max(stored.shape[0], 1)), 1))
        for first in range(0, stored.shape[0], chunk):
            last = min(first + chunk, stored.shape[0])
            absolute = cv2.absdiff(stored[first:last], tiled[: last - first])
            block = np.add.reduceat(absolute, bounds[:-1], axis=1, dtype=np.int32)
            if sums is not None:
                sums[first:last] = block
            difference[first:last] = block.astype(np.float32) @ weights

    def enhance(self, column, *, window, std_floor, out=None) -> np.ndarray:
        return enhance_contrast(column, window=window, std_floor=std_floor, out=out)

    def path_scores(self, columns, templates, *, vmin, vmax, starts=None, end_range=None):
        return path_scores(
            columns, templates, vmin=vmin, vmax=vmax, starts=starts, end_range=end_range
        )


_pool: ThreadPoolExecutor | None = None
_pool_lock = threading.Lock()


def _executor() -> ThreadPoolExecutor:
    global _pool
    if _pool is None:
        with _pool_lock:
            if _pool is None:
                _pool = ThreadPoolExecutor(_THREADS, thread_name_prefix='salience-kernel')
    return _pool


def _run_each(work, parts: list[tuple[int, int]]) -> None:
    """work(part, first, last) for each stretch, on the pool when there are several."""
    if len(parts) <= 1:
        for part, (first, last) in enumerate(parts):
            work(part, first, last)
        return
    for future in [
        _executor().submit(work, part, first, last) for part, (first, last) in enumerate(parts)
    ]:
        future.result()


class KernelBackend(Backend):
    """
    The C kernels of ``_kernels.c``.

    A store of ``threaded_templates`` rows or more is split over the process's pool of up to 4
    threads (the split does not change any value).
    """

    name = 'kernels'

    def __init__(self, *, threaded_templates: int = 16384) -> None:
        reason = _kernels_unavailable()
        if reason:
            raise ValueError(f'the C kernels are not available: {reason}')
        if threaded_templates < 1:
            raise ValueError(f'threaded_templates must be >= 1, got {threaded_templates}')
        self.threaded_templates = int(threaded_templates)
        self._work = (
            threading.local()
        )  # per-thread buffers of match_frame (mean, spread, best, velocity)

    def __repr__(self) -> str:
        return f'KernelBackend(threaded_templates={self.threaded_templates})'

    def _split(self, count: int) -> list[tuple[int, int]]:
        parts = _THREADS if count >= self.threaded_templates else 1
        edges = np.linspace(0, count, parts + 1).astype(np.int64)
        return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]

    def _run_parts(self, work, count: int) -> None:
        _run_each(lambda part, first, last: work(first, last), self._split(count))

    def region_sad(self, stored, query, bounds, weights, sums, difference) -> None:
        _binding.check_region_arguments(stored, query, bounds, weights, difference, sums)
        self._run_parts(
            lambda first, last: _binding.region_rows(
                stored, query, bounds, weights, difference, first, last, sums
            ),
            stored.shape[0],
        )

    def enhance(self, column, *, window, std_floor, out=None) -> np.ndarray:
        if not (
            isinstance(column, np.ndarray)
            and column.dtype == np.float32
            and column.ndim == 1
            and window > 0
            and std_floor >= 0
            and column.size
        ):
            return enhance_contrast(column, window=window, std_floor=std_floor, out=out)
        if out is not None and (out.dtype != np.float32 or out.shape != column.shape):
            out = None
        return _binding.enhance(
            np.ascontiguousarray(column),
            window=window,
            std_floor=std_floor,
            median_stride=median_stride(column.size),
            out=out,
        )

    def path_scores(self, columns, templates, *, vmin, vmax, starts=None, end_range=None):
        frames = len(columns)
        starts = [0] * frames if starts is None else starts
        lo, hi = (0, templates) if end_range is None else end_range
        slopes = offset_table(frames, vmin, vmax)
        if not all(c.dtype == np.float32 and c.flags.c_contiguous for c in columns):
            return path_scores(
                columns, templates, vmin=vmin, vmax=vmax, starts=starts, end_range=end_range
            )
        if hi < lo:
            raise ValueError(
                f'need columns and an end range, got {len(columns)} columns, {lo}..{hi}'
            )
        arguments = _binding.path_arguments(columns[:-1], starts[:-1], slopes)
        best = np.empty(hi - lo, dtype=np.float32)
        best_velocity = np.empty(hi - lo, dtype=np.float32)

        def work(first: int, last: int) -> None:
            _binding.path_partial(
                arguments, lo + first, lo + last, best[first:last], best_velocity[first:last]
            )

        self._run_parts(work, hi - lo)
        return add_newest(best, columns[-1], starts[-1], lo, frames), best_velocity

    def _buffers(self, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """
        Return this thread's work buffers of ``size``.

        (mean, spread) float64 and (best, velocity) float32.
        """
        work = getattr(self._work, 'buffer', None)
        if work is None or work.shape[1] < size:
            work = self._work.buffer = np.empty((4, max(size, 1024)), dtype=np.float64)
        return (
            work[0, :size],
            work[1, :size],
            work[2].view(np.float32)[:size],
            work[3].view(np.float32)[:size],
        )

    def match_frame(
        self,
        stored,
        queries,
        bounds,
        weights,
        *,
        older,
        starts,
        lo,
        vmin,
        vmax,
        window,
        std_floor,
        difference,
        enhanced,
    ):
        """
        As :meth:`Backend.match_frame`.

        With one offset, in one threaded C pass: each thread takes a stretch of templates and does
        both its SAD and its older frames' path sums, one thread starting with the path search
        while the other streams its SAD, so the compute hides behind the memory; the windows across
        the split, the contrast floor and the newest frame are finished after the join.
        """
        if len(queries) != 1:
            return super().match_frame(
                stored,
                queries,
                bounds,
                weights,
                older=older,
                starts=starts,
                lo=lo,
                vmin=vmin,
                vmax=vmax,
                window=window,
                std_floor=std_floor,
                difference=difference,
                enhanced=enhanced,
            )
        query = queries[0]
        _binding.check_region_arguments(stored, query, bounds, weights, difference)
        count = stored.shape[0]
        _binding.require(enhanced, np.float32, 1, 'enhanced')
        if enhanced.size != count:
            raise ValueError(
                f'enhanced must have one entry a template row ({count}), got {enhanced.size}'
            )
        if window < 0 or not std_floor >= 0:
            raise ValueError(f'need window >= 0 and std_floor >= 0, got {window}, {std_floor}')
        arguments = _binding.path_arguments(
            older, starts, offset_table(len(older) + 1, vmin, vmax)
        )
        parts = self._split(count)
        if not parts:
            raise ValueError('no template rows to match against')
        mean, spread, best, velocity = self._buffers(count)
        half, rest = window // 2, window - window // 2

        def own_stats(first: int, last: int) -> tuple[int, int]:
            """
            Return the entries whose window lies inside this part's rows.

            Or is clipped by the column's ends.
            """
            low = first if first == 0 else min(first + half, last)
            high = last if last == count else max(last - rest, low)
            return low, high

        def path(first: int, last: int) -> None:
            _binding.path_partial(
                arguments, lo + first, lo + last, best[first:last], velocity[first:last]
            )

        def differences(first: int, last: int) -> None:
            _binding.region_rows(stored, query, bounds, weights, difference, first, last)
            if window > 0:
                _binding.window_stats(difference, window, *own_stats(first, last), mean, spread)

        def work(part: int, first: int, last: int) -> None:
            for step in (differences, path) if part % 2 else (path, differences):
                step(first, last)

        _run_each(work, parts)
        if window == 0:
            np.copyto(enhanced, difference)
        else:
            for before, after in zip(parts[:-1], parts[1:]):  # windows across two parts
                _binding.window_stats(
                    difference, window, own_stats(*before)[1], own_stats(*after)[0], mean, spread
                )
            floor = _binding.contrast_floor(difference, spread, median_stride(count), std_floor)
            _binding.contrast_apply(difference, mean, spread, floor, enhanced)
        add_newest(best, enhanced, lo, lo, len(older) + 1)
        return enhanced, best, velocity


def _kernels_unavailable() -> str:
    """Why the kernels cannot be used ("" when they can)."""
    if os.environ.get('SALIENCE_ROS_KERNELS', '1') == '0':
        return 'disabled by SALIENCE_ROS_KERNELS=0'
    return '' if _binding.library() is not None else _binding.load_error()


def kernels_available() -> bool:
    """
    Return True when the C kernels are built, load, and are not disabled.

    ``SALIENCE_ROS_KERNELS=0`` disables them.
    """
    return not _kernels_unavailable()


def select_backend(name: str = 'auto') -> Backend:
    """
    Return the backend called ``name``.

    "numpy", "kernels" (ValueError with the reason when they are not available), or "auto": the
    kernels when available, else numpy. Call it once per matcher or store.
    """
    if name == 'auto':
        return KernelBackend() if kernels_available() else NumpyBackend()
    if name == 'numpy':
        return NumpyBackend()
    if name == 'kernels':
        return KernelBackend()
    raise ValueError(f"backend must be 'auto', 'numpy' or 'kernels', got {name!r}")


def resolve_backend(backend: Backend | str | None) -> Backend:
    """
    Return a backend instance from an instance, a :func:`select_backend` name, or None.

    None means "auto".
    """
    if backend is None or isinstance(backend, str):
        return select_backend('auto' if backend is None else backend)
    if not isinstance(backend, Backend):
        raise ValueError(
            f"backend must be a Backend or one of 'auto', 'numpy', 'kernels', got {backend!r}"
        )
    return backend
