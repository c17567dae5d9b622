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
Online SeqSLAM: the matcher over a template store and a backend, its options and its matches.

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
* A *partial* match is one whose winning path has fewer than ``ds`` query frames
  of evidence (a difference column with an entry at the path's template): the
  first ds - 1 frames after start-up or a reset, a path that runs off the start
  of the store, or, after a fall-back from the local to the full search, a winner
  far from where the older frames were compared. Its score is NaN ("no score
  yet"): the margin is not defined on fewer than ds frames, and NaN passes no
  threshold (``NaN >= t`` is false), so a partial match is never accepted nor
  keeps the robot localised. Its template index is still the best guess.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from .backends import Backend, resolve_backend
from .scoring import distinctiveness, offset_table
from .store import TemplateStore
from ..regions import RegionGrid, uniform_mask, validate_mask


@dataclass(frozen=True)
class SeqSLAMOptions:
    """
    Parameters of the online matcher.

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
    ``search_radius``: when > 0 and the robot is localised (the last match, from a
    full sequence, scored at least ``track_threshold``), only templates within this
    many of the predicted place are compared and searched; otherwise (and after a
    weaker or a partial match: lost) the whole store. 0 always searches everything.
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
            raise ValueError(f'ds must be >= 1 frame, got {self.ds}')
        if not (0 < self.vmin <= self.vmax) or not np.isfinite(self.vmax):
            raise ValueError(f'need 0 < vmin <= vmax, got vmin={self.vmin}, vmax={self.vmax}')
        if self.contrast_window < 0:
            raise ValueError(f'contrast_window must be >= 0 templates, got {self.contrast_window}')
        if not (0 <= self.contrast_std_floor < np.inf):
            raise ValueError(
                f'contrast_std_floor must be finite and >= 0, got {self.contrast_std_floor}'
            )
        if self.exclusion_radius < 0:
            raise ValueError(
                f'exclusion_radius must be >= 0 templates, got {self.exclusion_radius}'
            )
        if len(self.offsets) == 0:
            raise ValueError('offsets needs at least one horizontal shift (use (0,))')
        if not (0 <= self.novelty_threshold < np.inf):
            raise ValueError(
                f'novelty_threshold must be finite and >= 0, got {self.novelty_threshold}'
            )
        if self.search_radius < 0:
            raise ValueError(
                f'search_radius must be >= 0 templates (0 = full search), got {self.search_radius}'
            )
        if not (0 <= self.track_threshold < np.inf):
            raise ValueError(
                f'track_threshold must be finite and >= 0, got {self.track_threshold}'
            )


@dataclass(frozen=True)
class Match:
    """
    The best sequence ending at one query frame.

    ``query_index``: 0-based index of the query frame. ``template_index``: the
    template the best sequence ends at (the best guess, partial or not).
    ``score``: distinctiveness margin (enhanced-difference units, >= 0, higher is
    better; inf when no template lies outside the exclusion window), or **NaN when
    the match is partial**: no score yet, below every threshold.
    ``sequence_difference``: mean enhanced difference along the best sequence
    (lower is better). ``velocity``: its slope in templates per frame.
    ``frames``: the query frames of evidence, those of the sequence window whose
    difference column has an entry at the path's template (the newest always has;
    an older one may not: compared before the store reached it, or, after a local
    search, outside the templates it was compared with). ``ds``: the frames a full
    sequence has (``options.ds``); :attr:`partial` when ``frames < ds``.
    """

    query_index: int
    template_index: int
    score: float
    sequence_difference: float
    velocity: float
    frames: int
    ds: int

    @property
    def partial(self) -> bool:
        """
        Return True when fewer than ``ds`` frames back the match.

        Its score is NaN, it is never accepted.
        """
        return self.frames < self.ds


@dataclass
class _WindowFrame:
    start: int  # first template compared (0 unless the search was local)
    templates: int  # templates the frame was matched against
    difference: np.ndarray  # (templates,) float32 masked mean absolute difference
    enhanced: np.ndarray  # (templates,) float32


class SeqSLAMMatcher:
    """
    Online sequence matcher over a :class:`~salience_ros.core.seqslam.store.TemplateStore`.

    Frames are processed ``uint8`` images of the grid's size (see
    :func:`salience_ros.core.preprocess.preprocess`). A query costs one pass over the
    store plus O(templates x ds) for the sequence search, on ``backend`` (a
    :class:`~salience_ros.core.seqslam.backends.Backend`, a
    :func:`~salience_ros.core.seqslam.backends.select_backend` name, or None: "auto",
    chosen once here). ``store``: templates to start from (taken over, not copied), at
    ``options.offsets`` on this grid; its backend is the matcher's.
    """

    def __init__(
        self,
        grid: RegionGrid,
        *,
        options: SeqSLAMOptions = SeqSLAMOptions(),
        mask=None,
        backend: Backend | str | None = None,
        store: TemplateStore | None = None,
    ) -> None:
        if store is None:
            store = TemplateStore(grid, offsets=options.offsets, backend=resolve_backend(backend))
        elif store.grid != grid or store.offsets != tuple(int(s) for s in options.offsets):
            raise ValueError(
                f"the store's grid and offsets {store.offsets} must be the matcher's "
                f'{options.offsets}'
            )
        elif backend is not None and resolve_backend(backend) is not store.backend:
            raise ValueError("backend must be the store's (or None)")
        self.grid = grid
        self.options = options
        self.backend = store.backend
        self._store = store
        self._mask = (
            uniform_mask(grid.size) if mask is None else validate_mask(mask, regions=grid.size)
        )
        self._weights: np.ndarray | None = (
            None  # the store's factors for the mask, made on first use
        )
        self._window: deque[_WindowFrame] = deque(maxlen=options.ds)
        self._queries = 0
        self._predicted: int | None = (
            None  # where the next frame's match should end, when localised
        )

    # -- templates -------------------------------------------------------
    @property
    def template_count(self) -> int:
        """Return the number of stored templates."""
        return self._store.template_count

    @property
    def mask(self) -> np.ndarray:
        """Return the current region weights (``float32``, row-major)."""
        return self._mask.copy()

    @property
    def queries(self) -> int:
        """Query frames matched so far."""
        return self._queries

    @property
    def stored_bytes(self) -> int:
        """Bytes the stored templates occupy (one a pixel)."""
        return self._store.stored_bytes

    def templates(self) -> np.ndarray:
        """Return the stored templates as (count, height, width) ``uint8`` images (a copy)."""
        return self._store.templates()

    def template(self, index: int) -> np.ndarray:
        """Return template ``index`` as a (height, width) ``uint8`` image (a copy)."""
        return self._store.template(index)

    @property
    def last_difference(self) -> np.ndarray | None:
        """
        Difference column of the latest matched frame (patch-std units, lower is more similar).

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

    def add_template(self, frame) -> int:
        """Store ``frame`` as a new template; return its index."""
        return self._store.add_template(frame)

    def learn_template(self, frame) -> tuple[int, bool]:
        """
        Template learning (paper, stage 1): store ``frame`` only if it is novel.

        Returns ``(index, created)``: the new template, or the nearest existing one
        when its unmasked difference is within ``options.novelty_threshold``.
        """
        frame = self._store.validate_frame(frame)
        if self._store.template_count and self.options.novelty_threshold > 0:
            column = self._store.difference_column(frame)
            nearest = int(np.argmin(column))
            if column[nearest] <= self.options.novelty_threshold:
                return nearest, False
        return self._store.add_template(frame), True

    def load_templates(self, frames: np.ndarray) -> None:
        """
        Replace the store with ``frames`` and reset the window.

        ``frames``: (count, height, width) ``uint8``.
        """
        self._store.load_templates(frames)
        self.reset_sequence()

    def reset_sequence(self) -> None:
        """Forget the query frames of the current sequence window (and where the robot was)."""
        self._window.clear()
        self._predicted = None

    @property
    def localised(self) -> bool:
        """Return True when the next frame will be searched near the predicted place only."""
        return self.options.search_radius > 0 and self._predicted is not None

    # -- differences -----------------------------------------------------
    def difference_column(self, frame, *, templates: int | None = None) -> np.ndarray:
        """
        Masked mean absolute difference of ``frame`` to the first ``templates`` templates.

        Patch-std units, ``float32`` (templates,), lower is more similar; the
        minimum over ``options.offsets`` (eq. 1-2) under the current mask.
        """
        return self._store.difference_column(
            frame, weights=self._mask_weights(), templates=templates
        )

    def region_differences(
        self, frame, *, templates: int | None = None, per_offset: bool = False
    ) -> np.ndarray:
        """
        Unmasked mean absolute difference of ``frame`` to each template, region by region.

        Patch-std units, ``float32`` (templates, regions), lower is more similar,
        at the first of ``options.offsets`` (0 px by default); with
        ``per_offset`` an (offsets, templates, regions) array for every offset
        instead (no minimum is taken). The current mask is not applied.
        """
        return self._store.region_differences(frame, templates=templates, per_offset=per_offset)

    def _mask_weights(self) -> np.ndarray:
        if self._weights is None:
            self._weights = self._store.weights(self._mask)
        return self._weights

    # -- matching --------------------------------------------------------
    def set_mask(self, mask) -> None:
        """
        Validate and apply a new region mask from the next frame on.

        Raises ValueError (and keeps the old mask) when the mask is invalid. Frames
        already in the sequence window keep their enhanced columns (each a local
        z-score, so old and new columns add up coherently) until they leave it, ds - 1
        frames later; the change itself costs nothing, and no region sums are kept.
        """
        self._mask, self._weights = validate_mask(mask, regions=self.grid.size), None

    def match(self, frame, *, exclude_recent: int = 0) -> Match | None:
        """
        Match one query frame; the decision uses it and the ds - 1 frames before.

        ``exclude_recent``: the most recent templates not to compare against
        (loop closure in map mode). Returns None when no template is available; a
        :attr:`Match.partial` match (fewer than ds frames of evidence) has score NaN.
        """
        frame = self._store.validate_frame(frame)
        if exclude_recent < 0:
            raise ValueError(f'exclude_recent must be >= 0, got {exclude_recent}')
        count = self._store.template_count - exclude_recent
        query_index = self._queries
        self._queries += 1
        if count <= 0:
            self.reset_sequence()
            return None
        lo, hi = 0, count
        if self.localised:
            radius = self.options.search_radius
            lo, hi = (
                max(0, min(self._predicted, count - 1) - radius),
                min(count, self._predicted + radius + 1),
            )
        spent = (
            self._window[0] if len(self._window) == self._window.maxlen else None
        )  # leaves on append
        size = hi - lo
        reuse = spent is not None and spent.difference.shape == (
            size,
        )  # no fresh pages to fault in
        difference = spent.difference if reuse else np.empty(size, dtype=np.float32)
        enhanced = spent.enhanced if reuse else np.empty(size, dtype=np.float32)
        older = list(self._window)[1:] if spent is not None else list(self._window)
        options, store = self.options, self._store
        enhanced, scores, velocities = self.backend.match_frame(
            store.stored_rows(lo, hi),
            store.offset_queries(frame),
            store.bounds,
            self._mask_weights(),
            older=[r.enhanced for r in older],
            starts=[r.start for r in older],
            lo=lo,
            vmin=options.vmin,
            vmax=options.vmax,
            window=options.contrast_window,
            std_floor=options.contrast_std_floor,
            difference=difference,
            enhanced=enhanced,
        )
        self._window.append(_WindowFrame(lo, count, difference, enhanced))
        best, margin = distinctiveness(scores, exclusion_radius=options.exclusion_radius)
        velocity = float(velocities[best])
        frames = self._evidence(lo + best, velocity)
        score = margin if frames >= options.ds else float('nan')  # partial: no score yet
        if options.search_radius > 0:
            tracked = score >= options.track_threshold  # NaN: a partial match never localises
            self._predicted = lo + best + max(int(round(velocity)), 1) if tracked else None
        return Match(
            query_index=query_index,
            template_index=lo + best,
            score=score,
            sequence_difference=float(scores[best]),
            velocity=velocity,
            frames=frames,
            ds=options.ds,
        )

    def _evidence(self, end: int, velocity: float) -> int:
        """
        Return the frames of the window on a straight path ending at template ``end``: O(ds).

        Those whose column has an entry on the straight path of slope ``velocity`` (templates per
        frame, as the search reports it) ending at template ``end``.
        """
        window = self._window
        span = len(window) - 1
        slopes = offset_table(len(window), self.options.vmin, self.options.vmax)
        row = (
            int(round(velocity * span)) - int(slopes[0, 0]) if span else 0
        )  # row k: slopes[0, 0] + k templates
        row = min(
            max(row, 0), slopes.shape[0] - 1
        )  # always one of them (the search reports its slopes)
        return sum(
            1
            for record, back in zip(window, slopes[row])
            if record.start <= end - int(back) < record.start + record.difference.size
        )

    def with_options(self, **changes) -> 'SeqSLAMMatcher':
        """
        Return a new matcher with changed options and an empty window.

        The same templates (copied), mask and backend.
        """
        options = replace(self.options, **changes)
        return SeqSLAMMatcher(
            self.grid,
            options=options,
            mask=self._mask,
            store=self._store.copy(offsets=options.offsets),
        )
