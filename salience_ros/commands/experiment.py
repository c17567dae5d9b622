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
``salience-ros experiment``: learn the region mask with UCS and test it, over folds and seeds.

Protocol (paper section 3.3 and Table 1, made a distribution):

1. Load both folders (shipped camera / seqslam defaults). Frame ``i`` of the query
   folder shows the place of frame ``i`` of the reference folder.
2. The route is cut into ``folds`` contiguous segments. Fold k tests on segment k; the
   other segments are its learning part, whose reference frames are the templates.
3. The learning part is cut into three stretches and the last ``validation_fraction`` of
   each is held out for validation; the rest are the training frames (correct templates: within
   ``tolerance`` frames). For each seed the salience learner (:class:`SalienceLearner`) sees every
   training frame once per epoch, in a seeded random order.
4. The guard (:func:`~salience_ros.core.guard.choose_mask`) deploys the blend from uniform
   towards the learned weights that wins on the validation frames, or uniform; that is
   the ``ucs`` mask. ``ucs_raw`` is the learned weights themselves; the paper's inverse,
   binary inverse, top and worst masks derive from them. ``discriminability`` is the
   per-region d' of the training frames (:func:`discriminability_mask`), no seed.
5. Each mask runs the online matcher on the test segment (templates and queries the
   learner never saw) and is scored: recall at 100% precision, PR AUC, recall@1.

The document gives per mask the mean over the (fold, seed) runs, their standard deviation
and worst run, and every run in ``runs``.
"""

from __future__ import annotations

from dataclasses import asdict
import itertools
from pathlib import Path
import time

import numpy as np

from .options import add_learning_arguments, read_folder
from ..core.evaluation import evaluate, Evaluation
from ..core.guard import (
    BLEND_STEPS,
    choose_mask,
    discriminability_mask,
    region_gap,
    validation_matches,
    validation_summary,
    ValidationSet,
)
from ..core.loop_closure import closure_score, ClosureScore, loop_closure_places
from ..core.regions import paper_mask, PAPER_MASKS, RegionGrid
from ..core.salience import learn_salience, SalienceParameters
from ..core.seqslam import TemplateStore
from ..io import parameters as settings
from ..reporting.tables import EXPERIMENT_MASKS

HELP = "the paper's experiment over folds and seeds: learn the mask with UCS, compare the masks"
DESCRIPTION = (
    'Cut the route into --folds contiguous segments; for each fold and each of --seeds seeds '
    'learn '
    'region salience with UCS on the other segments (reference images as templates, query images '
    'with ground truth: same index = same place within --tolerance frames), deploy it through the '
    "validation guard, and test the masks on the fold's own segment with the online matcher. "
    'Prints '
    'mean, spread and worst run of recall at 100%% precision and AUC per mask.'
)

#: The masks of the table, in order: the paper's six (``ucs`` guarded), the raw weights and the d'
#: baseline.
MASKS = (
    EXPERIMENT_MASKS  # ("uniform", "ucs", "ucs_raw", "discriminability", the paper's other four)
)
FIGURES = ('recall_at_100p', 'auc', 'recall_at_1')


def add_arguments(parser) -> None:
    parser.add_argument('--reference', required=True, metavar='DIR')
    parser.add_argument('--query', required=True, metavar='DIR')
    parser.add_argument(
        '--folds',
        type=int,
        default=2,
        metavar='K',
        help='contiguous segments of the route; each is tested once, learned on the others '
        '(default 2)',
    )
    parser.add_argument(
        '--seeds', type=int, default=3, metavar='N', help='learner seeds per fold (default 3)'
    )
    parser.add_argument(
        '--seed', type=int, default=0, help='first seed, >= 0 (default 0: seeds 0..N-1)'
    )
    parser.add_argument(
        '--validation-fraction',
        type=float,
        default=0.25,
        metavar='F',
        help='share of each learning part (its end) held out to choose the deployed mask '
        '(default 0.25)',
    )
    parser.add_argument(
        '--supervision',
        choices=settings.SUPERVISIONS,
        default='ground-truth',
        help='what tells the learner the correct templates: the ground truth (same index), or '
        "the matcher's own confident loop closures on the learning part (uniform mask; the "
        'ground truth then only scores); default ground-truth',
    )
    add_learning_arguments(parser, epochs=4, out='experiment')


def main(args) -> int:
    from ..io.files import check_writable
    from ..reporting.tables import format_experiment_table

    out = Path(args.out) if args.out else Path('out') / time.strftime('experiment-%Y%m%d-%H%M%S')
    check_arguments(
        folds=args.folds,
        seeds=args.seeds,
        seed=args.seed,
        tolerance=args.tolerance,
        epochs=args.epochs,
        validation_fraction=args.validation_fraction,
    )
    check_writable(
        out, what='--out', folder=True
    )  # before any training: the results must have a place
    if args.json:
        check_writable(args.json, what='--json')
    document = run_experiment(
        args.reference,
        args.query,
        folds=args.folds,
        seeds=args.seeds,
        seed=args.seed,
        validation_fraction=args.validation_fraction,
        tolerance=args.tolerance,
        epochs=args.epochs,
        out_dir=out,
        json_path=args.json,
        progress=not args.quiet,
        supervision=args.supervision,
    )
    print(format_experiment_table(document))
    for fold in document.get('loop_closures', []):
        print(
            f'fold {fold["fold"] + 1}: {fold["confident"]} of {fold["learning_frames"]} learning '
            f'frames had a confident loop closure, {fold["right"]} of them right by ground truth'
        )
    print(
        f'wrote {out}/ (experiment.png, runs.png, salience.png, mask.npy, masks.npz, '
        'experiment.json)' + (f' and {args.json}' if args.json else '')
    )
    return 0


def _validation_figures(figures) -> dict:
    """Return the guard's figures of a mask: R@100P, AUC, recall@1, or loop-closure counts."""
    if isinstance(figures, ClosureScore):
        return asdict(figures)
    return {n: float(getattr(figures, n)) for n in FIGURES}


