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
``salience-ros run``.

Replay -> camera -> seqslam (-> learner) as separate processes over DDS, recorded and scored.

:func:`run_graph` in steps: :func:`plan_run` checks every argument, bag, parameter file and the
output folder before anything starts (:mod:`.checks`; a mistake is :class:`RunRefused`, one
line), :func:`choose_domain` takes the run's ROS domain (``ROS_DOMAIN_ID``, else the
checkout's: another shell attaches to it, :func:`attach_lines`) unless another run is on it,
the recorder starts (streaming what it receives into ``OUT/place_match``) and refuses a domain
where other nodes already are; then the nodes of :mod:`.graph` start (:func:`start_nodes`), the
runner waits until the ROS graph shows them with their endpoints, replays each bag while
following the candidates on ``/place_match/candidates`` (:func:`replay_bag`), waits for the last
ones (:func:`drain`), stops every process (seqslam_node saves its templates to
``OUT/templates.npz``), finalises the recording and scores it (:mod:`.results`). SIGINT,
SIGTERM and SIGHUP (:func:`~.supervisor.interruptible`) stop the same way at the next safe
point; the result then covers the frames answered so far. With ``keep_alive`` the run is scored
when the bags are done and the nodes stay up until such a signal, its normal end. The nodes'
warnings, errors, readiness and mask-update lines are shown; ``SALIENCE_ROS_DEBUG_ECHO=1`` shows
all their lines.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
import os
from pathlib import Path
import shutil
import sys
import time

from . import graph
from .checks import (
    BagFrames,
    check_bag,
    check_number,
    check_output_file,
    check_output_folder,
    check_run_parameters,
    RunArgumentError,
)
from .dds import (
    apply_localhost_environment,
    DOMAIN_ID_MAX,
    DomainBusyError,
    localhost_environment,
    lock_holder,
    lock_run_domain,
    unlock_run_domain,
)
from .domains import attach_lines, command_domain, DOMAIN_SOURCES
from .folders import make_output_folder, remove_if_empty
from .recorder import GraphError, NodeExited, Recorder, Recording
from .results import graph_result, GraphResult
from .supervisor import (
    child_environment,
    Interrupted,
    Interruption,
    ManagedProcess,
    ProcessManager,
    python_module,
)
from ..io.parameters import check_supervision
from ..io.share import config_dir

#: Seconds the replay waits for its subscribers; the pipeline nodes get as long to come up.
NODE_START_TIMEOUT = 60.0
#: Seconds the recorder watches an exported domain for other nodes before the graph starts.
DISCOVERY_SETTLE = 1.5


class RunError(RuntimeError):
    """The graph could not be run (a node crashed at start, a replay failed): exit 1."""


class RunRefused(RunError):
    """
    A mistake found before the work started: one line, exit 2, nothing left behind.

    An argument, a file, a busy domain, a parameter a node refused.
    """


@dataclass(frozen=True)
class RunPlan:
    """
    The bags, the reference and query frames, and the parameters of a run, as checked.

    The bags in replay order, the frames of the reference pass and the query frames after it; the
    parameters: params files, ``-p`` overrides, seqslam_node's values in force.
    """

    bags: list[BagFrames]
    reference_frames: int
    queries: int
    params_files: list[Path] = field(default_factory=list)
    overrides: list[str] = field(default_factory=list)
    seqslam: dict = field(default_factory=dict)
    supervision: str = 'ground_truth'  #: the learner's: ground_truth or loop_closure

    @property
    def frames(self) -> int:
        return sum(b.images for b in self.bags)

    @property
    def map_mode(self) -> bool:
        """Return whether seqslam_node maps: every frame matched against the map, then stored."""
        return self.seqslam.get('mode') == 'map'

    @property
    def candidates(self) -> int:
        """Return the candidates seqslam_node publishes: one a query frame (map mode: a frame)."""
        if not self.map_mode:
            return self.queries
        return max(0, self.frames - int(self.seqslam.get('exclude_recent', 0)) - 1)


