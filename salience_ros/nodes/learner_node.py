"""Learner node: UCS learns region salience from ground truth and pushes it to the SeqSLAM node.

The first ``reference_frames`` frames (with their ground-truth positions) are the templates;
every later frame with a known position is one UCS training iteration (Algorithm 1 of the
paper): a template is correct when it lies within ``match_tolerance_m`` of the frame. Every
``update_period`` seconds the learned region weights are sent to ``target_node``'s ``mask``
parameter through its ``set_parameters`` service (asynchronously) and published on
``/salience/learned_mask``.
"""
from __future__ import annotations

from .stopping import quiet_imports  # first: a Ctrl-C during the imports below ends the process quietly
quiet_imports(__name__)

import sys
import time
from collections import deque

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.node import Node
from sensor_msgs.msg import Image, NavSatFix
from std_msgs.msg import Float32MultiArray

from ..core.regions import RegionGrid
from ..core.salience import SalienceLearner
from ..core.seqslam import TemplateStore
from ..io.files import write_atomically
from ..io.image_messages import ImageMessageError, mono8_frame
from ..io.positions import LocalProjection, PositionBuffer, position_of, stamp_ns
from ..io.parameters import RANGES, default_parameters
from .toolkit import LATCHED, RELIABLE, ValidatedParameters, descriptor, final_log, fixed, mask_message, run

NAME = "learner_node"
GROUND_TRUTH_TYPES = {"pose": PoseStamped, "odometry": Odometry, "navsatfix": NavSatFix}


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
            "a template within this many metres of the frame is a correct match", floating=r["match_tolerance_m"])),
        "mask_rows": (int(d["mask_rows"]), fixed("region grid rows", integer=r["mask_rows"])),
        "mask_cols": (int(d["mask_cols"]), fixed("region grid columns", integer=r["mask_cols"])),
        "update_period": (float(d["update_period"]), descriptor(
            "seconds between mask pushes to the SeqSLAM node (0 = never)", floating=r["update_period"])),
        "target_node": (d["target_node"], fixed("node whose 'mask' parameter receives the learned mask")),
        "min_training_frames": (int(d["min_training_frames"]), descriptor(
            "training frames before the first push (an early population's mask is noise)",
            integer=r["min_training_frames"])),
        "seed": (int(d["seed"]), fixed("UCS random seed", integer=r["seed"])),
        "population_path": (d["population_path"], fixed(
            ".npz population and learned mask: loaded at start, saved at shutdown; empty = none")),
    }


class LearnerNode(Node):
    """Pairs frames with ground truth, trains the salience learner, pushes its mask."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self._parameter_guard = ValidatedParameters(self, validate=self._validate, apply=self._apply)
        self._settings = self._parameter_guard.declare(_specification())
        v = self._settings
        self._positions = PositionBuffer(tolerance_ns=int(v["pairing_tolerance"] * 1e9))
        self._projection = LocalProjection()
        self._pending: deque[tuple[int, np.ndarray, float]] = deque(maxlen=1000)
        self._store: TemplateStore | None = None
        self._template_positions: list[np.ndarray] = []
        self._learner: SalienceLearner | None = None
        self._frames = self._trained = self._dropped = self._pushes = 0
        self._train_seconds = 0.0
        self._push_in_flight = False
        self._mask_publisher = self.create_publisher(Float32MultiArray, "/salience/learned_mask", LATCHED)
        self._client = self.create_client(SetParameters, f"{v['target_node'].rstrip('/')}/set_parameters")
        self.create_subscription(Image, v["frame_topic"], self._on_frame, RELIABLE)
        self.create_subscription(GROUND_TRUTH_TYPES[v["ground_truth_type"]], v["ground_truth_topic"],
                                 self._on_ground_truth, RELIABLE)
        self._timer = self.create_timer(v["update_period"], self._push_mask) if v["update_period"] > 0 else None
        self.create_timer(1.0, self._expire_pending)
        self._resume(v["population_path"])
        self.get_logger().info(
            f"ready: {v['frame_topic']} + {v['ground_truth_topic']} ({v['ground_truth_type']}) -> mask of "
            f"{v['target_node']} every {v['update_period']} s; {v['reference_frames']} reference frames, "
            f"tolerance {v['match_tolerance_m']} m")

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
            self._timer = self.create_timer(period, self._push_mask) if period > 0 else None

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
            self._learn(frame, self._positions.lookup(stamp))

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
        self._learn(frame, position)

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

    def _learn(self, frame: np.ndarray, position: np.ndarray) -> None:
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
            return
        start = time.perf_counter()
        distance = np.linalg.norm(np.asarray(self._template_positions) - position[:2], axis=1)
        correct = distance <= self._settings["match_tolerance_m"]
        self._learner.train(self._store.region_differences(frame), correct)
        self._train_seconds += time.perf_counter() - start
        self._trained += 1

    # -- pushing the mask ------------------------------------------------
    def _push_mask(self) -> None:
        if self._learner is None or self._trained < self._settings["min_training_frames"] or self._push_in_flight:
            return
        weights = [float(w) for w in self._learner.region_weights()]
        self._mask_publisher.publish(mask_message(weights, rows=self._settings["mask_rows"],
                                                  cols=self._settings["mask_cols"]))
        if not self._client.service_is_ready():
            self.get_logger().warning(f"{self._settings['target_node']} is not reachable: mask not pushed",
                                      throttle_duration_sec=10.0)
            return
        request = SetParameters.Request(
            parameters=[Parameter("mask", Parameter.Type.DOUBLE_ARRAY, weights).to_parameter_msg()])
        self._push_in_flight = True
        future = self._client.call_async(request)
        future.add_done_callback(lambda done, w=weights: self._pushed(done, w))

    def _pushed(self, future, weights) -> None:
        self._push_in_flight = False
        try:
            result = future.result().results[0]
        except Exception as error:  # noqa: BLE001 - a failed call is logged, learning goes on
            self.get_logger().error(f"mask push failed: {error}")
            return
        self._pushes += 1
        ms = 1000.0 * self._train_seconds / max(self._trained, 1)
        if result.successful:
            self.get_logger().info(f"mask pushed to {self._settings['target_node']} (accepted) after "
                                   f"{self._trained} training frames ({ms:.1f} ms each): {np.round(weights, 3).tolist()}")
        else:
            self.get_logger().warning(f"mask push rejected by {self._settings['target_node']}: {result.reason}")

    def destroy_node(self) -> None:
        try:
            final_log(self, "info", self.save())
        except (OSError, ValueError) as error:
            final_log(self, "error", f"population not saved: {error}")
        final_log(self, "info", f"{self._frames} frames with ground truth, {self._trained} trained, "
                                f"{self._dropped} without ground truth")
        super().destroy_node()


def main(argv=None) -> int:
    return run(LearnerNode, argv, name=NAME)


if __name__ == "__main__":
    sys.exit(main())
