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

"""``salience-ros run``: a bag through the node graph over DDS, recorded and scored."""

from __future__ import annotations

from pathlib import Path
import sys
import time

HELP = 'replay a bag through the camera and SeqSLAM nodes over DDS, record and score'
DESCRIPTION = (
    "Start the SeqSLAM and camera nodes as separate processes (use_sim_time, the project's "
    'localhost Fast DDS profile), replay the bag(s) with /clock, record /place_match and '
    '/place_match/candidates to an mcap bag under --out as they arrive and, when the bag carries '
    'ground truth (/ground_truth/pose), print recall at 100% precision, AUC and recall@1. '
    'Every argument, bag, parameter file and the output folder is checked before a node starts.'
)
EPILOG = (
    'exit status: 0 every query frame answered; 1 some query frame got no answer (or a node or '
    'replay '
    'failed); 2 a mistake in the arguments, files, domain or parameters (one line, nothing '
    'started '
    'or left behind); 130 interrupted by SIGINT (Ctrl-C), 143 by SIGTERM, 129 by SIGHUP: the '
    'nodes are '
    'stopped, the recording is finalised and the frames answered so far are summarised. Without '
    "ROS_DOMAIN_ID the run is on this checkout's ROS domain (the one every 'scripts/venv-run' "
    'shell of it '
    "and its activated venv use), so another shell attaches with 'salience-ros topic echo "
    "/place_match' or "
    "'salience-ros param set /seqslam_node mask ...'; a domain another salience-ros run holds or "
    'where other '
    "nodes already are is refused. With --keep-alive a stop signal after the bag is the run's "
    'normal end: '
    'exit 0 or 1 as above.'
)


def add_arguments(parser) -> None:
    from ..io.parameters import SUPERVISIONS

    parser.epilog = EPILOG
    parser.add_argument(
        '--bag', metavar='BAG', help='bag to replay (default: the bundled bags/demo_route)'
    )
    parser.add_argument(
        '--reference-bag', metavar='BAG', help='replay this first; its frames become the templates'
    )
    parser.add_argument(
        '--reference-frames',
        type=int,
        metavar='N',
        help="the first N frames are the reference pass (default: from the demo bag's metadata)",
    )
    parser.add_argument(
        '--params-file',
        action='append',
        default=[],
        metavar='YAML',
        help='extra ROS 2 parameter file(s) given to every node',
    )
    parser.add_argument(
        '-p',
        '--param',
        action='append',
        default=[],
        metavar='NAME:=VALUE',
        help='a seqslam_node parameter override, e.g. -p ds:=10',
    )
    parser.add_argument(
        '--rate', type=float, default=5.0, help='replay speed factor, > 0 (default 5: 50 frames/s)'
    )
    parser.add_argument(
        '--tolerance-m',
        type=float,
        default=5.0,
        metavar='M',
        help="a match within this many metres of the query's position is correct (default 5)",
    )
    parser.add_argument(
        '--learn',
        type=float,
        default=0.0,
        metavar='SECONDS',
        help='also run the UCS learner node, pushing its mask to seqslam_node every SECONDS '
        'of bag time (default 0: no learner)',
    )
    parser.add_argument(
        '--supervision',
        choices=SUPERVISIONS,
        default='ground-truth',
        help="the learner's correct templates: the bag's ground truth, or seqslam_node's own "
        'confident loop closures (no ground truth given to the learner; it still scores the run)',
    )
    parser.add_argument(
        '--out', metavar='DIR', help='output folder (default out/run-<date>-<time>)'
    )
    parser.add_argument(
        '--json',
        metavar='PATH',
        help="also write the run's counts and figures to this file as strict JSON (null for a "
        'figure '
        'without a value), also when interrupted or without ground truth',
    )
    parser.add_argument(
        '--keep-alive',
        action='store_true',
        help='after the bag: print the figures and write the files as usual, then keep the nodes '
        'up (still recording) until Ctrl-C, for other shells to attach',
    )
    parser.add_argument('--quiet', action='store_true', help='no progress lines')


def _error(text: str) -> None:
    print(f'salience-ros run: error: {" ".join(str(text).split())}', file=sys.stderr, flush=True)