def plan_run(
    *,
    bag: Path,
    reference_bag: Path | None,
    reference_frames: int | None,
    rate: float = 1.0,
    tolerance_m: float = 0.0,
    learn_period: float = 0.0,
    params_files=(),
    overrides=(),
    out_dir: Path | None = None,
    json_path: Path | None = None,
    supervision: str = 'ground-truth',
) -> RunPlan:
    """
    Check every argument and file of a run, open the bags once.

    ``json_path``: the ``--json`` file; ``supervision``: the learner's (``--supervision``:
    ground-truth or loop-closure, which needs no ground truth in the bag). Raises RunRefused
    naming the mistake.
    """
    try:
        check_number('--rate', rate, strict=True)
        check_number('--tolerance-m', tolerance_m)
        check_number('--learn', learn_period)
        if reference_frames is not None and reference_frames < 0:
            raise RunArgumentError(f'--reference-frames must be >= 0, got {reference_frames}')
        if out_dir is not None:
            check_output_folder(out_dir)
        if json_path is not None:
            check_output_file(json_path, what='--json', out=out_dir)
        try:
            check_supervision(supervision)
        except ValueError as error:
            raise RunArgumentError(str(error)) from None
        learn = learn_period > 0
        if supervision == 'loop-closure' and not learn:
            raise RunArgumentError(
                '--supervision loop-closure: supervises the learner; give --learn SECONDS too'
            )
        needs_truth = learn and supervision == 'ground-truth'
        topics = (graph.IMAGE_TOPIC,) + ((graph.GROUND_TRUTH_TOPIC,) if needs_truth else ())
        bags = []
        for option, path in ([('--reference-bag', reference_bag)] if reference_bag else []) + [
            ('--bag', bag)
        ]:
            bags.append(check_bag(option, Path(path), topics=topics))
        if reference_bag:
            if reference_frames is not None and reference_frames != bags[0].images:
                raise RunArgumentError(
                    f'--reference-frames {reference_frames}: --reference-bag {reference_bag} has '
                    f'{bags[0].images} frames (give one of them)'
                )
            reference_frames = bags[0].images
        elif reference_frames is None:
            from ..io.image_bags import second_traverse_start

            reference_frames = second_traverse_start(bag)
            if reference_frames is None:
                raise RunArgumentError(
                    f'--bag {bag}: say where the reference pass ends (--reference-frames N or '
                    '--reference-bag)'
                )
        total = sum(b.images for b in bags)
        if total - reference_frames <= 0:
            raise RunArgumentError(
                f'--reference-frames {reference_frames}: {bag} has {total} frames, all in the '
                'reference pass: nothing to match'
            )
        seqslam = check_run_parameters(
            [Path(p) for p in params_files],
            list(overrides),
            [node.name for node in graph.pipeline(learn=learn)],
        )
    except RunArgumentError as error:
        raise RunRefused(str(error)) from None
    return RunPlan(
        bags,
        reference_frames,
        total - reference_frames,
        [Path(p) for p in params_files],
        list(overrides),
        seqslam,
        supervision.replace('-', '_'),
    )


def choose_domain() -> tuple[int, str]:
    """
    Return this run's ROS domain, locked for its graph, and where it came from.

    :func:`~.dds.command_domain`: ``ROS_DOMAIN_ID``, else the checkout's; refused when another
    ``salience-ros run`` is on it.
    """
    try:
        domain, source = command_domain()
    except (ValueError, RuntimeError, OSError) as error:  # a bad ROS_DOMAIN_ID, no id left
        raise RunRefused(str(error)) from None
    try:
        return lock_run_domain(domain), source
    except DomainBusyError:
        holder = lock_holder(domain, 'run')
        raise RunRefused(
            f'ROS domain {domain} ({DOMAIN_SOURCES[source]}) is in use by another salience-ros run'
            f'{f" (pid {holder})" if holder else ""}: attach to it, stop it first (Ctrl-C in its '
            f'shell), or give this run a domain of its own: ROS_DOMAIN_ID=N (0..{DOMAIN_ID_MAX})'
        ) from None


