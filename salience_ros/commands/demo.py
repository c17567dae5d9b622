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
``salience-ros demo``: the main job, the bundled bag through the node graph twice.

With the uniform mask, then with salience learned live (``salience-ros run --learn 2 --rate 2``),
side by side.

Both runs are planned (every check of ``run``) before the first node starts. Each run is a
``salience-ros run`` on the bundled bag in a subfolder of the output folder (``uniform/``,
``learned/``: its recording, templates, PR curve and ``run.json``); then the two rows are printed
in one table and ``summary.json`` (strict JSON) and ``demo.png`` (both PR curves, the learned mask
over a query frame) are written. A stop signal stops the run in progress as ``run`` does (the
nodes in order, the recording kept, the frames answered so far summarised), skips what is left,
still writes the summary of what ran, and exits 128 + signal (130 for Ctrl-C).
"""

from __future__ import annotations

from pathlib import Path
import sys
import time

HELP = (
    'the main job: the bundled bag through the graph with the uniform mask, then with learned '
    'salience'
)
DESCRIPTION = (
    'Run the bundled bags/demo_route through the replay, camera and SeqSLAM nodes (separate '
    'processes '
    'over DDS) twice: with the uniform region mask, then with the UCS learner node learning '
    'salience '
    "live from the ground truth and pushing its mask every 2 s of bag time ('salience-ros run "
    '--learn '
    "2 --rate 2'). Prints both rows (recall@100%P, AUC, recall@1) and writes summary.json, "
    'demo.png and each '
    "run's recording under --out."
)
EPILOG = (
    'exit status: 0 both runs answered every query frame; 1 some query frame got no answer (or a '
    'node '
    'failed); 2 a mistake (one line, nothing started); 130 interrupted by SIGINT (Ctrl-C), 143 by '
    'SIGTERM: '
    "the run in progress is stopped as 'salience-ros run' stops, and summary.json covers what ran."
)

#: The two runs: (name, seconds of bag time between the learner's mask pushes (0: no learner),
#: replay rate). The matcher's answers do not depend on the rate (no frame is lost at either); the
#: learner trains on each frame as it arrives, and at 2x (20 frames/s, 50 ms a frame) it keeps up
#: also on a machine other jobs load.
RUNS = (('uniform', 0.0, 5.0), ('learned', 2.0, 2.0))
#: The learned run's learner parameters (config/): a validation window that fits the 300-frame bag.
LEARNER_PARAMS = 'demo_learner.yaml'
TOLERANCE_M = 5.0
#: Files of a finished demo in its output folder (a folder holding one of them is refused).
OUTPUTS = ('summary.json', 'demo.png') + tuple(name for name, _, _ in RUNS)


def add_arguments(parser) -> None:
    parser.epilog = EPILOG
    parser.add_argument(
        '--out', metavar='DIR', help='output folder (default out/demo-<date>-<time>)'
    )
    parser.add_argument('--quiet', action='store_true', help='no progress lines')


def _error(text) -> None:
    print(f'salience-ros demo: error: {" ".join(str(text).split())}', file=sys.stderr, flush=True)


def _free_name(out: Path) -> Path:
    """``out``, or ``out-2``, ``out-3``, ... : the first that does not exist."""
    return next(
        p
        for p in (out if k == 1 else out.with_name(f'{out.name}-{k}') for k in range(1, 1000))
        if not p.exists()
    )


def _check_folder(out: Path) -> None:
    from ..runner.checks import check_output_folder, RunArgumentError

    check_output_folder(out)  # writable, no run's recording
    previous = [name for name in OUTPUTS if (out / name).exists()]
    if previous:
        raise RunArgumentError(
            f'--out {out}: holds a previous demo ({", ".join(previous)}): choose another --out'
        )


def main(args) -> int:
    from .run import report, write_run_json
    from ..io.share import bundled_bag, config_dir
    from ..runner.checks import RunArgumentError
    from ..runner.folders import make_output_folder, remove_if_empty
    from ..runner.run import plan_run, run_graph, RunError, RunRefused
    from ..runner.supervisor import Interrupted, interruptible

    if getattr(args, 'ros_args', None):
        _error(
            '--ros-args: demo takes no ROS arguments (see salience-ros run for a run of your own)'
        )
        return 2
    started = time.monotonic()
    bag = bundled_bag()
    out = (
        Path(args.out)
        if args.out
        else _free_name(Path('out') / time.strftime('demo-%Y%m%d-%H%M%S'))
    )
    with interruptible(restore=False) as interruption:  # this process ends with the demo
        try:
            _check_folder(out)
            plans = {
                name: plan_run(
                    bag=bag,
                    reference_bag=None,
                    reference_frames=None,
                    rate=rate,
                    tolerance_m=TOLERANCE_M,
                    learn_period=learn,
                    out_dir=out / name,
                    params_files=(config_dir() / LEARNER_PARAMS,) if learn else (),
                )
                for name, learn, rate in RUNS
            }
            interruption.check()
            out, created = make_output_folder(out, unique=not args.out)
        except (RunArgumentError, RunRefused) as error:
            _error(error)
            return 2
        except Interrupted:
            print(
                'salience-ros demo: interrupted before any node started',
                file=sys.stderr,
                flush=True,
            )
            return interruption.exit_code
        results, codes = {}, []
        try:
            for step, (name, learn, rate) in enumerate(RUNS, 1):
                interruption.check()
                params = f' --params-file {config_dir() / LEARNER_PARAMS}' if learn else ''
                command = f'salience-ros run {_options(learn, rate)}{params} --out {out / name}'
                print(f'\n[{step}/{len(RUNS)}] {name}: {command}', flush=True)
                result = results[name] = run_graph(
                    plans[name],
                    rate=rate,
                    out_dir=out / name,
                    tolerance_m=TOLERANCE_M,
                    learn_period=learn,
                    progress=not args.quiet,
                    interruption=interruption,
                )
                codes.append(report(result, bag_name=f'{bag.name} ({name})'))
                write_run_json(
                    result,
                    out / name / 'run.json',
                    bag=bag,
                    rate=rate,
                    learn=learn,
                    exit_status=interruption.exit_code or codes[-1],
                )
        except Interrupted:
            pass  # between the runs: what ran is summarised below
        except RunRefused as error:
            _error(error)
            codes.append(2)
        except RunError as error:
            print(f'salience-ros demo: error: {error}', file=sys.stderr, flush=True)
            codes.append(1)
        code = interruption.exit_code or max(codes, default=0)
        if results:
            _summarise(
                results,
                out,
                bag=bag,
                exit_status=code,
                seconds=time.monotonic() - started,
                interrupted=interruption.name,
            )
        else:
            remove_if_empty(created, out)
        return code


def _options(learn: float, rate: float) -> str:
    """Return the ``run`` options of a demo run, as a user would type them."""
    return (f'--learn {learn:g} ' if learn else '') + f'--rate {rate:g}'


def _row(result, folder: str) -> dict:
    """One run's entry of summary.json (figures None when the run did not run or has none)."""
    summary = result.run.summary if result is not None else None
    entry = {
        key: (getattr(summary, key) if summary is not None else None)
        for key in ('recall_at_100p', 'auc', 'recall_at_1')
    }
    if result is None:
        return entry | {
            'queries': None,
            'answered': None,
            'interrupted': None,
            'folder': None,
            'run_json': None,
        }
    return entry | {
        'queries': result.run.queries,
        'answered': result.run.answered,
        'scored_queries': result.run.scored_queries if summary is not None else 0,
        'interrupted': result.interrupted or None,
        'folder': folder,
        'run_json': f'{folder}/run.json',
    }


