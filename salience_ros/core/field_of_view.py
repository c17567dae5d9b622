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
Camera windows made of whole regions, for a limited field of view (paper section 5.1).

A :class:`Window` is a rectangle of the region grid (one region, 1 x 2, 2 x 2, a row, ...).
Matching "with only that window" is matching under the binary mask that keeps its regions;
:func:`score_windows` does it on cached per-region differences, and :func:`window_roi` turns a
window into a camera_node ``roi`` (x, y, width, height in input pixels) for a camera that sees
just that part of the view.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .guard import validation_summary
from .regions import RegionGrid

__all__ = ['Window', 'region_windows', 'window_roi', 'window_salience', 'score_windows']


@dataclass(frozen=True)
class Window:
    """Grid rows ``row`` .. ``row + rows - 1`` and columns ``col`` .. ``col + cols - 1``."""

    row: int
    col: int
    rows: int
    cols: int

    @property
    def shape(self) -> str:
        """Return the window's size in regions, rows x columns ("1x2")."""
        return f'{self.rows}x{self.cols}'

    def regions(self, grid: RegionGrid) -> list[int]:
        """Return the region indices inside, row-major (region = row * grid.cols + col)."""
        return [
            r * grid.cols + c
            for r in range(self.row, self.row + self.rows)
            for c in range(self.col, self.col + self.cols)
        ]

    def mask(self, grid: RegionGrid) -> np.ndarray:
        """Return the binary region weights: float32, 1 inside the window, 0 outside."""
        mask = np.zeros(grid.size, dtype=np.float32)
        mask[self.regions(grid)] = 1.0
        return mask

    def pixels(self, grid: RegionGrid) -> tuple[int, int, int, int]:
        """Return (x, y, width, height) in the processed frame's pixels."""
        row_edges, col_edges = _edges(grid)
        x0, x1 = col_edges[self.col], col_edges[self.col + self.cols]
        y0, y1 = row_edges[self.row], row_edges[self.row + self.rows]
        return int(x0), int(y0), int(x1 - x0), int(y1 - y0)


def _edges(grid: RegionGrid) -> tuple[np.ndarray, np.ndarray]:
    # The region boundaries RegionGrid.labels uses.
    rows = np.rint(np.linspace(0, grid.height, grid.rows + 1)).astype(int)
    cols = np.rint(np.linspace(0, grid.width, grid.cols + 1)).astype(int)
    return rows, cols


def region_windows(grid: RegionGrid, *, max_regions: int | None = None) -> list[Window]:
    """
    Return every rectangle of whole regions, at most ``max_regions`` regions each.

    Ordered by size, then row, then column. ``max_regions`` None: up to the whole grid.
    """
    if not isinstance(grid, RegionGrid):
        raise ValueError(f'grid must be a RegionGrid, got {type(grid).__name__}')
    if max_regions is not None and (int(max_regions) != max_regions or max_regions < 1):
        raise ValueError(f'max_regions must be an integer >= 1, got {max_regions}')
    limit = grid.size if max_regions is None else int(max_regions)
    windows = [
        Window(row, col, rows, cols)
        for rows in range(1, grid.rows + 1)
        for cols in range(1, grid.cols + 1)
        if rows * cols <= limit
        for row in range(grid.rows - rows + 1)
        for col in range(grid.cols - cols + 1)
    ]
    return sorted(windows, key=lambda w: (w.rows * w.cols, w.row, w.col, w.rows))


def window_roi(
    window: Window,
    grid: RegionGrid,
    *,
    input_size: tuple[int, int],
    roi: tuple[int, int, int, int] | None = None,
) -> tuple[int, int, int, int]:
    """
    Return the camera_node ``roi`` that sees just ``window``: (x, y, width, height), input pixels.

    ``input_size``: (width, height) of the camera's images; ``roi``: the crop camera_node applies
    now (None: the whole image), which the processed frame (``grid``'s size) is resized from.
    The rectangle is widened to whole pixels, so it covers the window.
    """
    width, height = (int(v) for v in input_size)
    if width < 1 or height < 1:
        raise ValueError(f'input_size must be (width, height) >= 1, got {input_size!r}')
    ox, oy, cw, ch = (0, 0, width, height) if roi is None else (int(v) for v in roi)
    if ox < 0 or oy < 0 or cw < 1 or ch < 1 or ox + cw > width or oy + ch > height:
        raise ValueError(f'roi {roi!r} is not inside the {width}x{height} image')
    x, y, w, h = window.pixels(grid)
    sx, sy = cw / grid.width, ch / grid.height
    x0, y0 = ox + int(np.floor(x * sx)), oy + int(np.floor(y * sy))
    x1, y1 = ox + int(np.ceil((x + w) * sx)), oy + int(np.ceil((y + h) * sy))
    return x0, y0, min(x1, ox + cw) - x0, min(y1, oy + ch) - y0


def window_salience(window: Window, weights, grid: RegionGrid) -> float:
    """Return the pixel-weighted mean learned weight inside ``window`` (0..1, higher = salient)."""
    weights = np.asarray(weights, dtype=np.float64)
    if weights.shape != (grid.size,):
        raise ValueError(f'weights must have {grid.size} entries, got shape {weights.shape}')
    regions = window.regions(grid)
    counts = grid.pixel_counts[regions].astype(np.float64)
    return float(weights[regions] @ counts / counts.sum())


def score_windows(windows, validation, *, grid: RegionGrid, options, backend=None) -> list:
    """
    Return each window's :class:`~salience_ros.core.evaluation.Summary` on ``validation``.

    Matching with only the window's regions (its binary mask); ``validation`` as
    :func:`~salience_ros.core.guard.validation_summary` takes it. Recall at 100% precision, AUC
    and recall@1, 0..1, higher is better.
    """
    return [
        validation_summary(validation, w.mask(grid), grid=grid, options=options, backend=backend)
        for w in windows
    ]
