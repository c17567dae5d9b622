"""``salience-ros run``: replay -> camera -> seqslam as separate processes over DDS, recorded and scored."""
from __future__ import annotations

import os
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.evaluation import Summary, correct_by_distance, precision_recall
from .dds import apply_localhost_environment, localhost_environment
from ..io.bags import BagError, open_bag, write_bag
from ..io.ground_truth import FramePositions, frame_positions
from .processes import NodeProcess, child_environment, python_module
from ..io.share import config_dir

IMAGE_TOPIC = "/camera/image_raw"
RECORDED = {"/place_match": "geometry_msgs/msg/PointStamped",
            "/place_match/candidates": "geometry_msgs/msg/PointStamped",
            "/salience/mask": "std_msgs/msg/Float32MultiArray"}


class RunError(RuntimeError):
    """The graph could not be run (a node did not start, a bag cannot be replayed)."""


@dataclass
class Recording:
    """Raw messages received over DDS: (topic, msgtype, receive time ns, bytes), in arrival order."""

    messages: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def add(self, topic: str, raw: bytes) -> None:
        with self.lock:
            self.messages.append((topic, RECORDED[topic], time.time_ns(), bytes(raw)))
            self.counts[topic] = self.counts.get(topic, 0) + 1

    def count(self, topic: str) -> int:
        with self.lock:
            return self.counts.get(topic, 0)


@dataclass
class GraphResult:
    """Candidates per query frame and the figures, when the bag carried ground truth."""

    queries: int
    received: int
    accepted: int
    matches: np.ndarray
    scores: np.ndarray
    query_stamps: np.ndarray
    summary: Summary | None
    curve: object | None
    output_bag: Path
    tolerance_m: float
    frames: int = 0
    replay_seconds: float = 0.0


def image_frames(bag) -> tuple[int, list[str]]:
    """Frames on the image topic and the mcap files without a valid footer, by name (of a
    recording cut short, its complete frames are counted, as the replay plays them)."""
    with open_bag(bag, recover=True) as reader:
        if IMAGE_TOPIC not in reader.topics:
            raise BagError(bag, f"no {IMAGE_TOPIC} topic")
        return reader.topics[IMAGE_TOPIC].count, [path.name for path, _ in reader.salvaged_files]


def reference_frames_of(bag) -> int | None:
    """The first frame index of the second traverse, from a demo bag's metadata (None if absent)."""
    from ..io.image_bags import traverse_info
    try:
        first = traverse_info(bag)["traverse_first_index"]
    except (OSError, KeyError, ValueError):
        return None
    return first[1] if len(first) > 1 else None


def _domain_id() -> int:
    text = os.environ.get("ROS_DOMAIN_ID", "")
    return int(text) if text.isdigit() and 0 <= int(text) <= 101 else os.getpid() % 90 + 1


def _echo(name: str, line: str) -> None:
    if any(key in line for key in ("[WARN]", "[ERROR]", "ready:", "done:", "Traceback", "mask pushed", "mask push")):
        print(f"  [{name}] {line}", file=sys.stderr, flush=True)


