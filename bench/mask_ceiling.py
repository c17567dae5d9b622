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
How much can any region mask gain on Nordland? An upper bound for `salience-ros experiment`.

For each fold of ``salience-ros experiment`` (same folds, same matcher options, tolerance
2 frames) this fits a 3x6 mask **on the fold's test segment itself** by coordinate ascent
(every region in turn tries each weight of ``--levels``; a change is kept when it raises the
objective; ``--rounds`` passes) and reports its recall at 100% precision and AUC on that same
segment beside uniform's. A mask fitted to the very frames it is scored on is not a result
anyone could deploy: it is a ceiling. The learned mask (``ucs``) is chosen without ever seeing
the test segment, so its gain over uniform can only approach these numbers from below.

Two ceilings, one per objective: fitted on recall@100%P (ties by AUC), which hinges on the
single highest-scoring false match, and fitted on AUC. A third row fits on the fold's
*learning part* (as a learner would) and scores on the test segment: what a direct fit
transfers.

Masks are scored from per-region differences (``core.guard.validation_summary``, equal to
``evaluate``), so a mask costs one sequence search, no image pass.

    scripts/venv-run python bench/mask_ceiling.py [--nordland DIR] [--direction sw|ws|both]
        [--folds 2] [--levels 0,0.25,0.5,0.75,1] [--rounds 3] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from salience_ros.commands.experiment import plan_folds  # noqa: E402
from salience_ros.commands.options import read_folder  # noqa: E402
from salience_ros.core.guard import validation_summary, ValidationSet  # noqa: E402
from salience_ros.core.seqslam import TemplateStore  # noqa: E402
from salience_ros.io import parameters as settings  # noqa: E402
from salience_ros.io.images import list_images  # noqa: E402

DIRECTIONS = {'sw': ('summer', 'winter'), 'ws': ('winter', 'summer')}


def segment(reference, query, rows, *, grid, options, tolerance) -> ValidationSet:
    """Per-region differences of ``query[rows]`` to ``reference[rows]`` as templates."""
    store = TemplateStore(grid, offsets=options.offsets)
    store.load_templates(reference[rows])
    differences = np.stack([store.region_differences(query[i]) for i in rows])
    return ValidationSet(differences, np.abs(rows[:, None] - rows[None, :]) <= tolerance)