def check_arguments(
    *, folds: int, seeds: int, seed: int, tolerance: int, epochs: int, validation_fraction: float
) -> None:
    """Raise ValueError naming the first argument of the experiment that cannot be used."""
    if int(folds) != folds or folds < 2:
        raise ValueError(f'--folds must be an integer >= 2, got {folds}')
    if int(seeds) != seeds or seeds < 1:
        raise ValueError(f'--seeds must be an integer >= 1, got {seeds}')
    if int(seed) != seed or seed < 0:
        raise ValueError(f'--seed must be an integer >= 0, got {seed}')
    if not 0.0 < validation_fraction < 1.0:
        raise ValueError(f'--validation-fraction must be in (0, 1), got {validation_fraction}')
    if int(tolerance) != tolerance or tolerance < 0:
        raise ValueError(f'--tolerance must be a whole number of frames >= 0, got {tolerance}')
    if int(epochs) != epochs or epochs < 1:
        raise ValueError(f'--epochs must be an integer >= 1, got {epochs}')


def plan_folds(
    count: int, *, folds: int, validation_fraction: float, ds: int, stretches: int = 3
) -> list[dict]:
    """
    Return per fold the frame indices of its segments and stretches.

    Its ``test`` segment, ``learn`` part, ``train`` frames and ``validation`` stretches (a list of
    index arrays).

    The learning part is cut into ``stretches`` pieces; the last ``validation_fraction`` of each is
    held out, so validation samples the whole learning part, not one end of it. ValueError when a
    segment or stretch is too short (test and each stretch need more than ``ds``).
    """
    edges = np.linspace(0, count, folds + 1).round().astype(int)
    plans = []
    for k in range(folds):
        test = np.arange(edges[k], edges[k + 1])
        learn = np.r_[np.arange(0, edges[k]), np.arange(edges[k + 1], count)]
        validation, train = [], []
        for piece in np.array_split(learn, stretches):
            held = int(round(validation_fraction * piece.size))
            validation.append(piece[piece.size - held:])
            train.append(piece[: piece.size - held])
        train = np.concatenate(train)
        shortest = min(v.size for v in validation)
        if test.size <= ds or shortest <= ds or train.size < 2:
            raise ValueError(
                f'{count} frames in {folds} folds leave fold {k} {test.size} test, {train.size} '
                f'training and {stretches} x {shortest} validation frames; test and each '
                'validation '
                f'stretch need more than ds={ds}: use a longer route, fewer --folds or a larger '
                '--validation-fraction'
            )
        plans.append(
            {'fold': k, 'test': test, 'learn': learn, 'train': train, 'validation': validation}
        )
    return plans


