"""Learner node: UCS learns region salience from ground truth; a guard pushes only masks that win on validation.

Frames with a ground-truth position (paired by stamp) go three ways:

* the first ``reference_frames`` are the templates (with their positions);
* every later one enters the *validation window*, the most recent ``validation_frames`` frames,
  which are never trained on; its per-region differences to the templates are computed once,
  on entry (the templates are fixed, so they never change);
* a frame leaving the window joins the *replay store* (``replay_capacity`` frames, the oldest
  replaced first).

Training is experience replay on a steady-clock timer: ``training_rate`` UCS iterations per
second of wall-clock time, each on a frame drawn at random from the replay store (a template
is correct within ``match_tolerance_m``, Algorithm 1 of the paper), in slices of at most
:data:`TRAINING_SLICE_S`, so learning does not depend on the frame rate and the frame and
ground-truth callbacks never wait long.

Every ``update_period`` seconds (node clock: bag time under ``use_sim_time``), once the
population has ``min_training_frames`` training iterations and the window holds more than
``ds`` frames, the guard (:func:`salience_ros.core.guard.choose_mask`) scores blends from the
mask in force on ``target_node`` (its latched ``mask_topic``; uniform until heard) towards the
learned weights on the window, with SeqSLAM's own sequence matching, one mask per slice of the
same steady-clock timer (no second thread: the node never competes with itself for the GIL). Only a
clear winner is pushed to the target's ``mask`` through its ``set_parameters`` service,
asynchronously; the target validates it and a rejection is logged. Each evaluation is one log
line and a ``diagnostic_msgs/DiagnosticStatus`` on ``/diagnostics``. The SeqSLAM options the
validation uses (ds, vmin, vmax, contrast enhancement, exclusion radius) are read from the
target's parameters, the values in force there (``-p ds:=...`` of a run included). The raw
learned weights are published on ``/salience/learned_mask``.
"""
from __future__ import annotations

from .stopping import quiet_imports  # first: a Ctrl-C during the imports below ends the process quietly
quiet_imports(__name__)

import os

# One BLAS thread, set before numpy loads: the node's matrix products are small (templates x 18 @ 18 x 400) and
# OpenBLAS's own threads only spin against the other nodes on a busy machine (training measured 4x slower).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import sys  # noqa: E402 - after the BLAS setting
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from sensor_msgs.msg import Image, NavSatFix
from std_msgs.msg import Float32MultiArray

from ..core.evaluation import Summary
from ..core.guard import BLEND_STEPS, GuardDecision, ValidationSet, blend, choose_mask, objective, \
    validation_summary
from ..core.regions import RegionGrid, uniform_mask, validate_mask
from ..core.salience import SalienceLearner
from ..core.seqslam import TemplateStore, select_backend
from ..io.files import write_atomically
from ..io.image_messages import ImageMessageError, mono8_frame
from ..io.parameters import RANGES, default_parameters, seqslam_options
from ..io.positions import LocalProjection, PositionBuffer, position_of, stamp_ns
from .toolkit import LATCHED, ValidatedParameters, descriptor, final_log, fixed, mask_message, reliable, run

NAME = "learner_node"
GROUND_TRUTH_TYPES = {"pose": PoseStamped, "odometry": Odometry, "navsatfix": NavSatFix}
#: The work timer (steady clock): every WORK_PERIOD_S a training slice of at most TRAINING_SLICE_S or one step
#: of a guard evaluation, then a rest as long as the work took (WORK_DUTY of the time at most). rclpy's executor
#: takes one message per subscription per wait, so the rests are when the queued frames are taken.
WORK_PERIOD_S = 0.01
TRAINING_SLICE_S = 0.01
WORK_DUTY = 0.5
#: Training owed beyond this many seconds' worth of ``training_rate`` is forgiven (the CPU is busy).
TRAINING_BACKLOG_S = 0.5
#: Frames and ground truth queue this deep while a slice of training or of the guard runs (10 s at 100 Hz).
INPUT_DEPTH = 1000
#: The target's parameters the validation's sequence matching uses (seqslam_node's names).
SEQSLAM_OPTIONS = ("ds", "vmin", "vmax", "contrast_window", "contrast_std_floor", "exclusion_radius")