def _summarise(
    results: dict, out: Path, *, bag: Path, exit_status: int, seconds: float, interrupted: str
) -> None:
    """Print the two rows, write summary.json and demo.png."""
    from ..reporting.figures import plot_demo
    from ..reporting.outputs import write_json

    document = {'bag': str(bag), 'tolerance_m': TOLERANCE_M}
    for name, learn, rate in RUNS:
        document[name] = _row(results.get(name), name) | {'learn': learn, 'rate': rate}
    learned = results.get('learned')
    masks = learned.masks if learned is not None else []
    document['learned'] |= {
        'mask': masks[-1] if masks else None,
        'mask_updates': max(len(masks) - 1, 0),
    }
    document |= {
        'interrupted': interrupted or None,
        'exit_status': exit_status,
        'seconds': round(seconds, 1),
        'figure': 'demo.png',
    }
    print('\n' + format_demo_table(document))
    curves = {
        (
            f'{name} (R@100%P {r.run.summary.recall_at_100p:.3f}, AUC {r.run.summary.auc:.3f})'
        ): r.run.curve
        for name, r in results.items()
        if r.run.curve is not None
    }
    grid, frame, index = _frame_and_grid(bag, results)
    figure = plot_demo(
        curves,
        masks[-1] if masks else None,
        grid,
        frame,
        out / 'demo.png',
        title=f'{bag.name} over DDS (tolerance {TOLERANCE_M:g} m)',
        mask_title=(
            f'learned mask in force at the end ({len(masks) - 1} updates), over query frame '
            f'{index}'
            if len(masks) > 1
            else f'no learned mask was accepted: uniform, over query frame {index}'
        ),
    )
    print(f'wrote {write_json(document, out / "summary.json")}, {figure}')
    print(f'demo took {seconds:.0f} s')


