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
The numpy reference scoring of SeqSLAM: contrast enhancement, the sequence search, the margin.

Pure numpy, no backend switching: these functions define the values. Their C twins in
``_kernels.c`` compute the same values faster, and ``test/unit/core/test_kernels.py`` (the
differential test) keeps the two identical, so a change here is a change there too:

* :func:`enhance_contrast` <-> ``salience_enhance`` (= ``salience_window_stats``,
  ``salience_contrast_floor``, ``salience_contrast_apply``, the same float64 steps; the
  threaded frame pass calls those three per stretch of templates);
  :func:`median_stride` is passed to them as ``stride``.
* :func:`path_scores` <-> ``salience_path_partial`` (the older frames' sums per slope);
  both finish with :func:`add_newest`.
* The region SAD (:meth:`~salience_ros.core.seqslam.backends.NumpyBackend.region_sad`)
  <-> ``salience_region_sad``.

Units and directions: an *enhanced difference* is a difference (patch-std units, lower is
more similar) as its deviation from the local mean in local standard deviations
(negative = more similar than the neighbourhood); a *sequence score* is the mean enhanced
difference along a path (lower is better); the *margin* of :func:`distinctiveness` is
>= 0, **higher is better**.
"""

from __future__ import annotations

import numpy as np

#: Templates over which the contrast floor's median is taken at most (a stride beyond).
MEDIAN_SAMPLE = 4096


def median_stride(templates: int) -> int:
    """
    Every how many templates the contrast floor's median std is sampled.

    ceil(templates / 4096), >= 1.
    """
    return max(1, -(-int(templates) // MEDIAN_SAMPLE))


def enhance_contrast(
    column: np.ndarray, *, window: int, std_floor: float, out: np.ndarray | None = None
) -> np.ndarray:
    """
    Local contrast enhancement of one difference column (over templates).

    Each entry becomes ``(d - mean) / max(std, std_floor * median_std)`` where mean
    and std are taken over the ``window`` templates centred on it (clipped at the
    ends) and ``median_std`` is the median std over all templates (over every k-th
    of a column longer than 4096, k = ceil(length / 4096)). Missing entries (NaN)
    stay NaN and do not count. Returns ``float32`` (enhanced-difference units, lower
    is more similar); ``out``, a float32 array of the column's shape, is a buffer it
    may write into and return (reused between calls).
    """
    stride = median_stride(np.size(column))
    if out is not None and (out.dtype != np.float32 or out.shape != np.shape(column)):
        out = None
    column = np.asarray(column, dtype=np.float64)
    if column.ndim != 1:
        raise ValueError(f'column must be 1-D, got shape {column.shape}')
    if window < 0 or std_floor < 0:
        raise ValueError('window and std_floor must be >= 0')
    if window == 0 or column.size == 0:
        return column.astype(np.float32)
    valid = np.isfinite(column)
    values = np.where(valid, column, 0.0)
    n = column.size
    half = window // 2
    low = np.clip(np.arange(n) - half, 0, n)
    high = np.clip(np.arange(n) + (window - half), 0, n)
    c0 = np.concatenate(([0.0], np.cumsum(valid)))
    c1 = np.concatenate(([0.0], np.cumsum(values)))
    c2 = np.concatenate(([0.0], np.cumsum(values * values)))
    count = np.maximum(c0[high] - c0[low], 1.0)
    mean = (c1[high] - c1[low]) / count
    std = np.sqrt(np.maximum((c2[high] - c2[low]) / count - mean * mean, 0.0))
    sampled = std[::stride][valid[::stride]]
    typical = np.median(sampled) if sampled.size else 0.0
    floor = max(std_floor * typical, 1e-9)
    enhanced = (column - mean) / np.maximum(std, floor)
    if out is None:
        return enhanced.astype(np.float32)
    out[...] = enhanced
    return out


def velocity_offsets(frames: int, *, vmin: float, vmax: float) -> list[np.ndarray]:
    """
    Template offsets back in time of every distinct straight path over ``frames`` frames.

    Returns one int array per path slope: entry ``t`` (0 = oldest frame) is how
    many templates before the path's end template the path is at frame ``t``.
    Slopes are all integer total displacements from ``round(vmin*(frames-1))``
    to ``round(vmax*(frames-1))``, so the search is exhaustive at one-template
    resolution.
    """
    if frames < 1:
        raise ValueError(f'frames must be >= 1, got {frames}')
    span = frames - 1
    if span == 0:
        return [np.zeros(1, dtype=np.int64)]
    lo = max(int(round(vmin * span)), 0)
    hi = max(int(round(vmax * span)), lo)
    back = np.arange(span, -1, -1, dtype=np.float64)
    return [np.rint(back * total / span).astype(np.int64) for total in range(lo, hi + 1)]


_offset_tables: dict[tuple[int, float, float], np.ndarray] = {}


def offset_table(frames: int, vmin: float, vmax: float) -> np.ndarray:
    """
    Return :func:`velocity_offsets` as one C-contiguous (slopes, frames) int64 array.

    Cached: do not write.
    """
    key = (frames, vmin, vmax)
    if key not in _offset_tables:
        _offset_tables[key] = np.ascontiguousarray(
            np.stack(velocity_offsets(frames, vmin=vmin, vmax=vmax))
        )
    return _offset_tables[key]


def add_newest(
    partial: np.ndarray, newest: np.ndarray, start: int, lo: int, frames: int
) -> np.ndarray:
    """
    Finish the sequence search in place.

    Partial[e - lo] += newest[e - start] where that entry exists (the newest frame's offset is 0 on
    every slope), then / frames.
    """
    first, last = max(lo, start), min(lo + partial.size, start + newest.size)
    if last > first:
        target = partial[first - lo:last - lo]
        np.add(target, newest[first - start:last - start], out=target)
    partial /= np.float32(frames)
    return partial


def path_scores(
    columns: list[np.ndarray],
    templates: int,
    *,
    vmin: float,
    vmax: float,
    starts: list[int] | None = None,
    end_range: tuple[int, int] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """
    Best straight-path mean enhanced difference ending at each template.

    ``columns``: the enhanced difference columns of the sequence, oldest first, the
    last one the current frame; column ``t`` holds templates ``starts[t]`` onwards
    (default 0) and may be shorter than ``templates``. A path entry outside a
    column contributes 0 (no evidence either way). ``end_range`` = (lo, hi):
    score only paths ending at templates lo..hi-1 (default all ``templates``).
    Returns the best mean of each end template in the range (lower is better)
    and the slope (templates per frame) achieving it; the slope is chosen on the
    older frames' sum, since the newest frame adds the same entry on every slope
    (first slope on ties). Each column is read contiguously once per slope.
    """
    frames = len(columns)
    starts = [0] * frames if starts is None else starts
    lo, hi = (0, templates) if end_range is None else end_range
    slopes = offset_table(frames, vmin, vmax)
    best = np.full(hi - lo, np.inf, dtype=np.float32)
    best_velocity = np.zeros(hi - lo, dtype=np.float32)
    total = np.empty(hi - lo, dtype=np.float32)
    better = np.empty(hi - lo, dtype=bool)
    for (
        offsets
    ) in slopes:  # the older frames; the newest (offset 0 on every slope) cannot change the best
        total.fill(0.0)
        for column, start, back in zip(columns[:-1], starts[:-1], offsets[:-1]):
            back = int(back)
            first = max(lo - back, start)
            last = min(hi - back, start + column.size)
            if last > first:
                target = total[first + back - lo:last + back - lo]
                np.add(target, column[first - start:last - start], out=target)
        np.less(total, best, out=better)
        np.copyto(best, total, where=better)
        np.copyto(best_velocity, np.float32(offsets[0] / max(frames - 1, 1)), where=better)
    return add_newest(
        best, np.asarray(columns[-1], dtype=np.float32), starts[-1], lo, frames
    ), best_velocity


def sequence_scores(
    enhanced: np.ndarray, *, vmin: float, vmax: float
) -> tuple[np.ndarray, np.ndarray]:
    """
    Return :func:`path_scores` of a (templates, frames) matrix.

    The last column is the current frame, NaN = missing.
    """
    enhanced = np.asarray(enhanced, dtype=np.float32)
    if enhanced.ndim != 2:
        raise ValueError(f'enhanced must be (templates, frames), got shape {enhanced.shape}')
    columns = [np.ascontiguousarray(np.where(np.isfinite(c), c, 0.0)) for c in enhanced.T]
    return path_scores(columns, enhanced.shape[0], vmin=vmin, vmax=vmax)


def distinctiveness(scores: np.ndarray, *, exclusion_radius: int) -> tuple[int, float]:
    """
    Best template and its margin over the best outside ``exclusion_radius`` of it.

    The margin (>= 0, higher is better) is infinite when no template lies outside.
    """
    best = int(np.argmin(scores))
    before, after = (
        scores[: max(best - exclusion_radius, 0)],
        scores[best + exclusion_radius + 1:],
    )
    if before.size + after.size == 0:
        return best, float('inf')
    nearest = min(float(np.min(part)) for part in (before, after) if part.size)
    return best, nearest - float(scores[best])
