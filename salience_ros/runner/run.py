"""``salience-ros run``: replay -> camera -> seqslam (-> learner) as separate processes over DDS, recorded and scored.

:func:`run_graph` in steps: :func:`plan_run` (frames per bag, where the reference pass ends),
start the recorder and the nodes of :mod:`.graph` (:func:`start_nodes`), wait until the ROS
graph shows them with their endpoints, replay each bag while following the candidates on
``/place_match/candidates`` (:func:`replay_bag`), wait for the last ones (:func:`drain`), stop
every process, write the recording and score it (:func:`score`).
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.evaluation import PrecisionRecall, Summary, evaluate_by_position
from ..io.bags import BagError, open_bag, write_bag
from ..io.ground_truth import frame_positions
from ..io.share import config_dir
from . import graph
from .dds import apply_localhost_environment, localhost_environment, validate_domain_id
from .recorder import GraphError, Recorder, Recording
from .supervisor import ManagedProcess, ProcessManager, child_environment, python_module, stopping_on_signals

#: Seconds the replay waits for its subscribers; the pipeline nodes get as long to come up.
NODE_START_TIMEOUT = 60.0


class RunError(RuntimeError):
    """The graph could not be run (a node did not start, a bag cannot be replayed)."""


@dataclass(frozen=True)
class BagFrames:
    """One bag to replay: its image frames, the mcap files cut short (by name), its time span (ns)."""

    path: Path
    images: int
    cut_short: list[str]
    start_ns: int
    duration_ns: int


@dataclass(frozen=True)
class RunPlan:
    """The bags in replay order, the frames of the reference pass and the query frames after it."""

    bags: list[BagFrames]
    reference_frames: int
    queries: int

    @property
    def frames(self) -> int:
        return sum(b.images for b in self.bags)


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
    curve: PrecisionRecall | None
    output_bag: Path
    tolerance_m: float
    frames: int = 0
    replay_seconds: float = 0.0


def image_frames(bag) -> BagFrames:
    """Frames on the image topic of ``bag`` (of a recording cut short, its complete frames, as the
    replay plays them) and its mcap files without a valid footer."""
    with open_bag(bag, recover=True) as reader:
        if graph.IMAGE_TOPIC not in reader.topics:
            raise BagError(bag, f"no {graph.IMAGE_TOPIC} topic")
        return BagFrames(Path(bag), reader.topics[graph.IMAGE_TOPIC].count,
                         [path.name for path, _ in reader.salvaged_files], int(reader.start_ns),
                         int(reader.duration_ns))


def reference_frames_of(bag) -> int | None:
    """The first frame index of the second traverse, from a demo bag's metadata (None if absent)."""
    from ..io.image_bags import traverse_info
    try:
        first = traverse_info(bag)["traverse_first_index"]
    except (OSError, KeyError, ValueError):
        return None
    return first[1] if len(first) > 1 else None


def plan_run(bag: Path, reference_bag: Path | None, reference_frames: int | None) -> RunPlan:
    """Open the bags once: frames of each, where the reference pass ends. Raises RunError when it cannot tell."""
    bags = [image_frames(path) for path in ([reference_bag] if reference_bag else []) + [bag]]
    if reference_bag:
        reference_frames = bags[0].images
    elif reference_frames is None:
        reference_frames = reference_frames_of(bag)
        if reference_frames is None:
            raise RunError(f"{bag}: say where the reference pass ends (--reference-frames N or --reference-bag)")
    if reference_frames < 0:
        raise RunError(f"reference frames must be >= 0, got {reference_frames}")
    total = sum(b.images for b in bags)
    if total - reference_frames <= 0:
        raise RunError(f"{bag}: {total} frames, all in the reference pass: nothing to match")
    return RunPlan(bags, reference_frames, total - reference_frames)


def _domain_id() -> int:
    """``ROS_DOMAIN_ID`` when it is a valid id, else one from this process's id."""
    try:
        return validate_domain_id(os.environ.get("ROS_DOMAIN_ID", ""))
    except ValueError:
        return os.getpid() % 90 + 1


def _echo(name: str, line: str) -> None:
    if any(key in line for key in ("[WARN]", "[ERROR]", "ready:", "done:", "Traceback", "mask pushed", "mask push")):
        print(f"  [{name}] {line}", file=sys.stderr, flush=True)


def start_nodes(processes: ProcessManager, plan: RunPlan, *, learn_period: float, tolerance_m: float,
                params_files: list[Path], overrides: list[str]) -> dict[str, ManagedProcess]:
    """Start the pipeline nodes of :func:`graph.pipeline` with this run's parameters: node name -> process."""
    per_run = {
        graph.SEQSLAM.name: {"reference_frames": plan.reference_frames},
        graph.CAMERA.name: {},
        graph.LEARNER.name: {"reference_frames": plan.reference_frames, "match_tolerance_m": float(tolerance_m),
                             "update_period": float(learn_period)},
    }
    started = {}
    for node in graph.pipeline(learn=learn_period > 0):
        arguments = graph.ros_arguments(node, config=config_dir(), values=per_run[node.name],
                                        params_files=params_files,
                                        overrides=overrides if node is graph.SEQSLAM else ())
        started[node.name] = processes.start(python_module(node.module, *arguments), name=node.label)
    return started