#: A node's output line holding one of these is shown (warnings, errors, readiness, the learner's
#: summary, a crash's first line).
ECHOED = (
    '[WARN]',
    '[ERROR]',
    'ready:',
    'done:',
    'frames taken (',
    'mask pushed',
    'mask push',
    'mask updated',
    'Traceback',
    'Exception',
    'terminate called',
    'Fatal Python error',
)


def _echo(name: str, line: str) -> None:
    if os.environ.get('SALIENCE_ROS_DEBUG_ECHO') or any(key in line for key in ECHOED):
        print(f'  [{name}] {line}', file=sys.stderr, flush=True)


def start_nodes(
    processes: ProcessManager,
    plan: RunPlan,
    *,
    learn_period: float,
    tolerance_m: float,
    templates: Path,
    rate: float,
) -> dict[str, ManagedProcess]:
    """
    Start the pipeline nodes of :func:`graph.pipeline` with this run's parameters.

    Returns node name -> process.
    """
    per_run = {
        graph.SEQSLAM.name: {
            'reference_frames': plan.reference_frames,
            'map_path': str(templates),
        },
        graph.CAMERA.name: {'input_depth': max(b.queue_depth(rate) for b in plan.bags)},
        graph.LEARNER.name: {
            'reference_frames': plan.reference_frames,
            'match_tolerance_m': float(tolerance_m),
            'update_period': float(learn_period),
            'supervision': plan.supervision,
        },
    }
    started = {}
    for node in graph.pipeline(learn=learn_period > 0, supervision=plan.supervision):
        values = per_run[node.name] | graph.run_values(node)
        arguments = graph.ros_arguments(
            node,
            config=config_dir(),
            values=values,
            params_files=plan.params_files,
            overrides=plan.overrides if node is graph.SEQSLAM else (),
        )
        started[node.name] = processes.start(
            python_module(node.module, *arguments), name=node.label
        )
    return started


def replay_bag(
    processes: ProcessManager,
    recorder: Recorder,
    bag: BagFrames,
    *,
    rate: float,
    learn: bool,
    queries: int,
    progress: bool,
    interruption: Interruption,
) -> None:
    """
    Play ``bag`` with the replay node, printing progress once a second.

    Raises RunError if it fails, Interrupted on a stop signal (the replay is stopped by whoever
    stops ``processes``).
    """
    # Without the learner only the images, the poses (seqslam's template poses) and /clock are
    # played.
    played = [graph.IMAGE_TOPIC] + [t for t in (graph.GROUND_TRUTH_TOPIC,) if t in bag.topics]
    values = {'bag_path': bag.path, 'rate': float(rate), 'qos_depth': bag.queue_depth(rate)} | (
        {} if learn else {'topics': played}
    )
    recorder.recording.clock_ns = None
    replay = processes.start(
        python_module(
            graph.REPLAY.module,
            *graph.ros_arguments(graph.REPLAY, config=config_dir(), values=values),
        ),
        name=graph.REPLAY.label,
    )
    _follow(replay, recorder.recording, bag, queries, progress=progress, interruption=interruption)
    code = replay.wait(timeout=None)
    if code == 2 and bag.cut_short:  # replayed up to the cut, then said so
        print(
            f'  {bag.path.name}: {", ".join(bag.cut_short)} cut short (no valid mcap footer): its '
            'complete '
            'frames were replayed, the rest of the recording is lost',
            file=sys.stderr,
            flush=True,
        )
    elif code != 0:
        raise RunError(f'replay of {bag.path} failed (exit {code}):\n{replay.tail()}')