def format_demo_table(document: dict) -> str:
    """
    Return the uniform and learned rows of a summary document.

    ``-`` for a figure without a value.
    """
    header = (
        f'{"mask (salience-ros run ...)":<34} {"recall@100%P":>12} {"AUC":>7} '
        f'{"recall@1":>9} {"answered":>9}'
    )
    lines = [header, '-' * len(header)]
    for name, learn, rate in RUNS:
        row = document[name]
        label = f'{name} ({_options(learn, rate)})'
        figures = ' '.join(
            f'{"-" if row[k] is None else format(row[k], ".3f"):>{w}}'
            for k, w in (('recall_at_100p', 12), ('auc', 7), ('recall_at_1', 9))
        )
        answered = '-' if row['answered'] is None else f'{row["answered"]}/{row["queries"]}'
        lines.append(f'{label:<34} {figures} {answered:>9}')
    return '\n'.join(lines)


def _frame_and_grid(bag: Path, results: dict):
    """
    Return the region grid, the middle query frame of ``bag`` (greyscale) and its index.

    The grid is the processed frames'.
    """
    from ..core.preprocess import to_greyscale
    from ..core.regions import RegionGrid
    from ..io.bags import jazzy_typestore, open_bag
    from ..io.image_messages import image_to_array
    from ..io.parameters import default_parameters
    from ..runner import graph

    camera, seqslam = default_parameters(graph.CAMERA.name), default_parameters(graph.SEQSLAM.name)
    grid = RegionGrid(
        camera['frame_height'], camera['frame_width'], seqslam['mask_rows'], seqslam['mask_cols']
    )
    result = next(iter(results.values()))
    query = result.run.queries // 2
    index = result.frames - result.run.queries + query
    store = jazzy_typestore()
    with open_bag(bag) as reader:
        for k, (_, msgtype, _, raw) in enumerate(reader.messages([graph.IMAGE_TOPIC])):
            if k == index:
                return (
                    grid,
                    to_greyscale(image_to_array(store.deserialize_cdr(raw, msgtype))),
                    query,
                )
    raise ValueError(f'{bag}: no frame {index}')