def replay_bag(processes: ProcessManager, recorder: Recorder, bag: BagFrames, *, rate: float, learn: bool,
               queries: int, progress: bool) -> None:
    """Play ``bag`` with the replay node, printing progress once a second; raises RunError if it fails."""
    # Without the learner only the images (and /clock) are played: half the messages.
    values = {"bag_path": bag.path, "rate": float(rate)} | ({} if learn else {"topics": [graph.IMAGE_TOPIC]})
    recorder.recording.clock_ns = None
    replay = processes.start(python_module(graph.REPLAY.module, *graph.ros_arguments(
        graph.REPLAY, config=config_dir(), values=values)), name=graph.REPLAY.label)
    replay.ready = True
    _follow(replay, recorder.recording, bag, queries, progress=progress)
    code = replay.wait(timeout=None)
    if code == 2 and bag.cut_short:  # replayed up to the cut, then said so
        print(f"  {bag.path.name}: {', '.join(bag.cut_short)} cut short (no valid mcap footer): its complete "
              "frames were replayed, the rest of the recording is lost", file=sys.stderr, flush=True)
    elif code != 0:
        raise RunError(f"replay of {bag.path} failed (exit {code}):\n{replay.tail()}")


def _follow(replay: ManagedProcess, recording: Recording, bag: BagFrames, queries: int, *, progress: bool) -> None:
    """While the replay runs: bag time from ``/clock``, candidates and matches received."""
    last = 0.0
    while replay.running():
        time.sleep(0.1)
        if progress and time.monotonic() - last >= 1.0:
            last = time.monotonic()
            clock = recording.clock_ns
            played = ("starting" if clock is None else
                      f"bag time {(clock - bag.start_ns) / 1e9:.1f}/{bag.duration_ns / 1e9:.1f} s")
            print(f"  {bag.path.name}: {played}; {recording.count(graph.CANDIDATES_TOPIC)}/{queries} query frames "
                  f"matched, {recording.count(graph.MATCH_TOPIC)} accepted", file=sys.stderr, flush=True)


def drain(recording: Recording, queries: int, *, idle: float = 5.0) -> None:
    """Wait until every query frame's candidate arrived, or none came for ``idle`` seconds."""
    seen, since = -1, time.monotonic()
    while recording.count(graph.CANDIDATES_TOPIC) < queries:
        count = recording.count(graph.CANDIDATES_TOPIC)
        if count != seen:
            seen, since = count, time.monotonic()
        elif time.monotonic() - since > idle:
            break
        time.sleep(0.05)


def run_graph(*, bag: Path, reference_bag: Path | None, reference_frames: int | None, params_files: list[Path],
              rate: float, out_dir: Path, tolerance_m: float, overrides: list[str] = (),
              learn_period: float = 0.0, progress: bool = True) -> GraphResult:
    """Run the nodes over DDS on ``bag`` (after ``reference_bag``), record and evaluate.

    ``learn_period`` > 0 also starts the learner node, pushing its mask every that many seconds.
    Raises RunError when a node does not start or a replay fails.
    """
    plan = plan_run(bag, reference_bag, reference_frames)
    out_dir.mkdir(parents=True, exist_ok=True)
    output_bag = out_dir / "place_match"
    if output_bag.exists():
        raise RunError(f"{output_bag} exists: choose another --out")
    domain = _domain_id()
    env = child_environment(localhost_environment(domain))
    apply_localhost_environment(domain)
    print(f"graph on ROS domain {domain}, Fast DDS profile {env['FASTRTPS_DEFAULT_PROFILES_FILE']}", flush=True)

    learn = learn_period > 0
    with stopping_on_signals():
        recorder = Recorder(domain_id=domain, ground_truth=learn)
        processes = ProcessManager(env=env, echo=_echo)
        try:
            nodes = start_nodes(processes, plan, learn_period=learn_period, tolerance_m=tolerance_m,
                                params_files=list(params_files), overrides=list(overrides))
            try:
                recorder.wait_for_nodes(graph.pipeline(learn=learn), nodes, timeout=NODE_START_TIMEOUT)
            except GraphError as error:
                raise RunError(str(error)) from None
            replay_start = time.monotonic()
            for frames in plan.bags:
                replay_bag(processes, recorder, frames, rate=rate, learn=learn, queries=plan.queries,
                           progress=progress)
            drain(recorder.recording, plan.queries)
            replay_seconds = time.monotonic() - replay_start
        finally:
            processes.stop_all(timeout=10.0)
            recorder.close()

    recording = recorder.recording
    write_bag(output_bag, sorted(recording.messages, key=lambda m: m[2]))
    result = score(recording, plan, output_bag=output_bag, tolerance_m=tolerance_m)
    result.replay_seconds = replay_seconds
    return result


def score(recording: Recording, plan: RunPlan, *, output_bag: Path, tolerance_m: float) -> GraphResult:
    """The run's candidates against the bags' ground truth (:func:`evaluate_by_position`)."""
    from geometry_msgs.msg import PointStamped

    candidates = recording.decoded(graph.CANDIDATES_TOPIC, PointStamped)
    matches = np.array([int(c.point.x) for c in candidates], dtype=np.int64)
    scores = np.array([c.point.y for c in candidates], dtype=np.float64)
    stamps = np.array([c.header.stamp.sec * 1_000_000_000 + c.header.stamp.nanosec for c in candidates], np.int64)
    positions = [frame_positions(b.path) for b in plan.bags]
    scored = evaluate_by_position(matches=matches, scores=scores, query_stamps_ns=stamps,
                                  frame_stamps_ns=np.concatenate([p.stamps_ns for p in positions]),
                                  frame_positions=np.concatenate([p.positions for p in positions]),
                                  reference_frames=plan.reference_frames, tolerance_m=tolerance_m)
    summary, curve = scored if scored is not None else (None, None)
    return GraphResult(plan.queries, matches.size, recording.count(graph.MATCH_TOPIC), matches, scores, stamps,
                       summary, curve, output_bag, tolerance_m, frames=plan.frames)
