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
The learner node's ``loop_closure`` supervision, without ROS: positions from the matcher.

Positions are in template units. In localise mode the target's templates are the first
``reference_frames`` frames: template *i* is at (i, 0, 0). In map mode every frame is a template
after it is matched (the learner's :meth:`~.learning.Experience.use_map`): no frame is placed on
arrival. A query frame is at its match's template when seqslam_node's candidate for it
(``place_match/candidates``, the frame's stamp) is a confident loop closure
(:class:`~salience_ros.core.loop_closure.ConfidenceWindow`: accepted, with ``neighbours``
accepted neighbours each side on one line at the matcher's speeds), decided
``neighbours`` candidates later; a frame whose candidate is not confident validates only (no
position: never trained on), and the guard counts a mask's confident loop closures on the window
(:func:`~salience_ros.core.loop_closure.closure_score`) instead of recall against positions; in
map mode only those closing a loop of ``min_loop`` frames or more (the query's own template
index less the match's).
Until the target's mode and threshold are read every frame waits.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from ..core.loop_closure import ConfidenceWindow

__all__ = ['LoopClosureLabels']

#: Decisions kept for frames not yet come (a frame arrives before its candidate as a rule).
DECISION_MEMORY = 5000


class LoopClosureLabels:
    """Template positions on arrival, query positions from confident candidates."""

    def __init__(self, *, reference_frames: int, neighbours: int, min_loop: int = 0) -> None:
        self.reference_frames, self.neighbours = int(reference_frames), int(neighbours)
        self.min_loop = int(min_loop)  # map mode, the guard's count only
        self._window: ConfidenceWindow | None = None  # until the target's threshold is read
        self._frames = 0
        self._decided: OrderedDict[int, np.ndarray | None] = OrderedDict()  # stamp -> position
        self._newest: int | None = None  # the newest candidate's stamp
        self._first: int | None = None  # the first candidate's stamp
        self._early: list[int] = []  # frames before the mode was read
        self.exclude_recent: int | None = None  # map mode: the target's; None: localise
        self.confident = self.not_confident = self.lost = 0

    def configure(
        self,
        *,
        threshold: float,
        speeds: tuple[float, float],
        exclude_recent: int | None = None,
    ) -> None:
        """
        Take the target's ``match_threshold`` and (vmin, vmax): decisions can start.

        ``exclude_recent``: the target's, in map mode (None: localise mode).
        """
        self.exclude_recent = None if exclude_recent is None else int(exclude_recent)
        self._window = ConfidenceWindow(
            threshold=threshold, neighbours=self.neighbours, speeds=speeds
        )
        early, self._early = self._early, []
        for stamp in early:
            self._place(stamp)

    def configure_from(self, options: dict, *, target: str) -> tuple[str, str]:
        """
        Configure from the target's parameters.

        ``match_threshold``, ``mode``, ``vmin``, ``vmax``; in map mode ``exclude_recent`` and
        ``template_learning``. Returns (log level, line). A map that keeps only novel frames
        (template learning): not configured, no frame is learned from.
        """
        threshold, mode = float(options['match_threshold']), options['mode']
        in_map = mode == 'map'
        if in_map and options.get('template_learning'):
            return 'warning', (
                f'{target} is in map mode with template_learning: its template indices are not '
                'frames, no frame is learned from'
            )
        self.configure(
            threshold=threshold,
            speeds=(options['vmin'], options['vmax']),
            exclude_recent=int(options['exclude_recent']) if in_map else None,
        )
        return 'info', (
            f'loop closures: accepted at {threshold:g}, confident with {self.neighbours} accepted '
            'neighbours each side on one line'
            + (
                f'; map mode: every frame a template, the {self.exclude_recent} most recent '
                'never met'
                + (
                    f', the guard counting loop closures of {self.min_loop} frames or more'
                    if self.min_loop > self.exclude_recent
                    else ''
                )
                if in_map
                else ''
            )
        )

    def criterion(self) -> dict:
        """Return the guard's :func:`~salience_ros.core.loop_closure.closure_score` options."""
        if self._window is None:  # the target's threshold not read yet: nothing confident
            return {'threshold': float('inf'), 'neighbours': self.neighbours}
        window = self._window
        return {
            'threshold': window.threshold,
            'neighbours': self.neighbours,
            'speeds': window.speeds,
            'min_loop': 0 if self.exclude_recent is None else self.min_loop,
        }

    def frame(self, stamp: int) -> None:
        """
        Count a frame.

        In localise mode one of the first ``reference_frames`` is a template, placed at once.
        """
        if self._window is None:
            self._early.append(stamp)
        else:
            self._place(stamp)

    def _place(self, stamp: int) -> None:
        if self.exclude_recent is None and self._frames < self.reference_frames:
            self._keep(stamp, np.array([float(self._frames), 0.0, 0.0]))
        self._frames += 1

    def candidate(self, stamp: int, *, template: int, score: float, query: int) -> None:
        """Take seqslam_node's candidate for the frame stamped ``stamp`` (score NaN: partial)."""
        self._newest = stamp if self._newest is None else max(self._newest, stamp)
        self._first = stamp if self._first is None else self._first
        if self._window is None:
            self._keep(stamp, None)
            self.not_confident += 1
            return
        for key, matched in self._window.add(stamp, template, score, query=query):
            position = None if matched is None else np.array([float(matched), 0.0, 0.0])
            self.confident += position is not None
            self.not_confident += position is None
            self._keep(key, position)

    def decision(self, stamp: int) -> np.ndarray | None:
        """
        Return a ready frame's position (None: not confident, or its candidate was lost).

        A frame before the first candidate is not lost: the map was too short to match it.
        """
        if stamp in self._decided:
            return self._decided.pop(stamp)
        self.lost += self._first is not None and stamp > self._first
        return None

    def ready(self, stamp: int) -> bool:
        """
        Return whether the frame stamped ``stamp`` is decided, or will never be.

        Candidates come in frame order: a later frame's came, this one's did not (lost). Not before
        the target's mode is read.
        """
        if self._window is None:
            return False
        if stamp in self._decided:
            return True
        waiting = any(key == stamp for key in self._window.keys())
        return self._newest is not None and stamp < self._newest and not waiting

    def _keep(self, stamp: int, position: np.ndarray | None) -> None:
        self._decided[stamp] = position
        while len(self._decided) > DECISION_MEMORY:
            self._decided.popitem(last=False)