def main(args) -> int:
    from ..io.share import bundled_bag
    from ..runner.run import plan_run, run_graph, RunError, RunRefused
    from ..runner.supervisor import Interrupted, interruptible

    if getattr(args, 'ros_args', None):
        _error(
            '--ros-args: run takes no ROS arguments (-p NAME:=VALUE sets a seqslam_node '
            'parameter, '
            '--params-file YAML parameters of every node)'
        )
        return 2
    bag = Path(args.bag) if args.bag else bundled_bag()
    out = Path(args.out) if args.out else Path('out') / time.strftime('run-%Y%m%d-%H%M%S')
    concluded = []

    def conclude(
        result,
    ) -> None:  # the figures and --json, when the bag is done (before --keep-alive waits)
        concluded.append(_conclude(result, args, bag, interruption))

    with interruptible(restore=False) as interruption:  # this process ends with the run
        try:
            plan = plan_run(
                bag=bag,
                reference_bag=Path(args.reference_bag) if args.reference_bag else None,
                reference_frames=args.reference_frames,
                rate=args.rate,
                tolerance_m=args.tolerance_m,
                learn_period=args.learn,
                params_files=[Path(p) for p in args.params_file],
                overrides=args.param,
                out_dir=out if args.out else out.parent,
                json_path=Path(args.json) if args.json else None,
                supervision=args.supervision,
            )
            interruption.check()
            result = run_graph(
                plan,
                rate=args.rate,
                out_dir=out,
                tolerance_m=args.tolerance_m,
                learn_period=args.learn,
                progress=not args.quiet,
                interruption=interruption,
                unique_out=not args.out,
                keep_alive=conclude if args.keep_alive else None,
            )
        except RunRefused as error:
            _error(error)
            return 2
        except RunError as error:
            print(f'salience-ros run: error: {error}', file=sys.stderr, flush=True)
            return 1
        except Interrupted:  # before the graph started: nothing to summarise
            print(
                'salience-ros run: interrupted before any node started',
                file=sys.stderr,
                flush=True,
            )
            return interruption.exit_code
        return concluded[0] if concluded else _conclude(result, args, bag, interruption)


def _conclude(result, args, bag: Path, interruption) -> int:
    """
    Report ``result`` and write its --json file.

    The exit code (128 + signal when a stop signal came, but for the one ending --keep-alive).
    """
    code = report(result, bag_name=bag.name)
    if result.interrupted or not args.keep_alive:
        code = interruption.exit_code or code
    if args.json:
        try:
            written = write_run_json(
                result,
                Path(args.json),
                bag=bag,
                reference_bag=args.reference_bag,
                rate=args.rate,
                learn=args.learn,
                exit_status=code,
            )
        except OSError as error:
            _error(f'--json {args.json}: cannot write it: {error.strerror or error}')
            return code or 1
        print(f'wrote {written}', flush=True)
    return code


def report(result, *, bag_name: str) -> int:
    """
    Print the counts, the notes and the figures of ``result``.

    Returns the exit code: 0 (all answered) or 1.
    """
    from ..reporting.figures import plot_pr_curves
    from ..reporting.tables import format_run_table

    run = result.run
    lost = run.lost
    if result.interrupted:
        print(
            f'\ninterrupted by {result.interrupted}: the nodes were stopped; summary of the '
            'frames answered so far'
        )
    recorded = f'recorded to {result.output_bag}' if result.output_bag else 'nothing recorded'
    print(
        f'\n{run.answered}/{run.queries} query frames answered over DDS ({lost} lost'
        f'{f", {run.unreached} not reached before the stop" if result.interrupted else ""}), '
        f'{run.accepted} accepted matches; {recorded}'
    )
    for note in result.notes:
        print(note)
    if run.summary is None:
        print(run.why_unscored)
        return 0 if lost == 0 else 1
    if run.scored_queries < run.queries:
        print(
            f'scores over the first {run.scored_queries} of {run.queries} query frames (the run '
            'was interrupted)'
        )
    print(
        format_run_table(
            bag_name, run.summary, tolerance_m=result.tolerance_m, queries=run.scored_queries
        )
    )
    if run.highest_wrong is not None:
        print(run.highest_wrong.text())
    if result.output_bag is not None:
        figure = plot_pr_curves(
            {bag_name: run.curve},
            result.output_bag.parent / 'pr_curve.png',
            title=f'{bag_name} over DDS (tolerance {result.tolerance_m:g} m)',
        )
        print(f'wrote {figure}')
    return 0 if lost == 0 else 1


def run_document(
    result, *, bag, reference_bag=None, rate: float, learn: float, exit_status: int
) -> dict:
    """
    Return a run's counts and figures as a JSON document.

    Figures are None without ground truth or answers.
    """
    run, summary = result.run, result.run.summary

    def figure(name):
        return None if summary is None else getattr(summary, name)

    return {
        'bag': str(bag),
        'reference_bag': str(reference_bag) if reference_bag else None,
        'tolerance_m': result.tolerance_m,
        'rate': rate,
        'learn': learn,
        'queries': run.queries,
        'answered': run.answered,
        'accepted': run.accepted,
        'frames_lost': run.lost,
        'frames_not_reached': run.unreached,
        'reference_frames_lost': run.reference_lost,
        'scored_queries': run.scored_queries if summary is not None else 0,
        'recall_at_100p': figure('recall_at_100p'),
        'auc': figure('auc'),
        'recall_at_1': figure('recall_at_1'),
        'highest_wrong_match': None if run.highest_wrong is None else vars(run.highest_wrong),
        'unscored': run.why_unscored or None,
        'interrupted': result.interrupted or None,
        'exit_status': exit_status,
        'recording': str(result.output_bag) if result.output_bag else None,
        'replay_seconds': result.replay_seconds,
        'mask': result.masks[-1] if result.masks else None,
        'masks_recorded': len(result.masks),
        'notes': list(result.notes),
    }


def write_run_json(result, path: Path, **document) -> Path:
    """
    Write :func:`run_document` of ``result`` to ``path``.

    Strict JSON: NaN and infinities as null.
    """
    from ..reporting.outputs import write_json

    return write_json(run_document(result, **document), path)
