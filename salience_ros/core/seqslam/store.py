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
The template store.

Processed frames kept once, one byte a pixel, each region's pixels contiguous.

Frames are processed ``uint8`` images of the grid's size (see
:func:`salience_ros.core.preprocess.preprocess`). A stored row holds a template's bytes
region by region (region r in bytes ``bounds[r]..bounds[r+1]-1``), so a query costs one
pass over the store in its backend's region SAD. Differences are mean absolute
differences in patch standard deviations (a processed grey level is 1/32 of one): 0 means
identical; lower is more similar.
"""

from __future__ import annotations

import numpy as np

from .backends import Backend, QUERY_PADDING, resolve_backend
from ..preprocess import QUANTISATION_SCALE
from ..regions import RegionGrid, uniform_mask, validate_mask


class TemplateStore:
    """
    Templates over a region grid and their differences to a query frame.

    ``offsets``: horizontal shifts in pixels at which a query is compared (the minimum
    over them is taken for a difference column). ``backend``: a
    :class:`~salience_ros.core.seqslam.backends.Backend`, a
    :func:`~salience_ros.core.seqslam.backends.select_backend` name, or None ("auto").
    """

    def __init__(
        self,
        grid: RegionGrid,
        *,
        offsets: tuple[int, ...] = (0,),
        backend: Backend | str | None = None,
    ) -> None:
        offsets = tuple(int(shift) for shift in offsets)
        if not offsets:
            raise ValueError('offsets needs at least one horizontal shift (use (0,))')
        for shift in offsets:
            if not 0 <= shift < grid.width:
                raise ValueError(f'offset {shift} px is outside 0..{grid.width - 1}')
        self.grid = grid
        self.offsets = offsets
        self.backend = resolve_backend(backend)
        labels = grid.labels.ravel()
        counts = grid.pixel_counts
        members = [np.flatnonzero(labels == region) for region in range(grid.size)]
        self._layout = np.concatenate(members).astype(np.intp)  # stored byte -> pixel
        self._pixel_of_byte = np.argsort(self._layout)  # pixel -> stored byte
        self._bounds = np.concatenate(([0], np.cumsum([m.size for m in members]))).astype(np.int32)
        self._bounds.flags.writeable = False
        self._sum_dtype = (
            np.uint16 if int(counts.max()) * 255 <= np.iinfo(np.uint16).max else np.int32
        )
        self._pixel_counts = counts.astype(np.float64)
        self._uniform_weights = self.weights(uniform_mask(grid.size))
        self._templates = np.empty((0, labels.size), dtype=np.uint8)
        self._count = 0

    # -- contents --------------------------------------------------------
    @property
    def template_count(self) -> int:
        """Return the number of stored templates."""
        return self._count

    @property
    def stored_bytes(self) -> int:
        """Bytes the stored templates occupy (one a pixel)."""
        return self._count * self._templates.shape[1]

    @property
    def bounds(self) -> np.ndarray:
        """
        Return the region byte bounds, (regions + 1,) int32.

        Region r holds bytes bounds[r]..bounds[r+1]-1 of a stored row (read-only).
        """
        return self._bounds

    def templates(self) -> np.ndarray:
        """Return the stored templates as (count, height, width) ``uint8`` images (a copy)."""
        flat = self._templates[: self._count][:, self._pixel_of_byte]
        return flat.reshape(self._count, self.grid.height, self.grid.width)

    def template(self, index: int) -> np.ndarray:
        """Return template ``index`` as a (height, width) ``uint8`` image (a copy)."""
        if not 0 <= index < self._count:
            raise ValueError(f'template {index} outside 0..{self._count - 1}')
        return self._templates[index][self._pixel_of_byte].reshape(
            self.grid.height, self.grid.width
        )

    def stored_rows(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """
        Return templates start..stop-1 as (rows, pixels) ``uint8`` in stored byte order.

        A read-only view.
        """
        stop = self._count if stop is None else min(int(stop), self._count)
        rows = self._templates[start:stop]
        rows.flags.writeable = False
        return rows

    def validate_frame(self, frame) -> np.ndarray:
        """
        Return ``frame`` as an array.

        ValueError unless it is a processed uint8 image of the grid's size.
        """
        frame = np.asarray(frame)
        if frame.dtype != np.uint8:
            raise ValueError(f'frame must be a processed uint8 image, got dtype {frame.dtype}')
        if frame.shape != (self.grid.height, self.grid.width):
            raise ValueError(
                f"frame shape {frame.shape} does not match the grid's "
                f'{(self.grid.height, self.grid.width)}'
            )
        return frame

    def query(self, frame, *, shift: int = 0) -> np.ndarray:
        """
        Return the frame shifted left by ``shift`` px (wrapping), its bytes in stored order.

        Then ``QUERY_PADDING`` zeros (the bytes the kernels may read past the pixels).
        """
        frame = self.validate_frame(frame)
        if shift:
            frame = np.roll(frame, -shift, axis=1)
        ordered = np.zeros(self._layout.size + QUERY_PADDING, dtype=np.uint8)
        ordered[: self._layout.size] = frame.ravel()[self._layout]
        return ordered

    def offset_queries(self, frame) -> list[np.ndarray]:
        """:meth:`query` at each of ``offsets``."""
        return [self.query(frame, shift=shift) for shift in self.offsets]

    def add_template(self, frame) -> int:
        """Store ``frame`` as a new template; return its index."""
        ordered = self.query(frame)[: self._layout.size]
        if self._count == self._templates.shape[0]:
            grown = np.empty((max(16, 2 * self._count), self._templates.shape[1]), dtype=np.uint8)
            grown[: self._count] = self._templates[: self._count]
            self._templates = grown
        self._templates[self._count] = ordered
        self._count += 1
        return self._count - 1

    def load_templates(self, frames: np.ndarray) -> None:
        """Replace the store with ``frames`` ((count, height, width) ``uint8``)."""
        frames = np.asarray(frames)
        if (
            frames.ndim != 3
            or frames.shape[1:] != (self.grid.height, self.grid.width)
            or frames.dtype != np.uint8
        ):
            raise ValueError(
                f'templates must be (count, {self.grid.height}, {self.grid.width}) uint8, '
                f'got {frames.shape} {frames.dtype}'
            )
        self._templates = np.ascontiguousarray(
            frames.reshape(frames.shape[0], -1)[:, self._layout]
        )
        self._count = frames.shape[0]

    def copy(self, *, offsets: tuple[int, ...] | None = None) -> 'TemplateStore':
        """
        Return a store with the same templates (copied), grid and backend, at ``offsets``.

        ``offsets`` defaults to the same.
        """
        other = TemplateStore(
            self.grid, offsets=self.offsets if offsets is None else offsets, backend=self.backend
        )
        other._templates = self._templates[: self._count].copy()
        other._count = self._count
        return other

    # -- differences -----------------------------------------------------
    def weights(self, mask) -> np.ndarray:
        """
        Return the per-region ``float32`` factors of ``mask``.

        They turn grey-level SADs into the masked mean difference (patch-std units) under ``mask``
        (validated: ValueError when invalid).
        """
        weights = np.asarray(validate_mask(mask, regions=self.grid.size), dtype=np.float64)
        scale = float(weights @ self._pixel_counts) * QUANTISATION_SCALE
        return (weights / scale).astype(np.float32)

    def _count_of(self, templates: int | None) -> int:
        return self._count if templates is None else min(int(templates), self._count)

    def difference_column(
        self, frame, *, weights: np.ndarray | None = None, templates: int | None = None
    ) -> np.ndarray:
        """
        Masked mean absolute difference of ``frame`` to the first ``templates`` templates.

        Patch-std units, ``float32`` (templates,), lower is more similar; the minimum
        over ``offsets``. ``weights``: :meth:`weights` of a mask (default uniform).
        """
        frame = self.validate_frame(frame)
        weights = self._uniform_weights if weights is None else weights
        return self.backend.difference_column(
            self.stored_rows(0, self._count_of(templates)),
            self.offset_queries(frame),
            self._bounds,
            weights,
        )

    def region_differences(
        self, frame, *, templates: int | None = None, per_offset: bool = False
    ) -> np.ndarray:
        """
        Unmasked mean absolute difference of ``frame`` to each template, region by region.

        Patch-std units, ``float32`` (templates, regions), lower is more similar, at the
        first of ``offsets`` (0 px by default); with ``per_offset`` an (offsets, templates,
        regions) array for every offset instead (no minimum is taken).
        """
        frame = self.validate_frame(frame)
        stored = self.stored_rows(0, self._count_of(templates))
        sums = np.empty(
            (len(self.offsets), stored.shape[0], self.grid.size), dtype=self._sum_dtype
        )
        self.backend.difference_column(
            stored, self.offset_queries(frame), self._bounds, self._uniform_weights, sums=sums
        )
        scaled = sums.astype(np.float32) / (self._pixel_counts * QUANTISATION_SCALE).astype(
            np.float32
        )
        return scaled if per_offset else scaled[0]