def ascend(
    score, regions: int, *, levels, rounds: int, key
) -> tuple[np.ndarray, tuple[float, float]]:
    """Coordinate ascent from uniform on ``key(score(mask))`` over weights in ``levels``."""
    mask = np.ones(regions, dtype=np.float32)
    best = score(mask)
    for _ in range(rounds):
        improved = False
        for region in range(regions):
            for level in levels:
                if level == mask[region]:
                    continue
                trial = mask.copy()
                trial[region] = level
                if trial.max() <= 0:
                    continue
                figures = score(trial)
                if key(figures) > key(best):
                    mask, best, improved = trial, figures, True
        if not improved:
            break
    return mask, best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument(
        '--nordland', type=Path, default=ROOT.parent / 'shared' / 'data' / 'nordland'
    )
    parser.add_argument('--direction', choices=('sw', 'ws', 'both'), default='both')
    parser.add_argument('--folds', type=int, default=2)
    parser.add_argument('--tolerance', type=int, default=2)
    parser.add_argument('--levels', default='0,0.25,0.5,0.75,1')
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--json', type=Path)
    args = parser.parse_args(argv)
    if not all((args.nordland / s).is_dir() for s in ('summer', 'winter')):
        print(f'skipped: no Nordland frames at {args.nordland} (expected summer/ and winter/)')
        return 0
    try:
        levels = sorted({float(v) for v in args.levels.split(',')})
    except ValueError:
        print(
            f'mask_ceiling: error: --levels must be comma-separated numbers, got {args.levels!r}',
            file=sys.stderr,
        )
        return 2
    if not levels or min(levels) < 0 or max(levels) <= 0:
        print('mask_ceiling: error: --levels must be >= 0 with one > 0', file=sys.stderr)
        return 2
    shipped = settings.shipped_matcher()
    pre, grid, options = shipped.preprocess, shipped.grid, shipped.options

    def figures(validation, mask) -> tuple[float, float]:
        summary = validation_summary(validation, mask, grid=grid, options=options)
        return float(summary.recall_at_100p), float(summary.auc)

    by_recall, by_auc = (lambda f: (f[0], f[1])), (lambda f: f[1])
    document = {
        'levels': levels,
        'rounds': args.rounds,
        'tolerance': args.tolerance,
        'folds': args.folds,
        'directions': {},
    }
    names = ('sw', 'ws') if args.direction == 'both' else (args.direction,)
    print(
        'direction fold | uniform R@100P AUC | ceiling on R@100P: R@100P AUC | ceiling on AUC: '
        'R@100P AUC'
        ' | fitted on learning part: R@100P AUC'
    )
    for name in names:
        ref_name, query_name = DIRECTIONS[name]
        files = list_images(args.nordland / ref_name), list_images(args.nordland / query_name)
        reference = read_folder(
            args.nordland / ref_name, options=pre, progress=False, files=files[0]
        )
        query = read_folder(
            args.nordland / query_name, options=pre, progress=False, files=files[1]
        )
        count = min(len(reference), len(query))
        rows = []
        for plan in plan_folds(count, folds=args.folds, validation_fraction=0.25, ds=options.ds):
            began = time.perf_counter()
            test = segment(
                reference,
                query,
                plan['test'],
                grid=grid,
                options=options,
                tolerance=args.tolerance,
            )
            learn = segment(
                reference,
                query,
                plan['learn'],
                grid=grid,
                options=options,
                tolerance=args.tolerance,
            )
            uniform = figures(test, np.ones(grid.size, np.float32))
            on_test = lambda mask: figures(test, mask)  # noqa: E731
            recall_mask, recall_best = ascend(
                on_test, grid.size, levels=levels, rounds=args.rounds, key=by_recall
            )
            auc_mask, auc_best = ascend(
                on_test, grid.size, levels=levels, rounds=args.rounds, key=by_auc
            )
            fitted_mask, _ = ascend(
                lambda mask: figures(learn, mask),
                grid.size,
                levels=levels,
                rounds=args.rounds,
                key=by_auc,
            )
            transferred = figures(test, fitted_mask)
            row = {
                'fold': plan['fold'],
                'uniform': uniform,
                'ceiling_recall': recall_best,
                'ceiling_auc': auc_best,
                'fitted_on_learning_part': transferred,
                'masks': {
                    'ceiling_recall': recall_mask.tolist(),
                    'ceiling_auc': auc_mask.tolist(),
                    'fitted_on_learning_part': fitted_mask.tolist(),
                },
                'seconds': time.perf_counter() - began,
            }
            rows.append(row)
            print(
                f'{name} {plan["fold"]} | {uniform[0]:.3f} {uniform[1]:.3f} | '
                f'{recall_best[0]:.3f} '
                f'{recall_best[1]:.3f} | {auc_best[0]:.3f} {auc_best[1]:.3f} | '
                f'{transferred[0]:.3f} '
                f'{transferred[1]:.3f}',
                flush=True,
            )
        gain = {
            key: float(np.mean([r[key][0] - r['uniform'][0] for r in rows]))
            for key in ('ceiling_recall', 'ceiling_auc', 'fitted_on_learning_part')
        }
        document['directions'][name] = {'folds': rows, 'mean_recall_gain_over_uniform': gain}
        print(
            f'{name} mean R@100P gain over uniform: ceiling (fitted on R@100P) '
            f'{gain["ceiling_recall"]:+.3f}, '
            f'ceiling (fitted on AUC) {gain["ceiling_auc"]:+.3f}, fitted on the learning part '
            f'{gain["fitted_on_learning_part"]:+.3f}'
        )
    if args.json:
        args.json.write_text(json.dumps(document, indent=1, allow_nan=False) + '\n')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