def _follow(
    replay: ManagedProcess,
    recording: Recording,
    bag: BagFrames,
    queries: int,
    *,
    progress: bool,
    interruption: Interruption,
) -> None:
    """While the replay runs: bag time from ``/clock``, candidates and matches received."""
    last = 0.0
    while replay.running():
        interruption.check()
        time.sleep(0.1)
        # up once it logged (rclpy is initialised, a SIGINT stops it cleanly); before, stop() sends
        # SIGTERM
        replay.ready = replay.ready or any('opened bag' in line for line in replay.lines)
        if progress and time.monotonic() - last >= 1.0:
            last = time.monotonic()
            clock = recording.clock_ns
            played = (
                'starting'
                if clock is None
                else f'bag time {(clock - bag.start_ns) / 1e9:.1f}/{bag.duration_ns / 1e9:.1f} s'
            )
            print(
                f'  {bag.path.name}: {played}; '
                f'{recording.count(graph.CANDIDATES_TOPIC)}/{queries} query frames '
                f'matched, {recording.count(graph.MATCH_TOPIC)} accepted',
                file=sys.stderr,
                flush=True,
            )


def drain(
    recording: Recording,
    queries: int,
    *,
    idle: float = 5.0,
    interruption: Interruption | None = None,
) -> None:
    """Wait until every query frame's candidate arrived, or none came for ``idle`` seconds."""
    seen, since = -1, time.monotonic()
    while recording.count(graph.CANDIDATES_TOPIC) < queries:
        if interruption is not None:
            interruption.check()
        count = recording.count(graph.CANDIDATES_TOPIC)
        if count != seen:
            seen, since = count, time.monotonic()
        elif time.monotonic() - since > idle:
            break
        time.sleep(0.05)


def run_graph(
    plan: RunPlan,
    *,
    rate: float,
    out_dir: Path,
    tolerance_m: float,
    learn_period: float = 0.0,
    progress: bool = True,
    interruption: Interruption | None = None,
    unique_out: bool = False,
    keep_alive: Callable[[GraphResult], None] | None = None,
) -> GraphResult:
    """
    Run the nodes over DDS on ``plan``'s bags, record and evaluate.

    ``learn_period`` > 0 also starts the learner node, pushing its mask every that many seconds.
    Raises RunRefused (a busy domain, a parameter a node refused at start; nothing left behind)
    or RunError (a node crashed, a replay failed). A stop signal recorded in ``interruption``
    ends the run early: the nodes are stopped, the recording finalised, the result covers what
    was answered (``GraphResult.interrupted`` names the signal).

    ``keep_alive``: once the bags are played and answered, the result (scored on the templates
    seqslam_node saves on ``~/save_map``) is handed to ``keep_alive`` and the nodes stay up, still
    recording, until a stop signal; that ends the run normally (``interrupted`` stays empty).
    """
    interruption = interruption if interruption is not None else Interruption()
    domain, source = choose_domain()
    try:
        try:
            out_dir, created = make_output_folder(out_dir, unique=unique_out)
        except RunArgumentError as error:
            raise RunRefused(str(error)) from None
        try:
            return _run_on_domain(
                plan, domain, source, rate=rate, out_dir=out_dir, tolerance_m=tolerance_m,
                learn_period=learn_period, progress=progress, interruption=interruption,
                keep_alive=keep_alive,
            )
        finally:
            remove_if_empty(created, out_dir)
    finally:
        unlock_run_domain(domain)


