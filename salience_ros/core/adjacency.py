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
Region salience from the order of the frames alone: no ground truth, no loop closure.

Frames a step or two apart show the same place; frames further back than the map-mode matcher's
``exclude_recent`` are what it matches against. A region is salient when it keeps a frame close
to the frames just before it (the correct set, by the frames' order) and far from the most
alike of the frames the matcher meets (a low quantile of them, not the least: a true revisit
among them is a handful of templates). Per frame and region the gap is that quantile's
difference less the mean difference to the adjacent frames (patch-std units, higher = the region
tells the place apart better); :meth:`AdjacencySalience.weights` is the d' of the gaps over the
frames (:func:`~salience_ros.core.guard.discriminability_mask`), 0..1.
"""

from __future__ import annotations

import numpy as np

from .guard import discriminability_mask
from .regions import uniform_mask

__all__ = ['ADJACENT_FRAMES', 'AdjacencySalience', 'FAR_QUANTILE']

#: frames back that show the frame's own place (the correct set)
ADJACENT_FRAMES = 2
#: the quantile of the far frames' differences a region must stand off (0 = the most alike one)
FAR_QUANTILE = 0.05


class AdjacencySalience:
    """Per-region gaps of the frames added so far, and the salience weights they give."""

    def __init__(self, regions: int, *, quantile: float = FAR_QUANTILE) -> None:
        if int(regions) != regions or regions < 1:
            raise ValueError(f'regions must be an integer >= 1, got {regions}')
        if not 0.0 <= quantile < 1.0:
            raise ValueError(f'quantile must be in [0, 1), got {quantile}')
        self.regions = int(regions)
        self.quantile = float(quantile)
        self._gaps: list[np.ndarray] = []

    @property
    def frames(self) -> int:
        """Return how many frames gave a gap."""
        return len(self._gaps)

    def add(self, adjacent_differences, far_differences) -> np.ndarray:
        """
        Add one frame's gap and return it (regions,).

        ``adjacent_differences``: (k >= 1, regions), the frame's region differences to the k frames
        just before it; ``far_differences``: (m >= 1, regions), to the frames the matcher meets.
        """
        near = self._checked(adjacent_differences, 'adjacent_differences')
        far = self._checked(far_differences, 'far_differences')
        gap = np.quantile(far, self.quantile, axis=0) - near.mean(axis=0)
        self._gaps.append(gap)
        return gap

    def add_frame(self, differences, *, exclude_recent: int) -> np.ndarray | None:
        """
        Add the gap of a map-mode query frame, from its differences to every earlier frame.

        ``differences``: (frames before it, regions), oldest first; the matcher meets all but the
        ``exclude_recent`` newest. Returns the gap, or None while the frame meets no frame beyond
        the :data:`ADJACENT_FRAMES` before it (nothing added).
        """
        index = len(differences)
        far = min(index - int(exclude_recent), index - ADJACENT_FRAMES)
        if far <= 0:
            return None
        return self.add(differences[index - ADJACENT_FRAMES:], differences[:far])

    def weights(self) -> np.ndarray:
        """Return the salience weights, float32 0..1 a region; uniform before two frames."""
        if len(self._gaps) < 2:
            return uniform_mask(self.regions)
        return discriminability_mask(np.array(self._gaps))

    def _checked(self, differences, name: str) -> np.ndarray:
        D = np.asarray(differences, dtype=np.float64)
        if D.ndim != 2 or D.shape[0] < 1 or D.shape[1] != self.regions:
            raise ValueError(f'{name} must be (frames >= 1, {self.regions}), got {D.shape}')
        if not np.all(np.isfinite(D)):
            raise ValueError(f'{name} must be finite')
        return D
