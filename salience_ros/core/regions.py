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
Region grids and salience masks.

A region grid splits a processed frame into ``rows`` x ``cols`` rectangles
(paper: 3 x 6). A mask is one non-negative weight per region, row-major; it is
expanded to a per-pixel weight map that multiplies SeqSLAM's image differences.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

#: The six weighting masks of the paper's Table 1, in its order.
PAPER_MASKS = ('uniform', 'ucs', 'inverse_ucs', 'binary_inverse_ucs', 'top_region', 'worst_region')


@dataclass(frozen=True)
class RegionGrid:
    """
    A ``rows`` x ``cols`` grid over a ``height`` x ``width`` pixel frame.

    Boundaries are rounded evenly spaced pixel positions, so regions differ by at
    most one pixel in size when the grid does not divide the frame.
    """

    height: int
    width: int
    rows: int = 3
    cols: int = 6

    def __post_init__(self) -> None:
        if self.rows < 1 or self.cols < 1:
            raise ValueError(
                f'grid must have at least one row and column, got {self.rows}x{self.cols}'
            )
        if self.rows > self.height or self.cols > self.width:
            raise ValueError(
                f'a {self.rows}x{self.cols} grid does not fit a {self.width}x{self.height} frame'
            )

    @property
    def size(self) -> int:
        """Return the number of regions."""
        return self.rows * self.cols

    @cached_property
    def labels(self) -> np.ndarray:
        """Region index (row-major) of every pixel, an ``int32`` (height, width) array."""
        row_edges = np.rint(np.linspace(0, self.height, self.rows + 1)).astype(int)
        col_edges = np.rint(np.linspace(0, self.width, self.cols + 1)).astype(int)
        row_of = np.searchsorted(row_edges, np.arange(self.height), side='right') - 1
        col_of = np.searchsorted(col_edges, np.arange(self.width), side='right') - 1
        return (row_of[:, None] * self.cols + col_of[None, :]).astype(np.int32)

    @cached_property
    def pixel_counts(self) -> np.ndarray:
        """Pixels in each region, ``int64`` (size,)."""
        return np.bincount(self.labels.ravel(), minlength=self.size)

    def region_slices(self, index: int) -> tuple[slice, slice]:
        """Row and column slices of region ``index``."""
        ys, xs = np.nonzero(self.labels == index)
        return slice(ys.min(), ys.max() + 1), slice(xs.min(), xs.max() + 1)

    def expand(self, mask: np.ndarray) -> np.ndarray:
        """Per-pixel ``float32`` weight map (height, width) of a validated region mask."""
        return validate_mask(mask, regions=self.size)[self.labels]


def validate_mask(mask, *, regions: int) -> np.ndarray:
    """
    Return ``mask`` as a ``float32`` vector of ``regions`` weights, or raise ValueError.

    A valid mask has exactly ``regions`` entries (any shape with that many
    elements, read row-major), all finite and >= 0, and at least one > 0.
    """
    try:
        weights = np.asarray(mask, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f'mask must be numbers, got {mask!r}') from error
    if weights.size != regions:
        raise ValueError(f'mask has {weights.size} weights, expected {regions} (one per region)')
    weights = weights.ravel()
    if not np.all(np.isfinite(weights)):
        raise ValueError('mask contains NaN or infinite weights')
    if np.any(weights < 0):
        raise ValueError(f'mask weights must be >= 0, got minimum {weights.min():g}')
    if not np.any(weights > 0):
        raise ValueError('mask is all zero: no region would be compared')
    return weights.astype(np.float32)


def uniform_mask(regions: int) -> np.ndarray:
    """Every region weighted 1."""
    return np.ones(regions, dtype=np.float32)


def paper_mask(name: str, learned) -> np.ndarray:
    """
    One of the paper's six masks (Table 1) derived from learned region weights.

    ``uniform``: all ones. ``ucs``: the learned weights scaled to a maximum of 1.
    ``inverse_ucs``: ``max - w`` (the top region gets 0). ``binary_inverse_ucs``:
    1 wherever the inverse is positive. ``top_region`` / ``worst_region``: 1 on
    the single highest / lowest weighted region (first on ties), 0 elsewhere.
    """
    learned = np.asarray(learned, dtype=np.float64).ravel()
    weights = validate_mask(learned, regions=learned.size).astype(np.float64)
    weights = weights / weights.max()
    if name == 'uniform':
        return uniform_mask(weights.size)
    if name == 'ucs':
        return weights.astype(np.float32)
    if name in ('inverse_ucs', 'binary_inverse_ucs'):
        inverse = weights.max() - weights
        if not np.any(inverse > 0):
            raise ValueError('learned mask is uniform: its inverse is all zero')
        return (inverse if name == 'inverse_ucs' else (inverse > 0)).astype(np.float32)
    if name in ('top_region', 'worst_region'):
        single = np.zeros(weights.size, dtype=np.float32)
        single[int(np.argmax(weights) if name == 'top_region' else np.argmin(weights))] = 1.0
        return single
    raise ValueError(f'unknown mask name {name!r}; expected one of {", ".join(PAPER_MASKS)}')
