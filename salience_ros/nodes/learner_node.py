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
Learner node: UCS learns region salience from ground truth; a guard pushes only masks that win.

Frames with a ground-truth position (paired by stamp) are the templates (the first
``reference_frames``), then the validation window (the most recent ``validation_frames``, never
trained on), then the replay store (``replay_capacity``): :class:`~.learning.Experience`. UCS
trains on replayed frames, ``training_rate`` iterations per second of wall-clock time (a template
within ``match_tolerance_m`` is correct, Algorithm 1 of the paper). Every ``update_period`` s
(node clock: bag time under ``use_sim_time``), once the population has ``min_training_frames``
iterations, its weights moved at most ``settle_change`` per region over as many (warm-up) and
the window has more than ``ds`` frames, the guard (:func:`salience_ros.core.guard.choose_mask`)
scores blends from the mask in force on ``target_node`` (its latched ``mask_topic``; uniform
until heard) towards the learned weights on the window, with the target's own SeqSLAM parameters
(read from it). A push moves the mask by at most ``max_mask_step`` per region; only a clear
winner is pushed to the target's ``mask`` (``set_parameters``, asynchronously; the target
validates it). Each evaluation is one log line and its figures go to ``/diagnostics``; the raw
learned weights to ``salience/learned_mask``. Names are relative (the target node too); the ground
truth is a sensor subscription (best effort unless ``qos_overrides`` say otherwise); a frame waits
``ground_truth_wait`` s of the node clock. With ``supervision: loop_closure`` positions come from
the target's own confident loop closures on ``candidates_topic`` (:mod:`.supervision`; template
units, ``loop_closure_tolerance`` templates for a correct match; localise or map mode); in map
mode ``salience_source: adjacency`` has the guard blend towards the weights the frames' order alone
gives (:mod:`salience_ros.core.adjacency`) instead of the UCS learner's. Training
and guard share one steady-clock timer with rests (no second thread to fight for the GIL).
"""

from __future__ import annotations

# First: a Ctrl-C during the imports below ends the process quietly.
from .stopping import quiet_imports

quiet_imports(__name__)

import os  # noqa: E402, I100

# One BLAS thread, set before numpy loads: the node's matrix products are small (templates x 18 @
# 18 x 400) and OpenBLAS's own threads only spin against the other nodes on a busy machine
# (training measured 4x slower).
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

from collections import deque  # noqa: E402, I100
import sys  # noqa: E402 - after the BLAS setting
import time  # noqa: E402

from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PointStamped, PoseStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
import numpy as np  # noqa: E402
from rcl_interfaces.srv import GetParameters, SetParameters  # noqa: E402
from rclpy.clock import Clock, ClockType  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter, parameter_value_to_python  # noqa: E402
from sensor_msgs.msg import Image, NavSatFix  # noqa: E402
from std_msgs.msg import Float32MultiArray  # noqa: E402

from . import declarations  # noqa: E402
from .learning import (  # noqa: E402
    Experience,
    GuardJob,
    GuardResult,
    Lateness,
    resume_population,
    target_options,
)
from .supervision import LoopClosureLabels  # noqa: E402
from .toolkit import (  # noqa: E402
    final_log,
    LATCHED,
    mask_message,
    node_time_ns,
    NodeDiagnostics,
    plural,
    qos_text,
    reliable,
    run,
    sensor_subscription,
    ValidatedParameters,
)
from ..core.guard import GuardDecision, WarmUp  # noqa: E402
from ..core.regions import uniform_mask, validate_mask  # noqa: E402
from ..core.seqslam import select_backend  # noqa: E402
from ..io.image_messages import ImageMessageError, mono8_frame  # noqa: E402
from ..io.parameters import CHOICES, seqslam_options  # noqa: E402
from ..io.positions import LocalProjection, position_of, PositionBuffer, stamp_ns  # noqa: E402

NAME = 'learner_node'
GROUND_TRUTH_TYPES = {'pose': PoseStamped, 'odometry': Odometry, 'navsatfix': NavSatFix}
#: The work timer (steady clock): every WORK_PERIOD_S a training slice of at most TRAINING_SLICE_S
#: or a guard step (equal shares of time while one runs), then a rest: work takes WORK_DUTY of the
#: time at most (rclpy takes one message per subscription per wait: the rests are when queued
#: frames are taken).
WORK_PERIOD_S = 0.01
TRAINING_SLICE_S = 0.01
WORK_DUTY = 0.6
#: Training owed beyond this many seconds' worth of training_rate is forgiven.
TRAINING_BACKLOG_S = 0.5
#: Frames coming this much later than usual (node clock): the queued ones are taken before any
#: work.
BEHIND_S = 1.0
#: Frames and ground truth queue this deep while training or the guard runs (10 s at 100 Hz).
INPUT_DEPTH = 1000
#: Seconds a call to the target waits for its reply: then options are asked again, a push is given
#: up (a reply can be lost while the service's two sides still match; the mask topic tells).
REPLY_WAIT_S = 5.0
#: The target's parameters the validation's sequence matching uses (seqslam_node's names).
SEQSLAM_OPTIONS = (
    'ds', 'vmin', 'vmax', 'contrast_window', 'contrast_std_floor', 'exclusion_radius')
#: And, for loop-closure supervision, the target's accept threshold, mode and map-mode options.
LOOP_CLOSURE_OPTIONS = ('match_threshold', 'mode', 'exclude_recent', 'template_learning')


class LearnerNode(Node):
    """
    Pairs frames with ground truth, trains the salience learner, pushes guarded masks.

    The learner trains by replay.
    """

    def __init__(self) -> None:
        super().__init__(NAME)
        self._parameter_guard = ValidatedParameters(
            self, validate=self._validate, apply=self._apply
        )
        self._settings = self._parameter_guard.declare(declarations.learner_node())
        v = self._settings
        if v['niceness'] > 0:
            os.nice(v['niceness'])
        self._positions = PositionBuffer(tolerance_ns=int(v['pairing_tolerance'] * 1e9))
        self._labels = (
            LoopClosureLabels(
                reference_frames=v['reference_frames'],
                neighbours=v['confident_neighbours'],
                min_loop=v['min_loop_frames'],
            )
            if v['supervision'] == 'loop_closure'
            else None
        )
        self._projection = LocalProjection()
        self._pending: deque[tuple[int, np.ndarray, float]] = deque(maxlen=INPUT_DEPTH)
        self._experience = Experience(
            reference_frames=v['reference_frames'],
            validation_frames=v['validation_frames'],
            replay_capacity=v['replay_capacity'],
            grid_shape=(v['mask_rows'], v['mask_cols']),
            seed=v['seed'],
            learner=self._resume(v['population_path']),
            adjacency=v['salience_source'] == 'adjacency',
        )
        self._dropped = self._pushes = self._rejected = self._evaluations = 0
        self._regions = v['mask_rows'] * v['mask_cols']
        self._guard_seconds, self._push_sent = 0.0, None  # monotonic time of the push in flight
        self._mask_in_force: np.ndarray | None = None  # None: not heard yet (uniform assumed)
        self._seqslam: dict | None = None  # the target's SeqSLAM options, once read
        self._options_asked: tuple[float, object] | None = None  # (monotonic time, future)
        self._last: GuardResult | None = None
        self._warm_up = WarmUp(v['min_training_frames'], v['settle_change'])
        self._guard_backend = select_backend('auto')
        self._job: GuardJob | None = None
        self._job_started, self._rest_until, self._lateness = 0.0, 0.0, Lateness()
        # while a guard runs: its work seconds, training's, training idle
        self._shares = [0.0, 0.0, False]
        self._mask_publisher = self.create_publisher(
            Float32MultiArray, 'salience/learned_mask', LATCHED
        )
        self._waiting_text = 'waiting for frames with ' + (
            'ground truth' if self._labels is None else 'confident loop closures')
        self._guard_state = (DiagnosticStatus.OK, self._waiting_text)
        self.diagnostics = NodeDiagnostics(
            self,
            expects='frames',
            timeout_s=v['input_timeout'],
            values=self._figures,
            state=lambda: self._guard_state,
        )
        target = v['target_node'].rstrip('/')
        self._client = self.create_client(SetParameters, f'{target}/set_parameters')
        self._options_client = self.create_client(GetParameters, f'{target}/get_parameters')
        self._target = self.resolve_service_name(target, only_expand=True)  # /robot1/seqslam_node
        frames = self.create_subscription(
            Image, v['frame_topic'], self._on_frame, reliable(INPUT_DEPTH)
        )
        if self._labels is None:
            truth = sensor_subscription(
                self,
                GROUND_TRUTH_TYPES[v['ground_truth_type']],
                v['ground_truth_topic'],
                self._on_ground_truth,
                depth=INPUT_DEPTH,
            )
            said = f'{truth.topic_name} ({v["ground_truth_type"]}, {qos_text(truth)})'
        else:
            truth = self.create_subscription(
                PointStamped, v['candidates_topic'], self._on_candidate, reliable(INPUT_DEPTH)
            )
            said = f'{truth.topic_name} (confident loop closures)'
        self._labels_in = 0  # ground truth messages, or candidates (loop closures)
        self.create_subscription(
            Float32MultiArray, v['mask_topic'], self._on_mask_in_force, LATCHED
        )
        self._timer = (
            self.create_timer(v['update_period'], self._update) if v['update_period'] > 0 else None
        )
        self.create_timer(WORK_PERIOD_S, self._work, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(1.0, self._housekeeping)
        self.get_logger().info(
            f'ready: {frames.topic_name} + {said} -> guarded mask of {self._target} every '
            f'{v["update_period"]} s; {v["reference_frames"]} reference frames, tolerance '
            f'{self._tolerance():g} {"m" if self._labels is None else "templates"}, validation '
            f'window {v["validation_frames"]} frames, replay {v["replay_capacity"]} frames at '
            f'{v["training_rate"]:g} iterations/s'
        )

    # -- parameters ------------------------------------------------------
    def _validate(self, changes: dict) -> str | None:
        for name, allowed in CHOICES[NAME].items():  # the ranges are the descriptors'
            if name in changes and changes[name] not in allowed:
                return f'{name} must be one of {", ".join(allowed)}, got {changes[name]!r}'
        return None

    def _apply(self, changes: dict) -> None:
        self._settings.update(changes)
        if {'min_training_frames', 'settle_change'} & changes.keys() and not self._warm_up.over:
            self._warm_up = WarmUp(
                self._settings['min_training_frames'], self._settings['settle_change']
            )
        if 'update_period' in changes:
            if self._timer is not None:
                self.destroy_timer(self._timer)
            period = changes['update_period']
            self._timer = self.create_timer(period, self._update) if period > 0 else None

    # -- population ------------------------------------------------------
    def _resume(self, path: str):
        learner, said = resume_population(path)
        if said:
            self.get_logger().info(said)
        return learner

    def save(self) -> str:
        return self._experience.save(self._settings['population_path'])

    # -- messages --------------------------------------------------------
    def _on_ground_truth(self, message) -> None:
        self._labels_in += 1
        try:
            self._positions.add(stamp_ns(message.header), position_of(message, self._projection))
        except ValueError as error:
            self.get_logger().warning(f'skipped ground truth: {error}', throttle_duration_sec=5.0)
            return
        self._drain()

    def _on_candidate(self, message: PointStamped) -> None:
        p, stamp = message.point, stamp_ns(message.header)
        self._labels_in += 1
        self._labels.candidate(stamp, template=int(p.x), score=p.y, query=int(p.z))
        self._drain()

    def _tolerance(self) -> float:
        """Return a correct template's distance: metres, or templates (loop closures)."""
        v = self._settings
        return v['match_tolerance_m'] if self._labels is None else v['loop_closure_tolerance']

    def _ready(self, stamp: int) -> bool:
        """Whether the frame's position is known (or, from loop closures, that it has none)."""
        if self._labels is not None:
            return self._labels.ready(stamp)
        return self._positions.lookup(stamp) is not None

    def _drain(self) -> None:
        """
        Take the waiting frames whose position is known, in arrival order.

        The window is a sequence. A frame without a confident loop closure validates only.
        """
        while self._pending and self._ready(self._pending[0][0]):
            stamp, frame, _ = self._pending.popleft()
            self._take_placed(frame, stamp)

    def _take_placed(self, frame: np.ndarray, stamp: int) -> None:
        if self._labels is None:
            self._take(frame, self._positions.lookup(stamp), stamp)
        else:  # not confident: None, validation only; in map mode at its match's (merged) place
            place = self._labels.decision(stamp)
            if place is not None and self._labels.exclude_recent is not None:
                place = self._experience.template_place(int(place[0]))
            self._take(frame, place, stamp)

    def _on_frame(self, message: Image) -> None:
        self.diagnostics.received()
        try:
            frame = mono8_frame(message)
        except ImageMessageError as error:
            self.diagnostics.skip(getattr(type(error), 'kind', 'bad frame'))
            self.get_logger().warning(f'skipped frame: {error}', throttle_duration_sec=5.0)
            return
        stamp, now = stamp_ns(message.header), node_time_ns(self)
        if now is not None:
            self._lateness.frame(now - stamp, time.monotonic())
        if self._labels is not None:
            self._labels.frame(stamp)
        if self._pending or not self._ready(stamp):  # behind the frames still waiting
            if len(self._pending) == self._pending.maxlen:
                self._dropped += 1  # the oldest waiting frame makes room
            self._pending.append((stamp, frame, stamp if now is None else now))
            self._drain()
            return
        self._take_placed(frame, stamp)

    def _take(self, frame: np.ndarray, position: np.ndarray, stamp: int) -> None:
        if self._experience.take(frame, position, stamp) != 'wrong size':
            self.diagnostics.sent(stamp)
        else:
            self.diagnostics.skip('wrong size')
            self.get_logger().warning(
                f'skipped a {frame.shape[1]}x{frame.shape[0]} frame', throttle_duration_sec=5.0
            )

    def _on_mask_in_force(self, message: Float32MultiArray) -> None:
        try:
            self._mask_in_force = validate_mask(list(message.data), regions=self._regions)
        except ValueError as error:
            self.get_logger().warning(
                f'ignored the mask in force on {self._settings["mask_topic"]}: {error}',
                throttle_duration_sec=10.0,
            )

    def _housekeeping(self) -> None:
        limit = self.get_clock().now().nanoseconds - int(self._settings['ground_truth_wait'] * 1e9)
        limit = limit if self._labels is None else 0  # a candidate is waited for (INPUT_DEPTH)
        expired = 0
        self._drain()
        while self._pending and self._pending[0][2] < limit:  # the head has none: it goes
            self._pending.popleft()
            expired += 1
            self._drain()  # the frames behind it that have theirs are taken
        if expired:
            self._dropped += expired
            self.get_logger().warning(
                f'{expired} frames had no ground truth within '
                f'{self._settings["ground_truth_wait"]} s: not learned from '
                f'({self._dropped} so far)'
            )
        self._request_options()

    # -- training (experience replay) and the guard, a slice at a time ---
    def _work(self) -> None:
        """
        Run a guard step or a training slice, then a rest as WORK_DUTY asks.

        The two share the work time equally while a guard runs (training idle: the guard goes on).
        """
        if (
            time.monotonic() < self._rest_until
            or self._lateness.behind_s(time.monotonic()) > BEHIND_S
        ):
            return  # (behind: queued frames first)
        began = time.perf_counter()
        guard = self._job is not None and (self._shares[0] <= self._shares[1] or self._shares[2])
        if guard:
            if self._job.step():
                job, self._job = self._job, None
                self._decided(job)
        else:
            done = self._experience.train(
                rate=self._settings['training_rate'],
                slice_seconds=TRAINING_SLICE_S,
                tolerance_m=self._tolerance(),
                backlog_seconds=TRAINING_BACKLOG_S,
            )
            self._shares[2] = done == 0
        spent = time.perf_counter() - began
        self._shares[0 if guard else 1] += spent
        self._rest_until = time.monotonic() + spent * (1.0 - WORK_DUTY) / WORK_DUTY

    # -- the guard -------------------------------------------------------
    def _request_options(self) -> None:
        """Read the target's SeqSLAM options once (the validation matches as the target does)."""
        asked = self._options_asked
        if self._seqslam is not None or not self._options_client.service_is_ready():
            return
        if asked is not None:
            if time.monotonic() - asked[0] < REPLY_WAIT_S:
                return
            self._options_client.remove_pending_request(asked[1])  # no reply: ask again
        future = self._options_client.call_async(
            GetParameters.Request(names=[*SEQSLAM_OPTIONS, *LOOP_CLOSURE_OPTIONS])
        )
        self._options_asked = (time.monotonic(), future)
        future.add_done_callback(self._options_read)

    def _options_read(self, future) -> None:
        self._options_asked = None
        if self._seqslam is not None:
            return
        try:
            values = [parameter_value_to_python(v) for v in future.result().values]
        except Exception as error:  # noqa: BLE001 - asked again at the next housekeeping tick
            self.get_logger().warning(
                f"could not read {self._target}'s SeqSLAM parameters: {error}",
                throttle_duration_sec=10.0,
            )
            return
        names = (*SEQSLAM_OPTIONS, *LOOP_CLOSURE_OPTIONS)
        self._seqslam, missing = target_options(dict(zip(names, values)))
        missing = [name for name in missing if name in SEQSLAM_OPTIONS]
        if self._labels is not None:
            level, said = self._labels.configure_from(self._seqslam, target=self._target)
            getattr(self.get_logger(), level)(said)
            if self._labels.exclude_recent is not None:
                self._experience.use_map(exclude_recent=self._labels.exclude_recent)
            self._drain()
        elif self._seqslam['mode'] == 'map':
            self.get_logger().warning(
                f'{self._target} is in map mode: ground-truth supervision takes the first '
                f'{self._settings["reference_frames"]} frames as its templates (localise mode)'
            )
        if (unused := self._experience.adjacency_unused()) is not None:
            self.get_logger().warning(unused)
        said = ', '.join(f'{name} {self._seqslam[name]}' for name in SEQSLAM_OPTIONS)
        self.get_logger().info(
            f"validation matches with {self._target}'s SeqSLAM parameters: {said}"
            + (f' ({", ".join(missing)}: not set there, the defaults)' if missing else '')
        )

    def _waiting_for(self) -> str | None:
        """Why the guard cannot run yet (None: it can)."""
        if self._seqslam is None:
            return f"waiting for {self._target}'s SeqSLAM parameters"
        needed, (done, unit) = self._settings['min_training_frames'], self._experience.learned
        if done < needed:
            return f'learning: {done} of {needed} {unit} before the first validation'
        waiting = self._warm_up.waiting()
        if waiting:
            return waiting
        if (said := self._warm_up.announcement()) is not None:
            self.get_logger().info(f'{said} ({done} {unit})')
        frames, ds = self._experience.validating, int(self._seqslam['ds'])
        said = f'validation window: {frames} frames, needs more than ds {ds}'
        return said if frames <= ds else None

    def _update(self) -> None:
        learner = self._experience.learner
        if learner is None or self._experience.store is None:
            self._diagnose(DiagnosticStatus.OK, self._waiting_text)
            return
        weights = self._experience.candidate()
        self._warm_up.drift.record(self._experience.learned[0], weights)
        self._mask_publisher.publish(
            mask_message(
                weights, rows=self._settings['mask_rows'], cols=self._settings['mask_cols']
            )
        )
        if self._push_sent is not None and time.monotonic() - self._push_sent > REPLY_WAIT_S:
            self._push_sent = None
            self.get_logger().warning(f'no reply from {self._target} to the mask push: given up')
        if self._job is not None or self._push_sent is not None:
            return  # one evaluation (and its push) at a time
        waiting = self._waiting_for()
        if waiting:
            self._diagnose(DiagnosticStatus.OK, waiting)
            return
        in_force = self._mask_in_force
        base = uniform_mask(self._regions) if in_force is None else in_force.copy()
        options = seqslam_options(self._seqslam, width=self._experience.store.grid.width)
        self._job_started, self._shares = time.perf_counter(), [0.0, 0.0, False]
        self._job = self._experience.guard_job(
            weights,
            base=base,
            options=options,
            tolerance_m=self._tolerance(),
            margin=self._settings['guard_margin'],
            max_step=self._max_step(),
            backend=self._guard_backend,
            closures=None if self._labels is None else self._labels.criterion(),
            controls=self._settings['placement_controls'],
        )

    def _max_step(self) -> float | None:
        return None if (step := self._settings['max_mask_step']) >= 1.0 else step

    def _decided(self, job: GuardJob) -> None:
        self._evaluations += 1
        self._guard_seconds += job.work_seconds
        self._last = GuardResult(
            job.decision, job.frames, job.work_seconds, time.perf_counter() - self._job_started
        )
        self.get_logger().info(
            self._last.line(
                margin=self._settings['guard_margin'], iterations=self._experience.iterations
            )
        )
        self._diagnose(DiagnosticStatus.OK, job.decision.reason)
        if job.decision.changed:
            self._push(job.decision)

    def _diagnose(self, level, message: str) -> None:
        self._guard_state = (level, message)

    def _figures(self) -> dict:
        label, given = ('ground_truth', 'ground_truth') if self._labels is None else (
            'loop_closure_decision', 'candidates')  # what a frame waits for, what comes in
        values = {
            'state': 'validated' if self._last is not None else 'waiting',
            **self._experience.figures(),
            'pushes': self._pushes,
            'pushes_rejected': self._rejected,
            'guard_runs': self._evaluations,
            f'frames_without_{label}': self._dropped,
            f'{given}_in': self._labels_in,
            f'waiting_for_{label}': len(self._pending),
        }
        if self._labels is not None:
            values['confident_loop_closures'] = self._labels.confident
            values['not_confident'] = self._labels.not_confident
        if self._last is not None:
            values.update(self._last.figures())
        return values

    # -- pushing the mask ------------------------------------------------
    def _push(self, decision: GuardDecision) -> None:
        if not self._client.service_is_ready():
            self.get_logger().warning(
                f'{self._target} is not reachable: mask not pushed',
                throttle_duration_sec=10.0,
            )
            return
        weights = [float(w) for w in decision.mask]
        request = SetParameters.Request(
            parameters=[Parameter('mask', Parameter.Type.DOUBLE_ARRAY, weights).to_parameter_msg()]
        )
        self._push_sent = time.monotonic()
        future = self._client.call_async(request)
        future.add_done_callback(
            lambda done, w=weights, a=decision.alpha: self._pushed(done, w, a)
        )

    def _pushed(self, future, weights, alpha) -> None:
        self._push_sent = None
        try:
            result = future.result().results[0]
        except Exception as error:  # noqa: BLE001 - a failed call is logged, learning goes on
            self.get_logger().error(f'mask push failed: {error}')
            return
        if result.successful:
            self._pushes += 1
            self._mask_in_force = np.asarray(weights, dtype=np.float32)
            e, (learned, unit) = self._experience, self._experience.learned
            source = '' if e.adjacency is None else f'{learned} {unit}, '
            self.get_logger().info(
                f'mask pushed to {self._target} (accepted), blend {alpha:.3g} after {source}'
                f'{e.iterations} training iterations ({e.ms_per_iteration:.1f} ms CPU each): '
                f'{np.round(weights, 3).tolist()}'
            )
        else:
            self._rejected += 1
            self.get_logger().warning(f'mask push rejected by {self._target}: {result.reason}')

    def destroy_node(self) -> None:
        try:
            final_log(self, 'info', self.save())
        except (OSError, ValueError) as error:
            final_log(self, 'error', f'population not saved: {error}')
        labels = self._labels
        final_log(
            self,
            'info',
            f'{self._experience.summary()}, {self._evaluations} guard runs '
            f'({1000.0 * self._guard_seconds / max(self._evaluations, 1):.0f} ms CPU each), '
            f'{plural(self._pushes, "push")}, {self._dropped} without '
            f'{"ground truth" if labels is None else "a loop-closure decision"}, '
            f'{plural(self._experience.gaps, "gap")} in the validation sequence'
            + (f'; loop closures: {labels.confident} confident, {labels.not_confident} not, '
               f'{labels.lost} lost' if labels else ''),
        )
        super().destroy_node()


def main(argv=None) -> int:
    return run(LearnerNode, argv, name=NAME)


if __name__ == '__main__':
    sys.exit(main())
