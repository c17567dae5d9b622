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
The learner node's experience and guard, without ROS.

What ``learner_node`` keeps and does between messages.

:class:`Experience` holds the templates (the first ``reference_frames`` frames with their
positions), the validation window (the most recent ``validation_frames`` frames, never trained
on, with their per-region differences to the templates computed once, on entry: the templates
are fixed) and the replay store (:class:`ReplayStore`: frames that left the window), and trains
the :class:`~salience_ros.core.salience.SalienceLearner` on frames drawn at random from the
replay store, at a rate of iterations per second of wall-clock time. :class:`GuardJob` is one
guard evaluation (:mod:`.guard_steps`) on the window. In map mode (:meth:`Experience.use_map`)
every frame becomes a template too, and a query meets only the templates its matcher did.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import time

import numpy as np

from .guard_steps import GuardJob, GuardResult
from ..core.adjacency import AdjacencySalience
from ..core.regions import RegionGrid
from ..core.salience import SalienceLearner
from ..core.seqslam import TemplateStore
from ..io.files import write_atomically
from ..io.parameters import default_parameters

__all__ = [
    'Experience',
    'GuardJob',
    'GuardResult',
    'Lateness',
    'ReplayStore',
    'load_population',
    'save_population',
    'target_options',
]

#: A stamp step this many times the recent median (or a step back) breaks the window's sequence.
GAP_FACTOR = 1.75


class Lateness:
    """
    How late the newest frame came, beside the usual.

    Its (clock - stamp) offset less the smallest offset of the last ``memory_s`` seconds, so a
    camera's own clock, a bag's stamps or a fixed latency all cancel. 0 when no frame came in the
    last ``flowing_s`` seconds (a queue is drained, or the input stopped).
    """

    def __init__(self, *, memory_s: float = 30.0, flowing_s: float = 0.1) -> None:
        self._buckets: deque[list] = deque(
            maxlen=max(1, int(memory_s))
        )  # [second, smallest offset]
        self._latest = (0, -np.inf)
        self._flowing_s = flowing_s

    def frame(self, offset_ns: int, now_s: float) -> None:
        """
        Record a frame that came ``offset_ns`` after its stamp (node clock), at ``now_s``.

        ``now_s``: monotonic.
        """
        if self._buckets and self._buckets[-1][0] == int(now_s):
            self._buckets[-1][1] = min(self._buckets[-1][1], offset_ns)
        else:
            self._buckets.append([int(now_s), offset_ns])
        self._latest = (offset_ns, now_s)

    def behind_s(self, now_s: float) -> float:
        offset, at = self._latest
        if now_s - at > self._flowing_s or not self._buckets:
            return 0.0
        return (offset - min(smallest for _, smallest in self._buckets)) / 1e9


def target_options(values: dict) -> tuple[dict, list[str]]:
    """
    Return seqslam_node's shipped parameters with ``values`` read from the target over them.

    None: not set there, the default stays. Returns them and the names left at their defaults.
    """
    options = dict(default_parameters('seqslam_node'))
    options.update({name: value for name, value in values.items() if value is not None})
    return options, [name for name, value in values.items() if value is None]


def load_population(path) -> SalienceLearner | None:
    """
    Return the population saved at ``path`` (.npz, no pickle), None when there is no file.

    ValueError when it cannot be read.
    """
    try:
        with np.load(path, allow_pickle=False) as archive:
            state = {key: archive[key] for key in archive.files}
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError) as error:
        raise ValueError(f'{path}: not a readable population file ({error})') from None
    return SalienceLearner.from_state(state)


def resume_population(path: str) -> tuple[SalienceLearner | None, str | None]:
    """Return the population at ``path`` (None: none, or no path) and the line saying which."""
    if not path:
        return None, None
    learner = load_population(path)
    if learner is None:
        return None, f'no population at {path} yet: learning from scratch'
    return learner, f'resumed a population of {learner.iterations} iterations from {path}'


def save_population(path, learner: SalienceLearner) -> None:
    """Save the population and its learned mask (``learned_mask``) to ``path``, atomically."""
    state = dict(learner.state())
    state['learned_mask'] = learner.region_weights().astype(np.float64)
    write_atomically(path, lambda handle: np.savez(handle, **state))


