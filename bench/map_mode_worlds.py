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
The map-mode loop-closure learner over many demo worlds: the second loop against uniform's.

For each world seed: ``salience-ros make-demo-bag --seed W --second-traverse same-day`` (a route
driven twice in one session), then ``salience-ros run -p mode:=map`` with the uniform mask and,
for each learner seed, with ``--learn 1 --supervision loop-closure`` and the map learner's
settings file: the graph over DDS, no ground truth given to the learner (it only scores the
second pass). One world is one draw of the route, its clouds and its traffic, so the result is
the distribution over worlds and learner seeds: per run and in all, the learner's change over
the uniform run of its world in recall at 100 % precision, PR AUC and recall@1 (higher is
better), mean, spread (standard deviation) and worst, with the learner's mask pushes; then world
by world (a world's change: the mean over its seeds), in how many worlds the learner is higher
or lower, and a 95 % interval of the mean over worlds by resampling the worlds (the runs of one
world are not independent draws).

    scripts/venv-run python bench/map_mode_worlds.py --out DIR [--worlds 3 4 ...] [--seeds 0 1 2] \
        [--figure PNG]

``--figure``: each world's uniform run (a black bar) and learner runs (a dot each, red when
lower than uniform), one panel a figure.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import subprocess
import sys

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ('recall_at_100p', 'auc', 'recall_at_1')
LABELS = {'recall_at_100p': 'R@100P', 'auc': 'AUC', 'recall_at_1': 'R@1'}


def salience_ros(*arguments, log: Path) -> int:
    """
    Run one ``salience-ros`` command with its output in ``log``; return its exit status.

    Ctrl-C reaches the command too (one process group): it is left to finish its recording, then
    the bench stops with status 130.
    """
    with open(log, 'w') as out:
        child = subprocess.Popen(
            [sys.executable, '-m', 'salience_ros.cli', *map(str, arguments)],
            stdout=out, stderr=subprocess.STDOUT, cwd=ROOT,
        )
        try:
            return child.wait()
        except KeyboardInterrupt:
            child.wait()
            print(f'interrupted: the last command wrote its output to {log}', file=sys.stderr)
            raise SystemExit(130) from None


def world_bag(out: Path, world: int) -> Path:
    bag = out / 'bags' / f'world{world}'
    if not bag.exists():
        status = salience_ros(
            'make-demo-bag', '--out', bag, '--seed', world, '--second-traverse', 'same-day',
            log=out / f'world{world}.make.log',
        )
        if status != 0:
            raise SystemExit(f'make-demo-bag --seed {world} failed: see {out}')
    return bag


def run(out: Path, bag: Path, name: str, *options) -> dict:
    """One ``salience-ros run`` (its --json document), reused when already done."""
    document = out / f'{name}.json'
    if document.exists() and json.loads(document.read_text()).get('interrupted'):
        raise SystemExit(
            f'{name}: interrupted in an earlier run of this bench ({document}); remove it and '
            f'{out / "runs" / name} to run it again'
        )
    if not document.exists():
        status = salience_ros(
            'run', '--bag', bag, '--out', out / 'runs' / name, '--json', document,
            '-p', 'mode:=map', *options, log=out / f'{name}.log',
        )
        if status != 0 or not document.exists():
            raise SystemExit(f'{name}: salience-ros run exited {status}: see {out / name}.log')
    return json.loads(document.read_text())


def learner_run(out: Path, bag: Path, name: str, *, seed: int, rate: float, params: Path) -> dict:
    seed_file = out / f'seed{seed}.yaml'
    seed_file.write_text(f'learner_node:\n  ros__parameters:\n    seed: {seed}\n')
    return run(
        out, bag, name, '--rate', rate, '--learn', 1, '--supervision', 'loop-closure',
        '--params-file', params, '--params-file', seed_file,
    )