def _specification() -> dict:
    d = default_parameters(NAME)
    r = RANGES[NAME]

    return {
        "frame_topic": (d["frame_topic"], fixed("processed frames (mono8)")),
        "ground_truth_topic": (d["ground_truth_topic"], fixed("ground-truth positions")),
        "ground_truth_type": (d["ground_truth_type"], fixed(
            "pose (geometry_msgs/PoseStamped), odometry (nav_msgs/Odometry) or navsatfix (sensor_msgs/NavSatFix, "
            "converted to local metres)", constraints="pose, odometry or navsatfix")),
        "pairing_tolerance": (float(d["pairing_tolerance"]), fixed(
            "seconds between a frame's stamp and its ground truth's", floating=r["pairing_tolerance"])),
        "ground_truth_wait": (float(d["ground_truth_wait"]), fixed(
            "seconds a frame waits for its ground truth before it is dropped from learning",
            floating=r["ground_truth_wait"])),
        "reference_frames": (int(d["reference_frames"]), fixed(
            "the first N frames with a position become the templates", integer=r["reference_frames"])),
        "match_tolerance_m": (float(d["match_tolerance_m"]), descriptor(
            "a template within this many metres of the frame is a correct match (training and validation)",
            floating=r["match_tolerance_m"])),
        "mask_rows": (int(d["mask_rows"]), fixed("region grid rows", integer=r["mask_rows"])),
        "mask_cols": (int(d["mask_cols"]), fixed("region grid columns", integer=r["mask_cols"])),
        "validation_frames": (int(d["validation_frames"]), fixed(
            "the most recent N frames with ground truth are the guard's validation window, never trained on; "
            "leaving it, a frame joins the replay store (the guard needs more than the target's ds)",
            integer=r["validation_frames"])),
        "replay_capacity": (int(d["replay_capacity"]), fixed(
            "frames kept for experience replay (the oldest replaced first)", integer=r["replay_capacity"])),
        "training_rate": (float(d["training_rate"]), descriptor(
            "UCS training iterations per second of wall-clock time, each on a frame drawn at random from the "
            "replay store, whatever the frame rate (0 = no training)", floating=r["training_rate"])),
        "update_period": (float(d["update_period"]), descriptor(
            "seconds (node clock) between guard evaluations; a clear winner is pushed to the SeqSLAM node "
            "(0 = never)", floating=r["update_period"])),
        "guard_margin": (float(d["guard_margin"]), descriptor(
            "a blend is pushed only when its validation R@100P and AUC are both at least the mask in force's and "
            "their mean beats it by this much", floating=r["guard_margin"])),
        "target_node": (d["target_node"], fixed(
            "node whose 'mask' parameter receives the guarded mask; its SeqSLAM parameters (ds, vmin, ...) are "
            "the validation's")),
        "mask_topic": (d["mask_topic"], fixed("the target's mask in force (latched Float32MultiArray)")),
        "min_training_frames": (int(d["min_training_frames"]), descriptor(
            "training iterations of the population (replayed frames, a frame may be drawn again; a resumed "
            "population's count) before the guard first runs", integer=r["min_training_frames"])),
        "seed": (int(d["seed"]), fixed("UCS and replay random seed", integer=r["seed"])),
        "niceness": (int(d["niceness"]), fixed(
            "added to the process's nice value at start, so that when the CPU is short the matching pipeline "
            "(camera, seqslam) gets it before the learner (0 = as started)", integer=r["niceness"])),
        "population_path": (d["population_path"], fixed(
            ".npz population and learned mask: loaded at start, saved at shutdown; empty = none")),
    }