class ReplayStore:
    """
    Frames, their positions and template limits for experience replay.

    At most ``capacity``, the oldest replaced first. A frame's limit: how many of the first
    templates it is compared with (-1: all).
    """

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f'replay capacity must be >= 1, got {capacity}')
        self.capacity = int(capacity)
        self._frames: np.ndarray | None = None
        self._positions: np.ndarray | None = None
        self._limits = np.empty(0, dtype=np.int64)
        self._count = 0
        self._oldest = 0

    def __len__(self) -> int:
        return self._count

    def add(self, frame: np.ndarray, position: np.ndarray, limit: int = -1) -> None:
        if self._frames is None:
            size = min(self.capacity, 256)
            self._frames = np.empty((size, *frame.shape), dtype=np.uint8)
            self._positions = np.empty((size, position.size), dtype=np.float64)
            self._limits = np.empty(size, dtype=np.int64)
        if self._count < self.capacity:
            if self._count == self._frames.shape[0]:  # grow (frames are tiny: 2 KB at 64 x 32)
                extra = min(self.capacity, 2 * self._count) - self._count
                self._frames = np.concatenate([self._frames, np.empty_like(self._frames[:extra])])
                self._positions = np.concatenate(
                    [self._positions, np.empty_like(self._positions[:extra])]
                )
                self._limits = np.concatenate([self._limits, np.empty_like(self._limits[:extra])])
            slot = self._count
            self._count += 1
        else:
            slot = self._oldest
            self._oldest = (self._oldest + 1) % self.capacity
        self._frames[slot] = frame
        self._positions[slot] = position
        self._limits[slot] = limit

    def sample(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, int]:
        """Return a stored frame, its position and its limit, drawn uniformly."""
        if not self._count:
            raise ValueError('the replay store is empty')
        k = int(rng.integers(self._count))
        return self._frames[k], self._positions[k], int(self._limits[k])


#: learner_node's warning when ``salience_source`` is adjacency but the target is not one it serves
ADJACENCY_UNUSED = (
    'salience_source adjacency needs loop_closure supervision of a map-mode target: the guard '
    'blends towards the UCS weights'
)


@dataclass(frozen=True)
class _Validating:
    frame: np.ndarray
    position: np.ndarray
    differences: np.ndarray  # (templates, regions) to the templates it meets
    limit: int = -1  # map mode: the templates it meets (the first ones); -1: all (fixed)