def _steps(plans: list[dict], *, seeds: int, epochs: int) -> int:
    """
    Return the experiment's work in steps, for its progress bar.

    Per fold a step per training and validation frame (their region differences) and per test frame
    of the two masks learned without seeds; per seed a step per UCS iteration, per validation frame
    of each mask the guard scores, and per test frame of the other masks.
    """
    total = 0
    for plan in plans:
        validation, test = sum(v.size for v in plan['validation']), plan['test'].size
        total += plan['train'].size + validation + 2 * test
        total += seeds * (
            epochs * plan['train'].size
            + (1 + len(BLEND_STEPS)) * validation
            + (len(MASKS) - 2) * test
        )
    return total


def _summary(ev: Evaluation) -> dict:
    return {name: float(getattr(ev.summary, name)) for name in FIGURES}


def _statistics(values: list[dict]) -> dict:
    """Mean of each figure at the top, ``std`` and ``worst`` (the minimum) beside it."""
    table = {name: np.array([v[name] for v in values], dtype=np.float64) for name in FIGURES}
    document = {name: float(column.mean()) for name, column in table.items()}
    document['std'] = {name: float(column.std()) for name, column in table.items()}
    document['worst'] = {name: float(column.min()) for name, column in table.items()}
    return document


def _mean_difference(masks: list[np.ndarray]) -> float | None:
    """
    Return the mean over pairs of the mean absolute difference per region.

    None for fewer than two masks.
    """
    pairs = [float(np.abs(a - b).mean()) for a, b in itertools.combinations(masks, 2)]
    return float(np.mean(pairs)) if pairs else None