class ReplayStore:
    """Frames and their positions for experience replay: at most ``capacity``, the oldest replaced first."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self._frames: np.ndarray | None = None
        self._positions: np.ndarray | None = None
        self._count = 0
        self._oldest = 0

    def __len__(self) -> int:
        return self._count

    def add(self, frame: np.ndarray, position: np.ndarray) -> None:
        if self._frames is None:
            size = min(self.capacity, 256)
            self._frames = np.empty((size, *frame.shape), dtype=np.uint8)
            self._positions = np.empty((size, position.size), dtype=np.float64)
        if self._count < self.capacity:
            if self._count == self._frames.shape[0]:  # grow (frames are tiny: 2 KB at 64 x 32)
                size = min(self.capacity, 2 * self._count)
                self._frames = np.concatenate([self._frames, np.empty_like(self._frames[:size - self._count])])
                self._positions = np.concatenate([self._positions,
                                                  np.empty_like(self._positions[:size - self._count])])
            slot = self._count
            self._count += 1
        else:
            slot = self._oldest
            self._oldest = (self._oldest + 1) % self.capacity
        self._frames[slot] = frame
        self._positions[slot] = position

    def sample(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """A stored frame and its position, drawn uniformly."""
        if not self._count:
            raise ValueError("the replay store is empty")
        k = int(rng.integers(self._count))
        return self._frames[k], self._positions[k]


@dataclass(frozen=True)
class _Validating:
    """A frame of the validation window: the frame, its position, its per-region differences to the templates."""

    frame: np.ndarray
    position: np.ndarray
    differences: np.ndarray


class GuardJob:
    """One guard evaluation, done a mask at a time so no slice of it blocks the node for long.

    :meth:`step` first builds the :class:`ValidationSet` of the window (``differences``: one
    (templates, regions) array a frame, ``positions`` (frames, 2), the templates' positions;
    correct within ``tolerance_m``), then scores one mask a call: the mask in force (``base``)
    and the blends :func:`choose_mask` tries (``BLEND_STEPS``), in its order; the last call runs
    :func:`choose_mask` on those scores and sets :attr:`decision`. ``work_seconds``: the CPU time of
    the steps (the thread's, so a busy machine's preemptions do not count).
    """

    def __init__(self, weights, *, base, differences, positions, template_positions, tolerance_m: float,
                 grid: RegionGrid, options, margin: float, backend=None) -> None:
        self.weights = validate_mask(weights, regions=grid.size)
        base = validate_mask(base, regions=grid.size)
        self.base = base / base.max()
        self.frames = len(differences)
        self.margin = margin
        self.decision: GuardDecision | None = None
        self.work_seconds = 0.0
        self._inputs = (differences, np.asarray(positions, dtype=np.float64), np.asarray(template_positions),
                        float(tolerance_m))
        self._score = lambda validation, mask: validation_summary(validation, mask, grid=grid, options=options,
                                                                  backend=backend)
        self._validation: ValidationSet | None = None
        self._masks = [self.base] + [blend(self.weights, float(a), base=self.base) for a in sorted(BLEND_STEPS)]
        self._summaries: list[Summary] = []

    def step(self) -> bool:
        """Do the next part; True once :attr:`decision` is set."""
        began = time.thread_time()
        try:
            if self._validation is None:
                differences, positions, templates, tolerance = self._inputs
                distance = np.linalg.norm(positions[:, None, :] - templates[None, :, :], axis=2)
                self._validation = ValidationSet(np.stack(differences), distance <= tolerance)
                self._inputs = None
            elif len(self._summaries) < len(self._masks):
                self._summaries.append(self._score(self._validation, self._masks[len(self._summaries)]))
            else:
                calls = iter(range(len(self._masks)))

                def scored(mask) -> Summary:  # the summaries of the steps, in choose_mask's order
                    k = next(calls, None)
                    if k is not None and np.allclose(mask, self._masks[k], rtol=0.0, atol=1e-6):
                        return self._summaries[k]
                    return self._score(self._validation, mask)  # (only if choose_mask ever tries others)

                self.decision = choose_mask(self.weights, scored, base=self.base, steps=BLEND_STEPS,
                                            margin=self.margin)
                self._validation = None
        finally:
            self.work_seconds += time.thread_time() - began
        return self.decision is not None


@dataclass(frozen=True)
class _GuardResult:
    decision: GuardDecision
    frames: int
    work_seconds: float
    elapsed_seconds: float
    best: tuple[float, Summary]  # the blend that scored best, qualifying or not


class LearnerNode(Node):
    """Pairs frames with ground truth, trains the salience learner by replay, pushes guarded masks."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self._parameter_guard = ValidatedParameters(self, validate=self._validate, apply=self._apply)
        self._settings = self._parameter_guard.declare(_specification())
        v = self._settings
        if v["niceness"] > 0:
            os.nice(v["niceness"])
        self._positions = PositionBuffer(tolerance_ns=int(v["pairing_tolerance"] * 1e9))
        self._projection = LocalProjection()
        self._pending: deque[tuple[int, np.ndarray, float]] = deque(maxlen=1000)
        self._store: TemplateStore | None = None
        self._template_positions: list[np.ndarray] = []
        self._template_array: np.ndarray | None = None
        self._window: deque[_Validating] = deque()
        self._replay = ReplayStore(v["replay_capacity"])
        self._rng = np.random.default_rng(v["seed"])
        self._learner: SalienceLearner | None = None
        self._frames = self._trained = self._dropped = self._pushes = self._rejected = self._evaluations = 0
        self._train_seconds = self._guard_seconds = 0.0
        self._owed = 0.0
        self._last_slice = time.monotonic()
        self._rate_mark = (time.monotonic(), 0)
        self._achieved_rate = 0.0
        self._push_in_flight = False
        self._mask_in_force: np.ndarray | None = None  # None: not heard yet (uniform assumed)
        self._seqslam: dict | None = None  # the target's SeqSLAM options, once read
        self._options_in_flight = False
        self._last: _GuardResult | None = None
        self._guard_backend = select_backend("auto")
        self._job: GuardJob | None = None
        self._job_started = 0.0
        self._mask_publisher = self.create_publisher(Float32MultiArray, "/salience/learned_mask", LATCHED)
        self._diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        target = v["target_node"].rstrip("/")
        self._client = self.create_client(SetParameters, f"{target}/set_parameters")
        self._options_client = self.create_client(GetParameters, f"{target}/get_parameters")
        self.create_subscription(Image, v["frame_topic"], self._on_frame, reliable(INPUT_DEPTH))
        self.create_subscription(GROUND_TRUTH_TYPES[v["ground_truth_type"]], v["ground_truth_topic"],
                                 self._on_ground_truth, reliable(INPUT_DEPTH))
        self.create_subscription(Float32MultiArray, v["mask_topic"], self._on_mask_in_force, LATCHED)
        self._timer = self.create_timer(v["update_period"], self._update) if v["update_period"] > 0 else None
        self._rest_until = 0.0
        self.create_timer(WORK_PERIOD_S, self._work, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(1.0, self._housekeeping)
        self._resume(v["population_path"])
        self.get_logger().info(
            f"ready: {v['frame_topic']} + {v['ground_truth_topic']} ({v['ground_truth_type']}) -> guarded mask of "
            f"{v['target_node']} every {v['update_period']} s; {v['reference_frames']} reference frames, "
            f"tolerance {v['match_tolerance_m']} m, validation window {v['validation_frames']} frames, "
            f"replay {v['replay_capacity']} frames at {v['training_rate']:g} iterations/s")

    # -- parameters ------------------------------------------------------
    def _validate(self, changes: dict) -> str | None:
        kind = changes.get("ground_truth_type")
        if kind is not None and kind not in GROUND_TRUTH_TYPES:
            return f"ground_truth_type must be one of {', '.join(GROUND_TRUTH_TYPES)}, got {kind!r}"
        return None

    def _apply(self, changes: dict) -> None:
        self._settings.update(changes)
        if "update_period" in changes:
            if self._timer is not None:
                self.destroy_timer(self._timer)
            period = changes["update_period"]
            self._timer = self.create_timer(period, self._update) if period > 0 else None

    # -- state -----------------------------------------------------------
    def _grid(self, height: int, width: int) -> RegionGrid:
        return RegionGrid(height, width, rows=self._settings["mask_rows"], cols=self._settings["mask_cols"])

    def _resume(self, path: str) -> None:
        if not path:
            return
        try:
            with np.load(path, allow_pickle=False) as archive:
                state = {key: archive[key] for key in archive.files}
        except FileNotFoundError:
            self.get_logger().info(f"no population at {path} yet: learning from scratch")
            return
        except (OSError, ValueError, KeyError) as error:
            raise ValueError(f"{path}: not a readable population file ({error})") from None
        self._learner = SalienceLearner.from_state(state)
        self.get_logger().info(f"resumed a population of {self._learner.iterations} iterations from {path}")

    def save(self) -> str:
        path = self._settings["population_path"]
        if not path or self._learner is None:
            return "nothing to save"
        state = dict(self._learner.state())
        state["learned_mask"] = self._learner.region_weights().astype(np.float64)
        write_atomically(path, lambda handle: np.savez(handle, **state))
        return f"saved the population ({self._learner.iterations} iterations) and learned mask to {path}"

    # -- messages --------------------------------------------------------
    def _on_ground_truth(self, message) -> None:
        try:
            self._positions.add(stamp_ns(message.header), position_of(message, self._projection))
        except ValueError as error:
            self.get_logger().warning(f"skipped ground truth: {error}", throttle_duration_sec=5.0)
            return
        while self._pending and self._positions.lookup(self._pending[0][0]) is not None:
            stamp, frame, _ = self._pending.popleft()
            self._take(frame, self._positions.lookup(stamp))

    def _on_frame(self, message: Image) -> None:
        try:
            frame = mono8_frame(message)
        except ImageMessageError as error:
            self.get_logger().warning(f"skipped frame: {error}", throttle_duration_sec=5.0)
            return
        stamp = stamp_ns(message.header)
        position = self._positions.lookup(stamp)
        if position is None:
            self._pending.append((stamp, frame, time.monotonic()))
            return
        self._take(frame, position)

    def _on_mask_in_force(self, message: Float32MultiArray) -> None:
        try:
            self._mask_in_force = validate_mask(list(message.data), regions=self._regions)
        except ValueError as error:
            self.get_logger().warning(f"ignored the mask in force on {self._settings['mask_topic']}: {error}",
                                      throttle_duration_sec=10.0)

    @property
    def _regions(self) -> int:
        return self._settings["mask_rows"] * self._settings["mask_cols"]

    def _housekeeping(self) -> None:
        self._expire_pending()
        self._request_options()

    def _expire_pending(self) -> None:
        limit = time.monotonic() - self._settings["ground_truth_wait"]
        expired = 0
        while self._pending and self._pending[0][2] < limit:
            self._pending.popleft()
            expired += 1
        if expired:
            self._dropped += expired
            self.get_logger().warning(f"{expired} frames had no ground truth within "
                                      f"{self._settings['ground_truth_wait']} s: not learned from "
                                      f"({self._dropped} so far)")

    def _take(self, frame: np.ndarray, position: np.ndarray) -> None:
        """A frame with its position: a template, or into the validation window (the oldest one leaving it
        joins the replay store)."""
        self._frames += 1
        if self._store is None:
            grid = self._learner.grid if self._learner is not None else self._grid(*frame.shape)
            self._store = TemplateStore(grid)
            if self._learner is None:
                self._learner = SalienceLearner(grid, seed=self._settings["seed"])
        if frame.shape != (self._store.grid.height, self._store.grid.width):
            self.get_logger().warning(f"skipped a {frame.shape[1]}x{frame.shape[0]} frame", throttle_duration_sec=5.0)
            return
        if self._store.template_count < self._settings["reference_frames"]:
            self._store.add_template(frame)
            self._template_positions.append(position[:2])
            self._template_array = None
            return
        if self._store.template_count == 0:
            return  # no templates (reference_frames 0): nothing to learn against
        frame = frame.copy()
        self._window.append(_Validating(frame, np.asarray(position[:2], dtype=np.float64),
                                        self._store.region_differences(frame)))
        while len(self._window) > self._settings["validation_frames"]:
            leaving = self._window.popleft()
            self._replay.add(leaving.frame, leaving.position)

    def _templates_at(self) -> np.ndarray:
        if self._template_array is None:
            self._template_array = np.asarray(self._template_positions, dtype=np.float64)
        return self._template_array

    # -- training (experience replay) and the guard, a slice at a time ---
    def _work(self) -> None:
        """The next step of a guard evaluation, else a training slice; then a rest as long as WORK_DUTY asks."""
        if time.monotonic() < self._rest_until:
            return
        began = time.perf_counter()
        if self._job is not None:
            if self._job.step():
                job, self._job = self._job, None
                self._decided(job)
        else:
            self._train_slice()
        spent = time.perf_counter() - began
        self._rest_until = time.monotonic() + spent * (1.0 - WORK_DUTY) / WORK_DUTY

    def _train_slice(self) -> None:
        now = time.monotonic()
        elapsed, self._last_slice = now - self._last_slice, now
        rate = self._settings["training_rate"]
        if self._learner is None or not len(self._replay) or rate <= 0:
            self._owed = 0.0
            return
        self._owed = min(self._owed + rate * elapsed, max(1.0, rate * TRAINING_BACKLOG_S))
        start, cpu = time.perf_counter(), time.thread_time()
        templates = self._templates_at()
        tolerance = self._settings["match_tolerance_m"]
        while self._owed >= 1.0 and time.perf_counter() - start < TRAINING_SLICE_S:
            frame, position = self._replay.sample(self._rng)
            correct = np.linalg.norm(templates - position, axis=1) <= tolerance
            self._learner.train(self._store.region_differences(frame), correct)
            self._owed -= 1.0
            self._trained += 1
        self._train_seconds += time.thread_time() - cpu  # CPU time: what an iteration costs, busy machine or not

    def _measure_rate(self) -> float:
        now, trained = time.monotonic(), self._trained
        then, before = self._rate_mark
        if now - then >= 1.0:
            self._achieved_rate = (trained - before) / (now - then)
            self._rate_mark = (now, trained)
        return self._achieved_rate

    # -- the guard -------------------------------------------------------
    def _request_options(self) -> None:
        """Read the target's SeqSLAM options once (the validation matches as the target does)."""
        if self._seqslam is not None or self._options_in_flight or not self._options_client.service_is_ready():
            return
        self._options_in_flight = True
        future = self._options_client.call_async(GetParameters.Request(names=list(SEQSLAM_OPTIONS)))
        future.add_done_callback(self._options_read)

    def _options_read(self, future) -> None:
        self._options_in_flight = False
        try:
            values = [parameter_value_to_python(v) for v in future.result().values]
        except Exception as error:  # noqa: BLE001 - asked again at the next housekeeping tick
            self.get_logger().warning(f"could not read {self._settings['target_node']}'s SeqSLAM parameters: {error}",
                                      throttle_duration_sec=10.0)
            return
        options = dict(default_parameters("seqslam_node"))
        missing = [name for name, value in zip(SEQSLAM_OPTIONS, values) if value is None]
        options.update({name: value for name, value in zip(SEQSLAM_OPTIONS, values) if value is not None})
        self._seqslam = options
        said = ", ".join(f"{name} {options[name]}" for name in SEQSLAM_OPTIONS)
        self.get_logger().info(f"validation matches with {self._settings['target_node']}'s SeqSLAM parameters: "
                               f"{said}" + (f" ({', '.join(missing)}: not set there, the defaults)" if missing else ""))

    def _waiting_for(self) -> str | None:
        """Why the guard cannot run yet (None: it can)."""
        if self._seqslam is None:
            return f"waiting for {self._settings['target_node']}'s SeqSLAM parameters"
        needed = self._settings["min_training_frames"]
        if self._learner.iterations < needed:
            return f"training: {self._learner.iterations} of {needed} iterations before the first validation"
        if len(self._window) <= int(self._seqslam["ds"]):
            return f"validation window: {len(self._window)} frames, needs more than ds {self._seqslam['ds']}"
        return None

    def _update(self) -> None:
        if self._learner is None:
            self._diagnose(DiagnosticStatus.OK, "waiting for frames with ground truth")
            return
        weights = self._learner.region_weights()
        self._mask_publisher.publish(mask_message(weights, rows=self._settings["mask_rows"],
                                                  cols=self._settings["mask_cols"]))
        if self._job is not None or self._push_in_flight:
            return  # one evaluation (and its push) at a time
        waiting = self._waiting_for()
        if waiting:
            self._diagnose(DiagnosticStatus.OK, waiting)
            return
        base = uniform_mask(self._regions) if self._mask_in_force is None else self._mask_in_force.copy()
        window = list(self._window)
        options = seqslam_options(self._seqslam, width=self._store.grid.width)
        self._job_started = time.perf_counter()
        self._job = GuardJob(weights, base=base, differences=[w.differences for w in window],
                             positions=[w.position for w in window], template_positions=self._templates_at(),
                             tolerance_m=self._settings["match_tolerance_m"], grid=self._store.grid, options=options,
                             margin=self._settings["guard_margin"], backend=self._guard_backend)

    def _decided(self, job: GuardJob) -> None:
        decision = job.decision
        elapsed = time.perf_counter() - self._job_started
        self._evaluations += 1
        self._guard_seconds += job.work_seconds
        best = max(decision.tried, key=lambda tried: (objective(tried[1]), -tried[0]))
        self._last = _GuardResult(decision, job.frames, job.work_seconds, elapsed, best)
        base = decision.baseline
        alpha, summary = best
        verdict = (f"pushing blend {decision.alpha:g}" if decision.changed
                   else f"kept the mask in force (no blend beats it by {self._settings['guard_margin']:g})")
        self.get_logger().info(
            f"mask push guard on {job.frames} validation frames: in force R@100P {base.recall_at_100p:.3f} "
            f"AUC {base.auc:.3f}, best blend {alpha:g} R@100P {summary.recall_at_100p:.3f} AUC {summary.auc:.3f} -> "
            f"{verdict} ({1000.0 * job.work_seconds:.0f} ms CPU in {1000.0 * elapsed:.0f} ms, "
            f"{self._learner.iterations} training iterations)")
        self._diagnose(DiagnosticStatus.OK, decision.reason)
        if decision.changed:
            self._push(decision)

    def _diagnose(self, level, message: str) -> None:
        last = self._last
        values = {"state": "validated" if last is not None else "waiting",
                  "validation_frames": len(self._window), "replay_size": len(self._replay),
                  "trained_iterations": 0 if self._learner is None else self._learner.iterations,
                  "training_rate": f"{self._measure_rate():.1f}",
                  "training_ms_per_iteration": f"{1000.0 * self._train_seconds / max(self._trained, 1):.3f}",
                  "pushes": self._pushes, "pushes_rejected": self._rejected, "guard_runs": self._evaluations,
                  "frames_without_ground_truth": self._dropped}
        if last is not None:
            decision = last.decision
            chosen_alpha, chosen = (decision.alpha, decision.chosen) if decision.changed else last.best
            values.update({
                "in_force_recall_at_100p": f"{decision.baseline.recall_at_100p:.4f}",
                "in_force_auc": f"{decision.baseline.auc:.4f}",
                "candidate_recall_at_100p": f"{chosen.recall_at_100p:.4f}", "candidate_auc": f"{chosen.auc:.4f}",
                "candidate_alpha": f"{chosen_alpha:g}", "alpha": f"{decision.alpha:g}",
                "decision": "push" if decision.changed else "kept",
                "guard_validation_frames": last.frames, "guard_ms": f"{1000.0 * last.work_seconds:.1f}",
                "guard_elapsed_ms": f"{1000.0 * last.elapsed_seconds:.1f}"})
        status = DiagnosticStatus(level=level, name=self.get_name(), message=message, hardware_id="",
                                  values=[KeyValue(key=key, value=str(value)) for key, value in values.items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics.publish(array)

    # -- pushing the mask ------------------------------------------------
    def _push(self, decision: GuardDecision) -> None:
        if not self._client.service_is_ready():
            self.get_logger().warning(f"{self._settings['target_node']} is not reachable: mask not pushed",
                                      throttle_duration_sec=10.0)
            return
        weights = [float(w) for w in decision.mask]
        request = SetParameters.Request(
            parameters=[Parameter("mask", Parameter.Type.DOUBLE_ARRAY, weights).to_parameter_msg()])
        self._push_in_flight = True
        future = self._client.call_async(request)
        future.add_done_callback(lambda done, w=weights, a=decision.alpha: self._pushed(done, w, a))

    def _pushed(self, future, weights, alpha) -> None:
        self._push_in_flight = False
        try:
            result = future.result().results[0]
        except Exception as error:  # noqa: BLE001 - a failed call is logged, learning goes on
            self.get_logger().error(f"mask push failed: {error}")
            return
        if result.successful:
            self._pushes += 1
            self._mask_in_force = np.asarray(weights, dtype=np.float32)
            ms = 1000.0 * self._train_seconds / max(self._trained, 1)
            self.get_logger().info(
                f"mask pushed to {self._settings['target_node']} (accepted), blend {alpha:g} after "
                f"{self._learner.iterations} training iterations ({ms:.1f} ms CPU each): {np.round(weights, 3).tolist()}")
        else:
            self._rejected += 1
            self.get_logger().warning(f"mask push rejected by {self._settings['target_node']}: {result.reason}")

    def destroy_node(self) -> None:
        try:
            final_log(self, "info", self.save())
        except (OSError, ValueError) as error:
            final_log(self, "error", f"population not saved: {error}")
        templates = 0 if self._store is None else self._store.template_count
        final_log(self, "info",
                  f"{self._frames} frames with ground truth ({templates} templates, {len(self._window)} validating, "
                  f"{len(self._replay)} in replay), trained {self._trained} iterations "
                  f"({1000.0 * self._train_seconds / max(self._trained, 1):.1f} ms CPU each), {self._evaluations} guard runs "
                  f"({1000.0 * self._guard_seconds / max(self._evaluations, 1):.0f} ms CPU each), {self._pushes} pushes, "
                  f"{self._dropped} without ground truth")
        super().destroy_node()


def main(argv=None) -> int:
    return run(LearnerNode, argv, name=NAME)


if __name__ == "__main__":
    sys.exit(main())