class Experience:
    """
    Templates, validation window and replay store of one learner, and training by replay.

    ``learner``: a resumed population (its grid is used), else one is made on the first frame
    with ``grid_shape`` (rows, cols) and ``seed``. ``seed`` also draws the replayed frames.

    The validation window is matched as one sequence, so it holds consecutive frames only: a frame
    whose stamp steps back, or forward by more than :data:`GAP_FACTOR` times the recent median step
    (a frame lost or dropped for want of ground truth), starts it afresh, the frames before the gap
    moving to the replay store (``gaps`` counts them).
    """

    def __init__(
        self,
        *,
        reference_frames: int,
        validation_frames: int,
        replay_capacity: int,
        grid_shape: tuple[int, int],
        seed: int,
        learner: SalienceLearner | None = None,
        adjacency: bool = False,
    ) -> None:
        self.reference_frames = int(reference_frames)
        self.validation_frames = int(validation_frames)
        self.replay = ReplayStore(replay_capacity)
        self.learner = learner
        self.store: TemplateStore | None = None
        self.frames = 0  # frames taken (templates, validating)
        self.trained = 0  # training iterations of this run
        self.train_cpu_seconds = 0.0
        self._grid_shape = grid_shape
        self._seed = int(seed)
        self._rng = np.random.default_rng(seed)
        self._control_rng = np.random.default_rng([int(seed), 1])  # placement controls' own
        self._places = np.empty((0, 2))  # template positions, grown by doubling
        self._place_count = 0
        self.exclude_recent: int | None = None  # map mode: the matcher's; None: localise
        self.adjacency_wanted = bool(adjacency)
        self.adjacency: AdjacencySalience | None = None  # made by use_map when wanted
        self._window: deque[_Validating] = deque()
        self._last_stamp: int | None = None
        self._steps: deque[int] = deque(maxlen=50)
        self.gaps = 0
        self._owed = 0.0
        self._last = time.monotonic()
        self._rate_mark, self._rate = (self._last, 0), 0.0

    @property
    def templates(self) -> int:
        return 0 if self.store is None else self.store.template_count

    @property
    def validating(self) -> int:
        return len(self._window)

    @property
    def iterations(self) -> int:
        """Return the population's training iterations, a resumed one's included."""
        return 0 if self.learner is None else self.learner.iterations

    def save(self, path: str) -> str:
        """Save the population to ``path`` (:func:`save_population`); return what was done."""
        if not path or self.learner is None:
            return 'nothing to save'
        save_population(path, self.learner)
        return (
            f'saved the population ({self.learner.iterations} iterations) and learned mask to '
            f'{path}'
        )

    def adjacency_unused(self) -> str | None:
        """Return :data:`ADJACENCY_UNUSED` when adjacency is wanted but map mode never came."""
        return ADJACENCY_UNUSED if self.adjacency_wanted and self.adjacency is None else None

    def candidate(self) -> np.ndarray:
        """
        Return the weights the guard blends towards.

        The adjacency salience in map mode with ``adjacency``, else the UCS learner's region
        weights.
        """
        if self.adjacency is not None:
            return self.adjacency.weights()
        return self.learner.region_weights()

    @property
    def learned(self) -> tuple[int, str]:
        """Return how many steps learned :meth:`candidate`'s weights, and their unit."""
        if self.adjacency is not None:
            return self.adjacency.frames, 'frames in order'
        return self.iterations, 'training iterations'

    def use_map(self, *, exclude_recent: int) -> None:
        """
        Learn as a map-mode matcher matches: every frame is a template, after it is a query.

        A query meets the templates before its ``exclude_recent`` most recent ones, as the matcher
        does. A template is placed at its own index, or at its match's place when its query had a
        position (a confident loop closure: the two places merge). With ``adjacency`` (the
        constructor's) every query also adds its gap to :attr:`adjacency`
        (:class:`AdjacencySalience`: the frames just before it against those it meets). Before the
        first frame only.
        """
        if self.frames:
            raise ValueError('map mode is set before the first frame is taken')
        if exclude_recent < 0:
            raise ValueError(f'exclude_recent must be >= 0, got {exclude_recent}')
        self.exclude_recent = int(exclude_recent)
        if self.adjacency_wanted:
            self.adjacency = AdjacencySalience(self._grid_shape[0] * self._grid_shape[1])

    def template_place(self, template: int) -> np.ndarray | None:
        """Return template ``template``'s position (None: no such template)."""
        positions = self.template_positions()
        return positions[template].copy() if 0 <= template < len(positions) else None

    def template_positions(self) -> np.ndarray:
        """Return the templates' positions, (templates, 2) (a view: read only)."""
        return self._places[: self._place_count]

    def _add_place(self, position: np.ndarray) -> None:
        if self._place_count == len(self._places):  # map mode adds one a frame: no copy each
            extra = np.empty((max(256, self._place_count), 2))
            self._places = np.concatenate([self._places, extra])
        self._places[self._place_count] = position
        self._place_count += 1

    def take(self, frame: np.ndarray, position, stamp_ns: int | None = None) -> str:
        """
        Return a frame (processed uint8) with its position and stamp.

        A query frame without a position (None: no confident loop closure) only validates: it
        never joins the replay store.

        ``"template"``, ``"validating"`` (the oldest frame of a full window moves to the replay
        store), ``"no templates"`` (reference_frames 0) or ``"wrong size"`` (not the templates'
        size: skipped).
        """
        self.frames += 1
        if self.store is None:
            if self.learner is None:
                self.learner = SalienceLearner(
                    RegionGrid(*frame.shape, rows=self._grid_shape[0], cols=self._grid_shape[1]),
                    seed=self._seed,
                )
            self.store = TemplateStore(self.learner.grid)
        if frame.shape != (self.store.grid.height, self.store.grid.width):
            return 'wrong size'
        position = np.full(2, np.nan) if position is None else np.asarray(position[:2], float)
        if self.exclude_recent is not None:
            return self._take_in_map(frame, position, stamp_ns)
        if self.store.template_count < self.reference_frames:
            self.store.add_template(frame)
            self._add_place(position)
            return 'template'
        if self.store.template_count == 0:
            return 'no templates'
        if stamp_ns is not None:
            self._check_sequence(int(stamp_ns))
        self._validate(frame, position, -1)
        return 'validating'

    def _take_in_map(self, frame: np.ndarray, position: np.ndarray, stamp_ns: int | None) -> str:
        index = self.store.template_count
        limit = index - self.exclude_recent
        taken = 'template'
        if limit > 0:
            if stamp_ns is not None:
                self._check_sequence(int(stamp_ns))
            differences = None
            if self.adjacency is not None:
                differences = self.store.region_differences(frame)
                self.adjacency.add_frame(differences, exclude_recent=self.exclude_recent)
            self._validate(frame, position, limit, differences)
            taken = 'validating'
        self.store.add_template(frame)
        self._add_place(
            position if np.all(np.isfinite(position)) else np.array([float(index), 0.0])
        )
        return taken

    def _validate(
        self, frame: np.ndarray, position: np.ndarray, limit: int, differences=None
    ) -> None:
        if differences is None:
            differences = self.store.region_differences(
                frame, templates=limit if limit >= 0 else None
            )
        else:
            differences = differences[:limit]
        self._window.append(_Validating(frame.copy(), position, differences, limit))
        while len(self._window) > self.validation_frames:
            self._retire(self._window.popleft())

    def _retire(self, leaving: _Validating) -> None:
        if np.all(np.isfinite(leaving.position)):
            self.replay.add(leaving.frame, leaving.position, leaving.limit)

    def _check_sequence(self, stamp: int) -> None:
        if self._last_stamp is not None:
            step = stamp - self._last_stamp
            if step <= 0 or (
                len(self._steps) >= 3 and step > GAP_FACTOR * float(np.median(self._steps))
            ):
                self.gaps += 1
                while self._window:
                    self._retire(self._window.popleft())
            else:
                self._steps.append(step)
        self._last_stamp = stamp

    def train(
        self, *, rate: float, tolerance_m: float, slice_seconds: float, backlog_seconds: float
    ) -> int:
        """
        Train on replayed frames what ``rate`` iterations per second owe since the last call.

        At most ``backlog_seconds``' worth is kept, for at most ``slice_seconds``; returns the
        iterations done. A template within ``tolerance_m`` of the frame is a correct one.
        """
        now = time.monotonic()
        elapsed, self._last = now - self._last, now
        if self.learner is None or not len(self.replay) or rate <= 0:
            self._owed = 0.0
            return 0
        self._owed = min(self._owed + rate * elapsed, max(1.0, rate * backlog_seconds))
        start, cpu = time.perf_counter(), time.thread_time()
        templates, done = self.template_positions(), 0
        while self._owed >= 1.0 and time.perf_counter() - start < slice_seconds:
            frame, position, limit = self.replay.sample(self._rng)
            met = len(templates) if limit < 0 else limit
            correct = np.linalg.norm(templates[:met] - position, axis=1) <= tolerance_m
            self.learner.train(self.store.region_differences(frame, templates=met), correct)
            self._owed -= 1.0
            done += 1
        self.trained += done
        self.train_cpu_seconds += (
            time.thread_time() - cpu
        )  # CPU: what an iteration costs, busy machine or not
        return done

    def summary(self) -> str:
        """Return the frames and training of the run, for the node's last log line."""
        adjacency = (
            '' if self.adjacency is None
            else f', salience from {self.adjacency.frames} frames in order'
        )
        return (
            f'{self.frames} frames taken ({self.templates} templates, '
            f'{self.validating} validating, '
            f'{len(self.replay)} in replay), trained {self.trained} iterations '
            f'({self.ms_per_iteration:.1f} ms '
            f'CPU each){adjacency}'
        )

    @property
    def ms_per_iteration(self) -> float:
        """CPU milliseconds per training iteration of this run."""
        return 1000.0 * self.train_cpu_seconds / max(self.trained, 1)

    def figures(self) -> dict[str, str]:
        """
        Key/values for ``/diagnostics``.

        Window and replay sizes, iterations, the training rate achieved (iterations per wall-clock
        second, over the last second or more) and its CPU cost.
        """
        now = time.monotonic()
        then, before = self._rate_mark
        if now - then >= 1.0:
            self._rate, self._rate_mark = (
                (self.trained - before) / (now - then),
                (now, self.trained),
            )
        return {
            'validation_frames': str(self.validating),
            'validation_gaps': str(self.gaps),
            'replay_size': str(len(self.replay)),
            'trained_iterations': str(self.iterations),
            'training_rate': f'{self._rate:.1f}',
            'training_ms_per_iteration': f'{self.ms_per_iteration:.3f}',
        }

    def guard_job(
        self,
        weights,
        *,
        base,
        options,
        tolerance_m: float,
        margin: float,
        max_step: float | None = None,
        backend=None,
        closures: dict | None = None,
        controls: int = 0,
    ) -> 'GuardJob':
        """
        Return a :class:`GuardJob` on the validation window as it is now.

        In map mode the window meets the templates its oldest frame met (one sequence, one map);
        a frame's own template index is its limit and ``exclude_recent`` more.
        """
        window = list(self._window)
        met = min((w.limit for w in window if w.limit >= 0), default=None)
        own = None
        if self.exclude_recent is not None:
            own = [w.limit + self.exclude_recent for w in window]
        return GuardJob(
            weights,
            base=base,
            differences=[w.differences[:met] for w in window],
            positions=[w.position for w in window],
            template_positions=self.template_positions()[:met],
            tolerance_m=tolerance_m,
            grid=self.store.grid,
            options=options,
            margin=margin,
            max_step=max_step,
            backend=backend,
            closures=closures,
            frame_templates=own,
            controls=controls,
            control_seed=int(self._control_rng.integers(2**32)) if controls else 0,
        )
