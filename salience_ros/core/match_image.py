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
The match image: a query frame and its matched template side by side, the region mask overlaid.

Layout of :func:`match_image` (``rgb8``, rows x columns x 3)::

    +----------------+---+----------------+
    |  query frame   |gap|   template     |   height  = scale * frame height
    +----------------+---+----------------+   width   = 2 * scale * frame width + GAP_PX

* each panel is the processed frame (what SeqSLAM compares) enlarged ``scale`` times by pixel
  repetition, ``scale = max(1, MIN_PANEL_WIDTH // frame width)`` (4 for a 64 x 32 frame);
* the gap is ``GAP_PX`` white columns;
* the mask: every region of both panels is tinted, ``(1 - TINT) * grey + TINT * colour`` with
  colour red (255, 0, 0) at weight 0 shading to green (0, 255, 0) at the mask's largest weight
  (linear in weight / largest weight), and the region borders are 1 px yellow lines.
"""

from __future__ import annotations

import numpy as np

from .regions import RegionGrid, validate_mask

MIN_PANEL_WIDTH = 256
GAP_PX = 4
TINT = 0.35
BORDER = (255, 255, 0)


def panel_scale(width: int) -> int:
    """Return how many times a frame ``width`` px wide is enlarged in the match image."""
    if width < 1:
        raise ValueError(f'frame width must be >= 1 px, got {width}')
    return max(1, MIN_PANEL_WIDTH // width)


def _enlarged(array: np.ndarray, scale: int) -> np.ndarray:
    return np.repeat(np.repeat(array, scale, axis=0), scale, axis=1)


def _panel(frame: np.ndarray, tint: np.ndarray, border: np.ndarray, scale: int) -> np.ndarray:
    grey = np.repeat(frame.astype(np.float32)[:, :, None], 3, axis=2)
    big = _enlarged((1.0 - TINT) * grey + TINT * tint, scale)
    big[border] = BORDER
    return big


def match_image(query, template, *, grid: RegionGrid, mask) -> np.ndarray:
    """
    Draw ``query`` and ``template`` (processed uint8 frames of ``grid``'s size) with ``mask``.

    Returns the ``rgb8`` image of the module's layout; ValueError for frames of another size or
    dtype, or an invalid mask.
    """
    frames = []
    for name, frame in (('query', query), ('template', template)):
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.shape != (grid.height, grid.width):
            raise ValueError(
                f'{name} must be a ({grid.height}, {grid.width}) uint8 frame, got '
                f'{frame.shape} {frame.dtype}'
            )
        frames.append(frame)
    weights = validate_mask(mask, regions=grid.size).astype(np.float32)
    share = weights / float(weights.max())
    colours = np.stack([255.0 * (1.0 - share), 255.0 * share, np.zeros_like(share)], axis=1)
    scale = panel_scale(grid.width)
    tint = colours[grid.labels]
    labels = _enlarged(grid.labels, scale)
    border = np.zeros(labels.shape, dtype=bool)  # the first pixel of each region after a boundary
    border[:, 1:] |= labels[:, 1:] != labels[:, :-1]
    border[1:, :] |= labels[1:, :] != labels[:-1, :]
    panels = [_panel(frame, tint, border, scale) for frame in frames]
    gap = np.full((panels[0].shape[0], GAP_PX, 3), 255.0, dtype=np.float32)
    return np.clip(np.concatenate([panels[0], gap, panels[1]], axis=1) + 0.5, 0, 255).astype(
        np.uint8
    )
