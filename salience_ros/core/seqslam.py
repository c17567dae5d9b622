"""Online SeqSLAM: masked image differences, contrast enhancement, causal sequence search.

Units and directions used throughout:

* A *difference* is the masked mean absolute difference between two processed
  frames, in patch standard deviations (a processed grey level is 1/32 of one).
  0 means identical; lower is more similar.
* An *enhanced difference* is a difference after local contrast enhancement
  over neighbouring templates: its deviation from the local mean in local
  standard deviations. Negative means more similar than the neighbourhood.
* The *match score* is the distinctiveness margin: the mean enhanced
  difference along the best sequence outside a window around the best match,
  minus that along the best sequence. It is >= 0; **higher is better** (more
  distinct). A match is accepted when its score reaches a threshold.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace

import cv2
import numpy as np

from . import kernels
from .preprocess import QUANTISATION_SCALE
from .regions import RegionGrid, uniform_mask, validate_mask

#: Templates compared per block by the numpy/OpenCV path, so a block stays in cache.
_CHUNK_TEMPLATES = 1024


@dataclass(frozen=True)
class SeqSLAMOptions:
    """Parameters of the online matcher.

    ``ds``: sequence length in query frames (the current frame and ds - 1 before).
    ``vmin``, ``vmax``: range of route speed ratios searched, in templates per
    query frame (1 = both traverses sampled at the same spacing).
    ``contrast_window``: templates in the local contrast enhancement window
    (centred; 0 disables enhancement).
    ``contrast_std_floor``: lower bound of the local standard deviation, as a
    fraction of the median local standard deviation of the column, so stretches
    of near-identical templates (a stop at a station) cannot dominate.
    ``exclusion_radius``: templates either side of the best match left out when
    finding the best sequence elsewhere for the score.
    ``offsets``: horizontal shifts in pixels at which the query is compared
    (eq. 1: the minimum over them); (0,) for a forward camera, (0, width // 2)
    for a panorama seen in both directions.
    ``novelty_threshold``: with template learning, a frame becomes a new template
    only when its difference to every template exceeds this (patch std units).
    ``search_radius``: when > 0 and the robot is localised (the last match scored
    at least ``track_threshold``), only templates within this many of the
    predicted place are compared and searched; otherwise (and after a weaker
    match: lost) the whole store. 0 always searches everything.
    """

    ds: int = 20
    vmin: float = 0.8
    vmax: float = 1.25
    contrast_window: int = 10
    contrast_std_floor: float = 0.1
    exclusion_radius: int = 10
    offsets: tuple[int, ...] = (0,)
    novelty_threshold: float = 0.0
    search_radius: int = 0
    track_threshold: float = 0.3

    def __post_init__(self) -> None:
        if self.ds < 1:
            raise ValueError(f"ds must be >= 1 frame, got {self.ds}")
        if not (0 < self.vmin <= self.vmax) or not np.isfinite(self.vmax):
            raise ValueError(f"need 0 < vmin <= vmax, got vmin={self.vmin}, vmax={self.vmax}")
        if self.contrast_window < 0:
            raise ValueError(f"contrast_window must be >= 0 templates, got {self.contrast_window}")
        if not (0 <= self.contrast_std_floor < np.inf):
            raise ValueError(f"contrast_std_floor must be finite and >= 0, got {self.contrast_std_floor}")
        if self.exclusion_radius < 0:
            raise ValueError(f"exclusion_radius must be >= 0 templates, got {self.exclusion_radius}")
        if len(self.offsets) == 0:
            raise ValueError("offsets needs at least one horizontal shift (use (0,))")
        if not (0 <= self.novelty_threshold < np.inf):
            raise ValueError(f"novelty_threshold must be finite and >= 0, got {self.novelty_threshold}")
        if self.search_radius < 0:
            raise ValueError(f"search_radius must be >= 0 templates (0 = full search), got {self.search_radius}")
        if not (0 <= self.track_threshold < np.inf):
            raise ValueError(f"track_threshold must be finite and >= 0, got {self.track_threshold}")


@dataclass(frozen=True)
class Match:
    """The best sequence ending at one query frame.

    ``query_index``: 0-based index of the query frame. ``template_index``: the
    template the best sequence ends at. ``score``: distinctiveness margin
    (enhanced-difference units, >= 0, higher is better). ``sequence_difference``:
    mean enhanced difference along the best sequence (lower is better).
    ``velocity``: its slope in templates per frame. ``frames``: query frames in it.
    """

    query_index: int
    template_index: int
    score: float
    sequence_difference: float
    velocity: float
    frames: int


#: Templates over which the contrast floor's median is taken at most (a stride beyond).
_MEDIAN_SAMPLE = 4096


def _median_stride(templates: int) -> int:
    return max(1, -(-int(templates) // _MEDIAN_SAMPLE))


def enhance_contrast(column: np.ndarray, *, window: int, std_floor: float,
                     out: np.ndarray | None = None) -> np.ndarray:
    """Local contrast enhancement of one difference column (over templates).

    Each entry becomes ``(d - mean) / max(std, std_floor * median_std)`` where mean
    and std are taken over the ``window`` templates centred on it (clipped at the
    ends) and ``median_std`` is the median std over all templates (over every k-th
    of a column longer than 4096, k = ceil(length / 4096)). Missing entries (NaN)
    stay NaN and do not count. Returns ``float32``; ``out``, a float32 array of the
    column's shape, is a buffer it may write into and return (reused between calls).
    """
    stride = _median_stride(np.size(column))
    if out is not None and (out.dtype != np.float32 or out.shape != np.shape(column)):
        out = None
    if (kernels.available() and isinstance(column, np.ndarray) and column.dtype == np.float32
            and column.ndim == 1 and window > 0 and std_floor >= 0 and column.size):
        return kernels.enhance(np.ascontiguousarray(column), window=window, std_floor=std_floor,
                               median_stride=stride, out=out)
    column = np.asarray(column, dtype=np.float64)
    if column.ndim != 1:
        raise ValueError(f"column must be 1-D, got shape {column.shape}")
    if window < 0 or std_floor < 0:
        raise ValueError("window and std_floor must be >= 0")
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
    """Template offsets back in time of every distinct straight path over ``frames`` frames.

    Returns one int array per path slope: entry ``t`` (0 = oldest frame) is how
    many templates before the path's end template the path is at frame ``t``.
    Slopes are all integer total displacements from ``round(vmin*(frames-1))``
    to ``round(vmax*(frames-1))``, so the search is exhaustive at one-template
    resolution.
    """
    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    span = frames - 1
    if span == 0:
        return [np.zeros(1, dtype=np.int64)]
    lo = max(int(round(vmin * span)), 0)
    hi = max(int(round(vmax * span)), lo)
    back = np.arange(span, -1, -1, dtype=np.float64)
    return [np.rint(back * total / span).astype(np.int64) for total in range(lo, hi + 1)]


_offset_tables: dict[tuple[int, float, float], np.ndarray] = {}


def _offset_table(frames: int, vmin: float, vmax: float) -> np.ndarray:
    key = (frames, vmin, vmax)
    if key not in _offset_tables:
        _offset_tables[key] = np.ascontiguousarray(np.stack(velocity_offsets(frames, vmin=vmin, vmax=vmax)))
    return _offset_tables[key]


def path_scores(columns: list[np.ndarray], templates: int, *, vmin: float, vmax: float,
                starts: list[int] | None = None, end_range: tuple[int, int] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Best straight-path mean enhanced difference ending at each template.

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
    slopes = _offset_table(frames, vmin, vmax)
    if kernels.available() and all(c.dtype == np.float32 and c.flags.c_contiguous for c in columns):
        return kernels.path_scores(columns, starts, slopes, lo, hi)
    best = np.full(hi - lo, np.inf, dtype=np.float32)
    best_velocity = np.zeros(hi - lo, dtype=np.float32)
    total = np.empty(hi - lo, dtype=np.float32)
    better = np.empty(hi - lo, dtype=bool)
    for offsets in slopes:  # the older frames; the newest (offset 0 on every slope) cannot change the best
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
    return kernels.add_newest(best, np.asarray(columns[-1], dtype=np.float32), starts[-1], lo, frames), best_velocity


def sequence_scores(enhanced: np.ndarray, *, vmin: float, vmax: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`path_scores` of a (templates, frames) matrix, last column the current frame, NaN = missing."""
    enhanced = np.asarray(enhanced, dtype=np.float32)
    if enhanced.ndim != 2:
        raise ValueError(f"enhanced must be (templates, frames), got shape {enhanced.shape}")
    columns = [np.ascontiguousarray(np.where(np.isfinite(c), c, 0.0)) for c in enhanced.T]
    return path_scores(columns, enhanced.shape[0], vmin=vmin, vmax=vmax)


def distinctiveness(scores: np.ndarray, *, exclusion_radius: int) -> tuple[int, float]:
    """Best template and its margin over the best outside ``exclusion_radius`` of it.

    The margin (>= 0, higher is better) is infinite when no template lies outside.
    """
    best = int(np.argmin(scores))
    before, after = scores[:max(best - exclusion_radius, 0)], scores[best + exclusion_radius + 1:]
    if before.size + after.size == 0:
        return best, float("inf")
    nearest = min(float(np.min(part)) for part in (before, after) if part.size)
    return best, nearest - float(scores[best])


@dataclass
class _WindowFrame:
    start: int                # first template compared (0 unless the search was local)
    templates: int            # templates the frame was matched against
    difference: np.ndarray    # (templates,) float32 masked mean absolute difference
    enhanced: np.ndarray      # (templates,) float32


class SeqSLAMMatcher:
    """Template store and online sequence matcher over a region grid.

    Frames are processed ``uint8`` images of the grid's size (see
    :func:`salience_ros.core.preprocess.preprocess`). Templates are stored once,
    one byte a pixel, with each region's pixels contiguous, so a query costs one
    pass over the store (a fused per-region SAD, :mod:`salience_ros.core.kernels`,
    or OpenCV absolute differences and numpy row sums without it) plus
    O(templates x ds) for the sequence search.
    """

    def __init__(self, grid: RegionGrid, *, options: SeqSLAMOptions = SeqSLAMOptions(), mask=None) -> None:
        self.grid = grid
        self.options = options
        for shift in options.offsets:
            if not 0 <= int(shift) < grid.width:
                raise ValueError(f"offset {shift} px is outside 0..{grid.width - 1}")
        labels = grid.labels.ravel()
        counts = grid.pixel_counts
        members = [np.flatnonzero(labels == region) for region in range(grid.size)]
        self._layout = np.concatenate(members).astype(np.intp)   # stored byte -> pixel
        self._pixel_of_byte = np.argsort(self._layout)           # pixel -> stored byte
        self._bounds = np.concatenate(([0], np.cumsum([m.size for m in members]))).astype(np.int32)
        self._sum_dtype = np.uint16 if int(counts.max()) * 255 <= np.iinfo(np.uint16).max else np.int32
        self._pixel_counts = counts.astype(np.float64)
        self._templates = np.empty((0, labels.size), dtype=np.uint8)
        self._count = 0
        self._mask = uniform_mask(grid.size) if mask is None else validate_mask(mask, regions=grid.size)
        self._window: deque[_WindowFrame] = deque(maxlen=options.ds)
        self._queries = 0
        self._predicted: int | None = None  # where the next frame's match should end, when localised
        self._work: np.ndarray | None = None  # per-frame buffers of the C pass (mean, spread, best, velocity)

    # -- templates -------------------------------------------------------
    @property
    def template_count(self) -> int:
        """Number of stored templates."""
        return self._count

    @property
    def mask(self) -> np.ndarray:
        """Current region weights (``float32``, row-major)."""
        return self._mask.copy()

    @property
    def queries(self) -> int:
        """Query frames matched so far."""
        return self._queries

    @property
    def stored_bytes(self) -> int:
        """Bytes the stored templates occupy (one a pixel)."""
        return self._count * self._templates.shape[1]

    def templates(self) -> np.ndarray:
        """Stored templates as (count, height, width) ``uint8`` images (a copy)."""
        flat = self._templates[:self._count][:, self._pixel_of_byte]
        return flat.reshape(self._count, self.grid.height, self.grid.width)

    @property
    def last_difference(self) -> np.ndarray | None:
        """Difference column of the latest matched frame (patch-std units, lower is more similar).

        A copy; NaN for templates a local search did not compare.
        """
        if not self._window:
            return None
        record = self._window[-1]
        if record.start == 0 and record.difference.size == record.templates:
            return record.difference.copy()
        column = np.full(record.templates, np.nan, dtype=np.float32)
        column[record.start:record.start + record.difference.size] = record.difference
        return column

    def _check_frame(self, frame) -> np.ndarray:
        frame = np.asarray(frame)
        if frame.dtype != np.uint8:
            raise ValueError(f"frame must be a processed uint8 image, got dtype {frame.dtype}")
        if frame.shape != (self.grid.height, self.grid.width):
            raise ValueError(
                f"frame shape {frame.shape} does not match the grid's {(self.grid.height, self.grid.width)}")
        return frame

    def _ordered(self, frame: np.ndarray, shift: int = 0) -> np.ndarray:
        """The frame's bytes in stored order, followed by the kernels' query padding (zeros)."""
        if shift:
            frame = np.roll(frame, -shift, axis=1)
        ordered = np.zeros(self._layout.size + kernels.QUERY_PADDING, dtype=np.uint8)
        ordered[:self._layout.size] = frame.ravel()[self._layout]
        return ordered

    def add_template(self, frame) -> int:
        """Store ``frame`` as a new template; return its index."""
        frame = self._check_frame(frame)
        if self._count == self._templates.shape[0]:
            grown = np.empty((max(16, 2 * self._count), self._templates.shape[1]), dtype=np.uint8)
            grown[:self._count] = self._templates[:self._count]
            self._templates = grown
        self._templates[self._count] = self._ordered(frame)[:self._layout.size]
        self._count += 1
        return self._count - 1

    def learn_template(self, frame) -> tuple[int, bool]:
        """Template learning (paper, stage 1): store ``frame`` only if it is novel.

        Returns ``(index, created)``: the new template, or the nearest existing one
        when its unmasked difference is within ``options.novelty_threshold``.
        """
        frame = self._check_frame(frame)
        if self._count and self.options.novelty_threshold > 0:
            column = self._differences(frame, self._count, 0, uniform_mask(self.grid.size), keep_sums=False)[1]
            nearest = int(np.argmin(column))
            if column[nearest] <= self.options.novelty_threshold:
                return nearest, False
        return self.add_template(frame), True

    def load_templates(self, frames: np.ndarray) -> None:
        """Replace the store with ``frames`` ((count, height, width) ``uint8``) and reset the window."""
        frames = np.asarray(frames)
        if frames.ndim != 3 or frames.shape[1:] != (self.grid.height, self.grid.width) or frames.dtype != np.uint8:
            raise ValueError(
                f"templates must be (count, {self.grid.height}, {self.grid.width}) uint8, "
                f"got {frames.shape} {frames.dtype}")
        self._templates = np.ascontiguousarray(frames.reshape(frames.shape[0], -1)[:, self._layout])
        self._count = frames.shape[0]
        self.reset_sequence()

    def reset_sequence(self) -> None:
        """Forget the query frames of the current sequence window (and where the robot was)."""
        self._window.clear()
        self._predicted = None

    @property
    def localised(self) -> bool:
        """True when the next frame will be searched near the predicted place only."""
        return self.options.search_radius > 0 and self._predicted is not None

    # -- differences -----------------------------------------------------
    def _weights(self, mask: np.ndarray) -> np.ndarray:
        """Per-region factors turning grey-level SADs into a masked mean difference (patch-std units)."""
        weights = np.asarray(mask, dtype=np.float64)
        scale = float(weights @ self._pixel_counts) * QUANTISATION_SCALE
        return (weights / scale).astype(np.float32)

    def _region_pass(self, query: np.ndarray, stored: np.ndarray, weights: np.ndarray,
                     sums: np.ndarray | None, difference: np.ndarray | None = None) -> np.ndarray:
        """One pass over ``stored`` rows: region SADs into ``sums`` (if given) and the weighted column."""
        if difference is None or difference.shape != (stored.shape[0],):
            difference = np.empty(stored.shape[0], dtype=np.float32)
        if kernels.available():
            kernels.region_sad(stored, query, self._bounds, weights, sums, difference)
            return difference
        chunk = _CHUNK_TEMPLATES
        tiled = np.tile(query[:self._layout.size], (min(chunk, max(stored.shape[0], 1)), 1))
        for first in range(0, stored.shape[0], chunk):
            last = min(first + chunk, stored.shape[0])
            absolute = cv2.absdiff(stored[first:last], tiled[:last - first])
            block = np.add.reduceat(absolute, self._bounds[:-1], axis=1, dtype=np.int32)
            if sums is not None:
                sums[first:last] = block
            difference[first:last] = block.astype(np.float32) @ weights
        return difference

    def _differences(self, frame: np.ndarray, count: int, start: int, mask: np.ndarray, *,
                     keep_sums: bool = True, out: np.ndarray | None = None
                     ) -> tuple[np.ndarray | None, np.ndarray]:
        """Region sums ((offsets, count - start, regions), grey levels) and the masked
        difference column (minimum over offsets, patch-std units) to templates start..count-1.

        ``out``: a spent difference column to write into when its shape fits (no fresh
        pages to fault in)."""
        stored = self._templates[start:count]
        weights = self._weights(mask)
        shifts = self.options.offsets
        shape = (len(shifts), stored.shape[0], self.grid.size)
        sums = np.empty(shape, dtype=self._sum_dtype) if keep_sums else None
        column = None
        for k, shift in enumerate(shifts):
            difference = self._region_pass(self._ordered(frame, int(shift)), stored, weights,
                                           None if sums is None else sums[k], out if k == 0 else None)
            column = difference if column is None else np.minimum(column, difference, out=column)
        return sums, column

    def difference_column(self, frame, *, templates: int | None = None) -> np.ndarray:
        """Masked mean absolute difference of ``frame`` to the first ``templates`` templates.

        Patch-std units, ``float32`` (templates,), lower is more similar; the
        minimum over ``options.offsets`` (eq. 1-2) under the current mask.
        """
        frame = self._check_frame(frame)
        count = self._count if templates is None else min(int(templates), self._count)
        return self._differences(frame, count, 0, self._mask, keep_sums=False)[1]

    def region_differences(self, frame, *, templates: int | None = None, per_offset: bool = False) -> np.ndarray:
        """Unmasked mean absolute difference of ``frame`` to each template, region by region.

        Patch-std units, ``float32`` (templates, regions), lower is more similar,
        at the first of ``options.offsets`` (0 px by default); with
        ``per_offset`` an (offsets, templates, regions) array for every offset
        instead (no minimum is taken). The current mask is not applied.
        """
        frame = self._check_frame(frame)
        count = self._count if templates is None else min(int(templates), self._count)
        sums = self._differences(frame, count, 0, self._mask)[0]
        scaled = sums.astype(np.float32) / (self._pixel_counts * QUANTISATION_SCALE).astype(np.float32)
        return scaled if per_offset else scaled[0]

    def _enhance(self, column: np.ndarray, reuse: np.ndarray | None = None) -> np.ndarray:
        return enhance_contrast(column, window=self.options.contrast_window,
                                std_floor=self.options.contrast_std_floor, out=reuse)

    # -- matching --------------------------------------------------------
    def set_mask(self, mask) -> None:
        """Validate and apply a new region mask from the next frame on.

        Raises ValueError (and keeps the old mask) when the mask is invalid. Frames
        already in the sequence window keep their enhanced columns (each a local
        z-score, so old and new columns add up coherently) until they leave it, ds - 1
        frames later; the change itself costs nothing, and no region sums are kept.
        """
        self._mask = validate_mask(mask, regions=self.grid.size)

    def match(self, frame, *, exclude_recent: int = 0) -> Match | None:
        """Match one query frame; the decision uses it and the ds - 1 frames before.

        ``exclude_recent``: the most recent templates not to compare against
        (loop closure in map mode). Returns None when no template is available.
        """
        frame = self._check_frame(frame)
        if exclude_recent < 0:
            raise ValueError(f"exclude_recent must be >= 0, got {exclude_recent}")
        count = self._count - exclude_recent
        query_index = self._queries
        self._queries += 1
        if count <= 0:
            self.reset_sequence()
            return None
        lo, hi = 0, count
        if self.localised:
            radius = self.options.search_radius
            lo, hi = max(0, min(self._predicted, count - 1) - radius), min(count, self._predicted + radius + 1)
        spent = self._window[0] if len(self._window) == self._window.maxlen else None  # leaves on append
        if kernels.available() and len(self.options.offsets) == 1:
            frame_record, scores, velocities = self._match_with_kernels(frame, lo, hi, count, spent)
            self._window.append(frame_record)
        else:
            difference = self._differences(frame, hi, lo, self._mask, keep_sums=False,
                                           out=None if spent is None else spent.difference)[1]
            enhanced = self._enhance(difference, reuse=None if spent is None else spent.enhanced)
            self._window.append(_WindowFrame(lo, count, difference, enhanced))
            scores, velocities = path_scores([r.enhanced for r in self._window], count, vmin=self.options.vmin,
                                             vmax=self.options.vmax, starts=[r.start for r in self._window],
                                             end_range=(lo, hi))
        best, margin = distinctiveness(scores, exclusion_radius=self.options.exclusion_radius)
        if self.options.search_radius > 0:
            tracked = margin >= self.options.track_threshold
            self._predicted = lo + best + max(int(round(float(velocities[best]))), 1) if tracked else None
        return Match(query_index=query_index, template_index=lo + best, score=margin,
                     sequence_difference=float(scores[best]), velocity=float(velocities[best]),
                     frames=len(self._window))

    def _match_with_kernels(self, frame: np.ndarray, lo: int, hi: int, count: int, spent: _WindowFrame | None):
        """The difference column, its enhancement and the sequence search in one threaded C pass."""
        size = hi - lo
        reuse = spent is not None and spent.difference.shape == (size,)
        difference = spent.difference if reuse else np.empty(size, dtype=np.float32)
        enhanced = spent.enhanced if reuse else np.empty(size, dtype=np.float32)
        if self._work is None or self._work.shape[1] < size:
            self._work = np.empty((4, max(size, 1024)), dtype=np.float64)
        mean, spread = self._work[0, :size], self._work[1, :size]
        best, velocity = self._work[2].view(np.float32)[:size], self._work[3].view(np.float32)[:size]
        older = list(self._window)[1:] if spent is not None else list(self._window)
        query = self._ordered(frame, int(self.options.offsets[0]))
        kernels.match_frame(self._templates[lo:hi], query, self._bounds, self._weights(self._mask),
                            older=[r.enhanced for r in older], starts=[r.start for r in older],
                            offsets=_offset_table(len(older) + 1, self.options.vmin, self.options.vmax), lo=lo,
                            window=self.options.contrast_window, std_floor=self.options.contrast_std_floor,
                            median_stride=_median_stride(size), difference=difference, enhanced=enhanced,
                            best=best, velocity=velocity, mean=mean, spread=spread)
        return _WindowFrame(lo, count, difference, enhanced), best, velocity

    def with_options(self, **changes) -> "SeqSLAMMatcher":
        """A new matcher with changed options, the same templates and mask, and an empty window."""
        other = SeqSLAMMatcher(self.grid, options=replace(self.options, **changes), mask=self._mask)
        other._templates = self._templates[:self._count].copy()
        other._count = self._count
        return other