def run_experiment(
    reference_dir,
    query_dir,
    *,
    folds: int = 2,
    seeds: int = 3,
    seed: int = 0,
    validation_fraction: float = 0.25,
    tolerance: int = 2,
    epochs: int = 4,
    parameters: SalienceParameters = SalienceParameters(),
    out_dir=None,
    json_path=None,
    progress: bool = False,
    frames: tuple | None = None,
    supervision: str = 'ground-truth',
) -> dict:
    """
    Return the experiment of the module docstring; returns its JSON document.

    ``frames``: optional already loaded (reference, query) arrays instead of reading the
    folders. ``out_dir``: writes ``experiment.png`` (fold 0, first seed: PR curves and
    masks), ``runs.png`` (every run's figures per mask), ``salience.png``, ``mask.npy``
    (the deployed mask of fold 0, first seed: usable as ``--mask-file``), ``masks.npz``
    (every run's raw and deployed masks) and ``experiment.json``. ``supervision``
    "loop-closure": the learner and the guard get, instead of the ground truth, the places of the
    learning part's confident loop closures (:mod:`salience_ros.core.loop_closure`) found by the
    matcher with the uniform mask; queries without one are not trained on and have no correct
    template in validation.
    """
    from ..reporting.outputs import write_experiment, write_json
    from ..reporting.progress import Progress

    settings.check_supervision(supervision)

    check_arguments(
        folds=folds,
        seeds=seeds,
        seed=seed,
        tolerance=tolerance,
        epochs=epochs,
        validation_fraction=validation_fraction,
    )
    shipped = settings.shipped_matcher()
    pre, grid, options, seqslam = (
        shipped.preprocess, shipped.grid, shipped.options, shipped.seqslam
    )
    if frames is None:
        from ..io.images import list_images

        files = list_images(reference_dir), list_images(query_dir)
        count = min(len(f) for f in files)
    else:
        count = min(len(f) for f in frames)
    plans = plan_folds(count, folds=folds, validation_fraction=validation_fraction, ds=options.ds)
    if frames is None:
        reference = read_folder(reference_dir, options=pre, progress=progress, files=files[0])
        query = read_folder(query_dir, options=pre, progress=progress, files=files[1])
    else:
        reference, query = (np.asarray(f) for f in frames)
    seed_list = list(range(int(seed), int(seed) + int(seeds)))
    bar = Progress(
        _steps(plans, seeds=len(seed_list), epochs=epochs),
        label='experiment',
        unit='steps',
        enabled=progress,
    )

    def test(plan, mask) -> Evaluation:
        rows = plan['test']
        return evaluate(
            reference[rows],
            query[rows],
            grid=grid,
            options=options,
            mask=mask,
            tolerance=tolerance,
            keep_matrix=False,
            progress=bar.update,
        )

    runs, first, closures = [], None, []
    for plan in plans:
        train, learn = plan['train'], plan['learn']
        where = f'fold {plan["fold"] + 1}/{len(plans)}'
        places = np.arange(count)  # the ground truth: query i shows place i
        if supervision == 'loop-closure':
            bar.stage(f'{where}: loop closures')
            places, confident = loop_closure_places(
                reference, query, learn, grid=grid, options=options,
                threshold=float(seqslam['match_threshold']),
            )
            closures.append(
                {
                    'fold': plan['fold'],
                    'learning_frames': int(learn.size),
                    'confident': int(confident.sum()),
                    'right': int(np.sum(np.abs(places[learn] - learn)[confident] <= tolerance)),
                }
            )
        skipped = int(np.sum(places[train] < 0))
        train = train[places[train] >= 0]
        bar.stage(f'{where}: region differences')
        store = TemplateStore(grid, offsets=options.offsets)
        store.load_templates(reference[learn])
        gaps = [
            region_gap(store.region_differences(query[i]), np.abs(learn - places[i]) <= tolerance)
            for i in train
        ]
        gaps = np.array([g for g in gaps if g is not None])
        d_prime = discriminability_mask(gaps)
        validation = [
            ValidationSet(
                np.stack([store.region_differences(query[i]) for i in stretch]),
                (np.abs(places[stretch][:, None] - learn[None, :]) <= tolerance)
                & (places[stretch] >= 0)[:, None],
            )
            for stretch in plan['validation']
        ]
        validation_frames = sum(v.size for v in plan['validation'])
        # loop closures: each validation frame's place by uniform's confident closures (NaN none)
        labels = [np.where(places[v] >= 0, places[v], np.nan) for v in plan['validation']]
        bar.update(train.size + validation_frames + skipped * (1 + epochs * len(seed_list)))
        bar.stage(f'{where}: matching uniform, discriminability')
        fold_tests = {'uniform': test(plan, None), 'discriminability': test(plan, d_prime)}
        for run_seed in seed_list:
            bar.stage(f'{where}, seed {run_seed}: learning')
            start = time.perf_counter()
            learner = learn_salience(
                reference[learn],
                query[train],
                grid=grid,
                tolerance=tolerance,
                epochs=epochs,
                seed=run_seed,
                parameters=parameters,
                options=options,
                template_index=learn,
                query_index=places[train],
                progress=bar.update,
            )
            training_seconds = time.perf_counter() - start
            raw = learner.region_weights()
            if np.ptp(raw) == 0:
                raise ValueError(
                    f'the learned mask is uniform after {train.size} training frames x {epochs} '
                    f'epochs ({learner.iterations} iterations) in fold {plan["fold"]}: too few '
                    'training '
                    'frames for UCS to tell the regions apart; use a longer route, fewer --folds '
                    'or '
                    'more --epochs'
                )
            bar.stage(f'{where}, seed {run_seed}: guard')
            scored = []

            def score(mask):
                scored.append(validation_frames)
                bar.update(validation_frames)
                if supervision == 'loop-closure':  # no truth: more confident closures, none lost
                    return closure_score(
                        validation_matches(validation, mask, grid=grid, options=options),
                        labels,
                        template_places=learn,
                        threshold=float(seqslam['match_threshold']),
                        tolerance=tolerance,
                        speeds=(options.vmin, options.vmax),
                    )
                return validation_summary(validation, mask, grid=grid, options=options)

            start = time.perf_counter()
            decision = choose_mask(
                raw,
                score,
                positives=validation_frames
                if supervision == 'loop-closure'
                else sum(v.positives for v in validation),
            )
            guard_seconds = time.perf_counter() - start
            bar.update(
                validation_frames * (1 + len(BLEND_STEPS)) - sum(scored)
            )  # blends the guard did not need
            bar.stage(f'{where}, seed {run_seed}: matching the masks')
            masks = {
                'uniform': np.ones(grid.size, np.float32),
                'ucs': decision.mask,
                'ucs_raw': paper_mask('ucs', raw),
                'discriminability': d_prime,
            }
            masks.update(
                {
                    name: paper_mask(name, raw)
                    for name in PAPER_MASKS
                    if name not in ('uniform', 'ucs')
                }
            )
            tests = dict(fold_tests)
            for name in MASKS:
                if name in tests:
                    continue
                same = next((n for n in tests if np.array_equal(masks[n], masks[name])), None)
                tests[name] = tests[same] if same is not None else test(plan, masks[name])
                if same is not None:
                    bar.update(plan['test'].size)
            runs.append(
                {
                    'fold': plan['fold'],
                    'seed': run_seed,
                    'test_frames': [int(plan['test'][0]), int(plan['test'][-1])],
                    **{name: _summary(tests[name]) for name in MASKS},
                    'top_region_index': int(np.argmax(raw)),
                    'worst_region_index': int(np.argmin(raw)),
                    'mask_raw': [float(w) for w in masks['ucs_raw']],
                    'mask': [float(w) for w in decision.mask],
                    'guard': {
                        'alpha': decision.alpha,
                        'reason': decision.reason,
                        'validation_uniform': _validation_figures(decision.baseline),
                        'validation_chosen': _validation_figures(decision.chosen),
                        'seconds': guard_seconds,
                    },
                    'training_frames': int(train.size),
                    'validation_frames': int(sum(v.size for v in plan['validation'])),
                    'training_seconds': training_seconds,
                    'iterations': learner.iterations,
                    'frames_matched': learner.frames_matched,
                    'macro_classifiers': learner.macro_classifiers,
                }
            )
            if first is None:
                first = {
                    'plan': plan,
                    'masks': masks,
                    'curves': {n: tests[n].curve for n in MASKS},
                    'learner': learner,
                    'raw': raw,
                }
    bar.close()
    document = summarise(runs, grid=grid)
    document.update(
        {
            'folds': int(folds),
            'seeds': seed_list,
            'epochs': int(epochs),
            'tolerance': int(tolerance),
            'validation_fraction': float(validation_fraction),
            'frames': int(count),
            'threshold': {'mode': parameters.threshold_mode, 'value': parameters.threshold},
            'supervision': supervision,
        }
    )
    if closures:
        document['loop_closures'] = closures
    if out_dir is not None:
        plan = first['plan']
        document['written'] = [
            str(p)
            for p in write_experiment(
                out_dir,
                curves=first['curves'],
                masks=first['masks'],
                grid=grid,
                learned=first['raw'],
                deployed=first['masks']['ucs'],
                frame=query[plan['test'][0]],
                learner_state=first['learner'].state(),
                document=document,
                runs=runs,
                test=(int(plan['test'][0]), int(plan['test'][-1])),
                tolerance=tolerance,
            )
        ]
    if json_path is not None:
        write_json(document, json_path)
    return document