def run_graph(*, bag: Path, reference_bag: Path | None, reference_frames: int | None, params_files: list[Path],
              rate: float, out_dir: Path, tolerance_m: float, overrides: list[str] = (),
              learn_period: float = 0.0, progress: bool = True) -> GraphResult:
    """Run the nodes over DDS on ``bag`` (after ``reference_bag``), record and evaluate.

    ``learn_period`` > 0 also starts the learner node, pushing its mask every that many seconds.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    bags = ([reference_bag] if reference_bag else []) + [bag]
    frames_of = {path: image_frames(path) for path in bags}  # path -> (images, files cut short)
    if reference_bag:
        reference_frames = frames_of[reference_bag][0]
    elif reference_frames is None:
        reference_frames = reference_frames_of(bag)
        if reference_frames is None:
            raise RunError(f"{bag}: say where the reference pass ends (--reference-frames N or --reference-bag)")
    total_images = sum(images for images, _ in frames_of.values())
    queries = total_images - reference_frames
    if queries <= 0:
        raise RunError(f"{bag}: {total_images} frames, all in the reference pass: nothing to match")

    out_dir.mkdir(parents=True, exist_ok=True)
    output_bag = out_dir / "place_match"
    if output_bag.exists():
        raise RunError(f"{output_bag} exists: choose another --out")
    domain = _domain_id()
    env = child_environment(localhost_environment(domain))
    apply_localhost_environment(domain)
    config = config_dir()
    params = [a for p in params_files for a in ("--params-file", str(p))]
    extra = [a for o in overrides for a in ("-p", o)]
    print(f"graph on ROS domain {domain}, Fast DDS profile {env['FASTRTPS_DEFAULT_PROFILES_FILE']}", flush=True)

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    recording = Recording()
    nodes: list[NodeProcess] = []
    executor = None
    try:
        recorder = Node("salience_recorder", context=context)
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        from geometry_msgs.msg import PointStamped, PoseStamped
        from std_msgs.msg import Float32MultiArray
        for topic, qos, kind in (("/place_match", reliable, PointStamped),
                                 ("/place_match/candidates", reliable, PointStamped),
                                 ("/salience/mask", latched, Float32MultiArray)):
            recorder.create_subscription(kind, topic, lambda raw, t=topic: recording.add(t, raw), qos, raw=True)
        if learn_period > 0:
            # The learner needs the ground truth over DDS; the replay waits for a subscriber on
            # every topic it plays, so the recorder is one too (the scores read it from the bag).
            recorder.create_subscription(PoseStamped, "/ground_truth/pose", lambda raw: None, reliable, raw=True)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(recorder)
        threading.Thread(target=executor.spin, name="recorder", daemon=True).start()

        seqslam = NodeProcess("seqslam", python_module(
            "salience_ros.nodes.seqslam_node", "--params-file", str(config / "seqslam_node.yaml"), *params,
            "-p", f"reference_frames:={reference_frames}", "-p", "use_sim_time:=true", *extra), env=env, echo=_echo)
        nodes.append(seqslam)
        camera = NodeProcess("camera", python_module(
            "salience_ros.nodes.camera_node", "--params-file", str(config / "camera_node.yaml"), *params,
            "-p", "use_sim_time:=true"), env=env, echo=_echo)
        nodes.append(camera)
        if learn_period > 0:
            nodes.append(NodeProcess("learner", python_module(
                "salience_ros.nodes.learner_node", "--params-file", str(config / "learner_node.yaml"), *params,
                "-p", f"reference_frames:={reference_frames}", "-p", f"match_tolerance_m:={float(tolerance_m)}",
                "-p", f"update_period:={float(learn_period)}", "-p", "use_sim_time:=true"), env=env, echo=_echo))
        for node in nodes:
            if not node.wait_for(r"ready:", timeout=60.0):
                raise RunError(f"{node.name} node did not start:\n{node.tail()}")
        deadline = time.monotonic() + 30.0
        while recorder.count_publishers("/place_match/candidates") == 0 and time.monotonic() < deadline:
            time.sleep(0.05)

        replay_start = time.monotonic()
        for path in bags:
            # Without the learner only the images (and /clock) are played: half the messages.
            topics = [] if learn_period > 0 else ["-p", f"topics:=['{IMAGE_TOPIC}']"]
            replay = NodeProcess("replay", python_module(
                "salience_ros.nodes.replay_node", "-p", f"bag_path:={path}", "-p", f"rate:={float(rate)}",
                "-p", "wait_for_subscribers:=30.0", "-p", "publish_clock:=true", *topics), env=env, echo=_echo)
            nodes.append(replay)
            _follow(replay, recording, queries, label=Path(path).name, progress=progress)
            damaged = frames_of[path][1]
            if replay.process.returncode == 2 and damaged:  # replayed up to the cut, then said so
                print(f"  {Path(path).name}: {', '.join(damaged)} cut short (no valid mcap footer): its complete "
                      "frames were replayed, the rest of the recording is lost", file=sys.stderr, flush=True)
            elif replay.process.returncode != 0:
                raise RunError(f"replay of {path} failed (exit {replay.process.returncode}):\n{replay.tail()}")
        _drain(recording, queries)
        replay_seconds = time.monotonic() - replay_start
    finally:
        for node in reversed(nodes):
            if node.running():
                node.stop()
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown(context=context)

    write_bag(output_bag, sorted(recording.messages, key=lambda m: m[2]))
    result = _evaluate(recording, bags, reference_frames, queries, output_bag, tolerance_m)
    result.frames, result.replay_seconds = total_images, replay_seconds
    return result


def _follow(replay: NodeProcess, recording: Recording, queries: int, *, label: str, progress: bool) -> None:
    last = 0.0
    while replay.running():
        time.sleep(0.1)
        if progress and time.monotonic() - last >= 1.0:
            last = time.monotonic()
            played = next((line.split("progress: ", 1)[1].split(",")[0] for line in reversed(replay.lines)
                           if "progress: " in line), "starting")
            print(f"  {label}: {played}; {recording.count('/place_match/candidates')}/{queries} query frames "
                  f"matched, {recording.count('/place_match')} accepted", file=sys.stderr, flush=True)
    replay.process.wait()


def _drain(recording: Recording, queries: int, *, idle: float = 5.0) -> None:
    """Wait until every query frame's candidate arrived, or none came for ``idle`` seconds."""
    seen, since = -1, time.monotonic()
    while recording.count("/place_match/candidates") < queries:
        count = recording.count("/place_match/candidates")
        if count != seen:
            seen, since = count, time.monotonic()
        elif time.monotonic() - since > idle:
            break
        time.sleep(0.05)