def spread(values) -> str:
    values = np.asarray(values, dtype=np.float64)
    return f'{values.mean():+.3f} ({values.std():.3f}, worst {values.min():+.3f})'


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--out', type=Path, required=True, help='bags, recordings, logs, JSON')
    parser.add_argument('--worlds', type=int, nargs='+', default=list(range(3, 11)))
    parser.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2])
    parser.add_argument('--rate', type=float, default=2.0, help="the learner runs' replay rate")
    parser.add_argument(
        '--params-file', type=Path, default=ROOT / 'config' / 'demo_map_learner.yaml',
        help="the learner's settings (default config/demo_map_learner.yaml)",
    )
    parser.add_argument(
        '--figure', type=Path, help="also draw every run against its world's uniform run (PNG)"
    )
    args = parser.parse_args(argv)
    if args.figure is not None and (args.figure.is_dir() or args.figure.suffix != '.png'):
        parser.error(f'--figure {args.figure}: not a .png file path')
    if not args.params_file.is_file():
        parser.error(f'--params-file {args.params_file}: no such file')
    if any(world < 0 for world in args.worlds) or any(seed < 0 for seed in args.seeds):
        parser.error('--worlds and --seeds are >= 0')
    args.out.mkdir(parents=True, exist_ok=True)
    changes = {figure: [] for figure in FIGURES}
    by_world = {figure: [] for figure in FIGURES}
    drawn = []
    print(f'{"world":>5} {"run":<10} {"R@100P":>7} {"AUC":>6} {"R@1":>6} {"pushes":>6} '
          f'{"lost":>5}')
    for world in args.worlds:
        bag = world_bag(args.out, world)
        uniform = run(args.out, bag, f'world{world}_uniform', '--rate', 10)
        rows = [('uniform', uniform)] + [
            (f'seed {seed}', learner_run(
                args.out, bag, f'world{world}_seed{seed}', seed=seed, rate=args.rate,
                params=args.params_file,
            ))
            for seed in args.seeds
        ]
        for label, document in rows:
            pushes = '' if label == 'uniform' else max(document['masks_recorded'] - 1, 0)
            print(f'{world:>5} {label:<10} ' + ' '.join(
                f'{document[figure]:>{6 if figure != "recall_at_100p" else 7}.3f}'
                for figure in FIGURES
            ) + f' {pushes:>6} {document["frames_lost"]:>5}')
            if label != 'uniform':
                for figure in FIGURES:
                    changes[figure].append(document[figure] - uniform[figure])
        for figure in FIGURES:
            by_world[figure].append(np.mean(changes[figure][-len(args.seeds):]))
        drawn.append((world, uniform, [document for _, document in rows[1:]]))
    runs = len(changes['auc'])
    print(f'\nlearner - uniform over {runs} runs ({len(args.worlds)} worlds x '
          f'{len(args.seeds)} seeds): mean (standard deviation, worst)')
    for figure in FIGURES:
        better = sum(change > 0 for change in changes[figure])
        worse = sum(change < 0 for change in changes[figure])
        print(f'  {LABELS[figure]:<7} {spread(changes[figure])}; higher in {better}, '
              f'lower in {worse}')
    if len(args.worlds) > 1 and args.seeds:
        print(f'world by world ({len(args.worlds)} worlds, each the mean over its seeds): mean '
              '(95 % interval resampling worlds, worst world)')
        for figure in FIGURES:
            print(f'  {LABELS[figure]:<7} {world_summary(by_world[figure])}')
    if args.figure is not None:
        print(f'wrote {plot_worlds(drawn, args.figure, params=args.params_file.name)}')
    return 0


def plot_worlds(drawn, path: Path, *, params: str) -> Path:
    """Draw each world's uniform run (a bar) and its learner runs (dots; red: lower than it)."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(FIGURES), 1, figsize=(max(6.0, 0.55 * len(drawn) + 2), 7.5),
                             dpi=120, sharex=True)
    for ax, figure in zip(axes, FIGURES):
        for x, (_, uniform, learned) in enumerate(drawn):
            ax.hlines(uniform[figure], x - 0.35, x + 0.35, color='black', linewidth=2)
            for k, document in enumerate(learned):
                lower = document[figure] < uniform[figure] - 1e-9
                ax.plot(x + (k - (len(learned) - 1) / 2) * 0.5 / max(len(learned), 1),
                        document[figure], 'o', markersize=4, alpha=0.85,
                        color='tab:red' if lower else 'tab:blue')
        highest = max(d[figure] for _, u, learned in drawn for d in [u, *learned])
        ax.set_ylabel(LABELS[figure])
        ax.set_ylim(0, min(1.0, 1.2 * highest + 0.02))
        ax.grid(alpha=0.3, axis='y')
    axes[-1].set_xticks(range(len(drawn)))
    axes[-1].set_xticklabels([str(world) for world, _, _ in drawn])
    axes[-1].set_xlabel('demo world (make-demo-bag --seed, the route driven twice the same day)')
    axes[0].plot([], [], '_', color='black', markersize=12, label='uniform mask')
    axes[0].plot([], [], 'o', color='tab:blue', label='learner, a seed (no lower than uniform)')
    axes[0].plot([], [], 'o', color='tab:red', label='learner, a seed lower than uniform')
    fig.legend(*axes[0].get_legend_handles_labels(), loc='upper center', ncol=3, fontsize=8,
               bbox_to_anchor=(0.5, 0.955), frameon=False)
    fig.suptitle('map mode, second pass: loop-closure learner '
                 f'({params}) against the uniform mask', fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(path)
    plt.close(fig)
    return path


def world_summary(values, resamples: int = 10000) -> str:
    """Return the mean of per-world changes, its bootstrap 95 % interval, higher / lower."""
    values = np.asarray(values, dtype=np.float64)
    rng = np.random.default_rng(0)
    means = values[rng.integers(0, values.size, (resamples, values.size))].mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    higher, lower = int((values > 1e-9).sum()), int((values < -1e-9).sum())
    return (f'{values.mean():+.3f} ({low:+.3f} to {high:+.3f}, worst {values.min():+.3f}); '
            f'higher in {higher} worlds, lower in {lower}')


if __name__ == '__main__':
    raise SystemExit(main())