def summarise(runs: list[dict], *, grid: RegionGrid) -> dict:
    """
    Return the document's top level.

    Per mask mean/std/worst over ``runs``, gains, ratios, mask stability.
    """
    document: dict = {name: _statistics([run[name] for run in runs]) for name in MASKS}
    gains = {name: [run['ucs'][name] - run['uniform'][name] for run in runs] for name in FIGURES}
    document['ucs_gain'] = {
        name: {'mean': float(np.mean(v)), 'worst': float(np.min(v))} for name, v in gains.items()
    }
    ratios = [
        run['top_region']['auc'] / run['worst_region']['auc']
        if run['worst_region']['auc'] > 0
        else None
        for run in runs
    ]
    document['top_over_worst_auc'] = {
        'worst': None if any(r is None for r in ratios) or not ratios else float(min(ratios)),
        'runs': ratios,
    }  # None: the worst region's AUC is 0 (an infinite ratio; strict JSON has no Infinity)
    by_fold: dict[int, list[dict]] = {}
    for run in runs:
        by_fold.setdefault(run['fold'], []).append(run)
    raw = [
        _mean_difference([np.array(r['mask_raw']) for r in group]) for group in by_fold.values()
    ]
    deployed = [
        _mean_difference([np.array(r['mask']) for r in group]) for group in by_fold.values()
    ]
    document['mask_difference'] = {
        'raw': None if None in raw else float(np.mean(raw)),
        'deployed': None if None in deployed else float(np.mean(deployed)),
        'note': 'mean absolute difference per region between masks of the same fold learned with '
        'different seeds',
    }
    document['grid'] = [grid.rows, grid.cols]
    document['mask'] = runs[0]['mask']
    document['mask_raw'] = runs[0]['mask_raw']
    document['runs'] = runs
    document['training_seconds'] = float(np.mean([run['training_seconds'] for run in runs]))
    return document