def count_positives(reference: np.ndarray, queries: np.ndarray, *, tolerance_m: float) -> int:
    """Query positions with some reference position within ``tolerance_m`` metres (NaN never counts)."""
    count = 0
    for start in range(0, queries.shape[0], 512):
        block = queries[start:start + 512]
        distance = np.linalg.norm(block[:, None, :] - reference[None, :, :], axis=2)
        count += int(np.sum(np.nanmin(np.where(np.isfinite(distance), distance, np.inf), axis=1) <= tolerance_m))
    return count


def _decode(recording: Recording, topic: str):
    from geometry_msgs.msg import PointStamped
    from rclpy.serialization import deserialize_message
    return [deserialize_message(raw, PointStamped) for t, _, _, raw in recording.messages if t == topic]


def _evaluate(recording, bags, reference_frames, queries, output_bag, tolerance_m) -> GraphResult:
    candidates = _decode(recording, "/place_match/candidates")
    matches = np.array([int(c.point.x) for c in candidates], dtype=np.int64)
    scores = np.array([c.point.y for c in candidates], dtype=np.float64)
    stamps = np.array([c.header.stamp.sec * 1_000_000_000 + c.header.stamp.nanosec for c in candidates], np.int64)
    accepted = recording.count("/place_match")
    positions = [frame_positions(b) for b in bags]
    frames = FramePositions(np.concatenate([p.stamps_ns for p in positions]),
                            np.concatenate([p.positions for p in positions]))
    summary = curve = None
    if np.isfinite(frames.positions[:, :2]).any() and matches.size:
        reference = frames.positions[:reference_frames]
        query_stamps = frames.stamps_ns[reference_frames:]
        query_positions = frames.positions[reference_frames:]
        index_of = {int(s): k for k, s in enumerate(query_stamps)}
        where = np.array([index_of.get(int(s), -1) for s in stamps])
        known = (where >= 0) & (matches < reference.shape[0])
        matched_xy = np.full((matches.size, 3), np.nan)
        matched_xy[known] = reference[matches[known]]
        query_xy = np.full((matches.size, 3), np.nan)
        query_xy[where >= 0] = query_positions[where[where >= 0]]
        correct = correct_by_distance(matched_xy[:, :2], query_xy[:, :2], tolerance_m=tolerance_m)
        positives = max(int(count_positives(reference[:, :2], query_positions[:, :2], tolerance_m=tolerance_m)), 1)
        curve = precision_recall(scores, correct, positives=positives)
        summary = Summary.from_curve(curve, correct, positives=positives)
    return GraphResult(queries, matches.size, accepted, matches, scores, stamps, summary, curve, output_bag,
                       tolerance_m)