def _run_on_domain(
    plan: RunPlan,
    domain: int,
    source: str,
    *,
    rate: float,
    out_dir: Path,
    tolerance_m: float,
    learn_period: float,
    progress: bool,
    interruption: Interruption,
    keep_alive: Callable[[GraphResult], None] | None,
) -> GraphResult:
    env = child_environment(localhost_environment(domain))
    apply_localhost_environment(domain)
    print(
        f'graph on ROS domain {domain} ({DOMAIN_SOURCES[source]}), Fast DDS profile '
        f'{env["FASTRTPS_DEFAULT_PROFILES_FILE"]}',
        flush=True,
    )
    learn = learn_period > 0
    output_bag, templates = out_dir / 'place_match', out_dir / 'templates.npz'
    try:
        recorder = Recorder(domain_id=domain, output_bag=output_bag, record=False)
    except Exception as error:  # noqa: BLE001 - rclpy refused to start: one line, not a traceback
        raise RunError(
            f'cannot start the recorder on ROS domain {domain}: {" ".join(str(error).split())}'
        ) from None
    processes = ProcessManager(env=env, echo=_echo)
    replay_seconds, kept, refused = 0.0, None, None
    try:
        others = recorder.other_nodes(settle=DISCOVERY_SETTLE, check=interruption.check)
        if others:
            raise RunRefused(
                f'ROS domain {domain} ({DOMAIN_SOURCES[source]}) already has nodes: '
                f'{", ".join(others[:8])}{" ..." if len(others) > 8 else ""}: another graph uses '
                'it; '
                'stop it, or give this run a domain of its own: ROS_DOMAIN_ID=N '
                f'(0..{DOMAIN_ID_MAX})'
            )
        recorder.record()
        nodes = start_nodes(
            processes,
            plan,
            learn_period=learn_period,
            tolerance_m=tolerance_m,
            templates=templates,
            rate=rate,
        )
        try:
            recorder.wait_for_nodes(
                graph.pipeline(learn=learn, supervision=plan.supervision),
                nodes,
                timeout=NODE_START_TIMEOUT,
                check=interruption.check,
            )
        except NodeExited as error:
            if error.code == 2 and error.reason:
                refused = f'{error.label}_node refused to start: {error.reason}'
                raise RunRefused(refused) from None
            raise RunError(str(error)) from None
        except GraphError as error:
            raise RunError(str(error)) from None
        regions = int(plan.seqslam.get('mask_rows', 3)) * int(plan.seqslam.get('mask_cols', 6))
        print(
            '\n'.join(
                attach_lines(domain, source, regions=regions, keep_alive=keep_alive is not None)
            ),
            flush=True,
        )
        replay_start = time.monotonic()
        for frames in plan.bags:
            replay_bag(
                processes,
                recorder,
                frames,
                rate=rate,
                learn=learn,
                queries=plan.candidates,
                progress=progress,
                interruption=interruption,
            )
        drain(recorder.recording, plan.candidates, interruption=interruption)
        replay_seconds = time.monotonic() - replay_start
        if keep_alive is not None:
            unsaved = recorder.call_trigger(
                f'/{graph.SEQSLAM.name}/save_map'
            )  # the templates, for the scores
            kept = graph_result(
                recorder.recording,
                plan,
                templates=templates,
                tolerance_m=tolerance_m,
                output_bag=output_bag,
                written=recorder.recording.stream.count > 0,
                replay_seconds=replay_seconds,
                interrupted='',
                notes=[f'templates not saved for scoring: {unsaved}'] if unsaved else [],
            )
            keep_alive(kept)
            _stay_up(nodes, domain, interruption)
    except Interrupted:
        pass  # stopped below like a finished run; the result covers what was answered
    finally:
        processes.stop_all(timeout=10.0)
        written = recorder.close()
        if written and refused:  # what the other nodes said before one refused: not a run
            shutil.rmtree(output_bag, ignore_errors=True)
    if kept is not None:
        print(
            f'{interruption.name or "stopped"}: the nodes are stopped; recording finalised: '
            f'{output_bag if written else "nothing recorded"}',
            flush=True,
        )
        return kept
    return graph_result(
        recorder.recording,
        plan,
        templates=templates,
        tolerance_m=tolerance_m,
        output_bag=output_bag,
        written=written,
        replay_seconds=replay_seconds,
        interrupted=interruption.name,
    )


def _stay_up(nodes: dict[str, ManagedProcess], domain: int, interruption: Interruption) -> None:
    """
    Keep the nodes up until a stop signal (:class:`Interrupted`).

    RunError when one of them exits.
    """
    print(
        f'\nthe bag is done; the nodes stay up on ROS domain {domain} (--keep-alive) until Ctrl-C',
        flush=True,
    )
    while True:
        interruption.check()
        for name, process in nodes.items():
            if not process.running():
                raise RunError(
                    f'{name} exited (exit {process.wait(timeout=5.0)}) while kept '
                    f'alive:\n{process.tail()}'
                )
        time.sleep(0.1)
