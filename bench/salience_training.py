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
Training time of the salience learner on Nordland, and the guard's cost.

Issue 5: all 2400 frames, < 60 s.

The paper's learner (UCS over the 3x6 regions, section 3.3) sees every winter frame
against the 2400 summer templates, ``--epochs`` passes in a seeded random order, as
``salience-ros experiment`` trains (there on the first half of the route only; a frame's
differences are computed once and kept for the later epochs, as ``learn_salience`` does).
Prints the time of the two parts measured in the same run: the template store's per-region
differences of each frame to every template (the learner's input) and the UCS updates, their total
against the 60 s target (lower is better), and the learned mask's best and worst region. The
training runs ``--rounds`` times on the UCS C kernels and as often on the numpy reference path, in
the same run, in alternating order (C first, then numpy first, ...), after an untimed pass that
computes every frame's differences once (so that the first training does not pay alone for
faulting in the memory of the cached differences); same seed and frame order, and both
must learn the same mask, which is checked. The C path's median time is shown against the numpy
path's (issue 16: at most half), and every round's ratio.

Then, in the same run, what ``learner_node`` pays for its guard (issue 13): a validation window of
the node's default ``validation_frames`` consecutive winter frames (their per-region differences
cached on entry, as the node does), the guard (:func:`salience_ros.core.guard.choose_mask` over
:func:`validation_summary`: the mask in force, uniform here, and the four blends towards the
learned weights, with seqslam_node's default options) per push, in ms (lower is better), beside
the training cost per iteration (differences + UCS update). At ``--rate 10`` with ``--learn 10``
the node evaluates once per wall-clock second: the guard's share of a core is its ms / 1000.

    scripts/venv-run python bench/salience_training.py [--nordland DIR] [--frames 2400] [--epochs
    2] [--repeats 3] [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import time

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')  # as learner_node runs (before numpy loads)

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from salience_ros.core.guard import choose_mask, validation_summary, ValidationSet  # noqa: E402
from salience_ros.core.regions import RegionGrid  # noqa: E402
from salience_ros.core.salience import SalienceLearner  # noqa: E402
from salience_ros.core.seqslam import TemplateStore  # noqa: E402
from salience_ros.core.ucs import kernels_available  # noqa: E402
from salience_ros.io import parameters as settings  # noqa: E402
from salience_ros.io.images import load_frames  # noqa: E402

TARGET_SECONDS = 60.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument(
        '--nordland', type=Path, default=ROOT.parent / 'shared' / 'data' / 'nordland'
    )
    parser.add_argument(
        '--frames', type=int, default=2400, help='frames of the route to train on (default 2400)'
    )
    parser.add_argument('--epochs', type=int, default=2)
    parser.add_argument(
        '--tolerance', type=int, default=2, help='a template within this many frames is correct'
    )
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument(
        '--repeats', type=int, default=3, help='guard evaluations timed (the median is shown)'
    )
    parser.add_argument(
        '--rounds',
        type=int,
        default=3,
        help='trainings per backend, in alternating order (the median is shown; default 3)',
    )
    args = parser.parse_args(argv)
    if args.rounds < 1 or args.epochs < 1 or args.frames < 1:
        parser.error('--rounds, --epochs and --frames must be at least 1')
    if not (args.nordland / 'summer').is_dir() or not (args.nordland / 'winter').is_dir():
        print(f'skipped: no Nordland frames at {args.nordland} (expected summer/ and winter/)')
        return 0
    camera, seqslam = (
        settings.default_parameters('camera_node'),
        settings.default_parameters('seqslam_node'),
    )
    window = int(settings.default_parameters('learner_node')['validation_frames'])
    options = settings.preprocess_options(camera)
    grid = RegionGrid(
        options.height,
        options.width,
        rows=int(seqslam['mask_rows']),
        cols=int(seqslam['mask_cols']),
    )
    templates = load_frames(args.nordland / 'summer', options=options, progress=False)[
        : args.frames
    ]
    queries = load_frames(args.nordland / 'winter', options=options, progress=False)[: args.frames]
    count = min(len(templates), len(queries))

    store = TemplateStore(
        grid, offsets=settings.seqslam_options(seqslam, width=options.width).offsets
    )
    store.load_templates(templates[:count])
    index = np.arange(count)
    backends = ('c', 'numpy') if kernels_available() == '' else ('numpy',)
    warm_up = [store.region_differences(query) for query in queries[:count]]  # untimed
    del warm_up
    rounds = {backend: [] for backend in backends}
    for number in range(args.rounds):  # the order alternates: neither backend always runs first
        for backend in backends[::-1] if number % 2 else backends:
            rounds[backend].append(train(store, queries, index, grid, backend=backend, args=args))
    runs = {backend: median_run(results) for backend, results in rounds.items()}
    learner, differences_seconds, ucs_seconds, total, training_cpu = runs[
        'c' if 'c' in runs else 'numpy'
    ]
    weights = learner.region_weights()
    guard = guard_cost(
        store,
        queries[count - window:count],
        np.arange(count - window, count),
        index,
        weights,
        grid=grid,
        options=settings.seqslam_options(seqslam, width=options.width),
        tolerance=args.tolerance,
        repeats=args.repeats,
    )
    print(
        f'salience learner on Nordland summer -> winter: {count} frames x {args.epochs} epochs, '
        f'{learner.iterations} UCS iterations, grid {grid.rows}x{grid.cols}'
    )
    print(f'{"part":<28} ' + ' '.join(f'{b + " s":>9}' for b in runs))
    for label, column in (('region differences (SAD)', 1), ('UCS updates', 2), ('total', 3)):
        print(f'{label:<28} ' + ' '.join(f'{run[column]:>9.2f}' for run in runs.values()))
    print(f'total: {total / TARGET_SECONDS:.3f}x the {TARGET_SECONDS:.0f} s target')
    if 'c' in runs:
        same = np.array_equal(
            runs['c'][0].region_weights(), runs['numpy'][0].region_weights()
        ) and all(
            np.array_equal(a, b)
            for a, b in zip(runs['c'][0].state().values(), runs['numpy'][0].state().values())
        )
        print(
            f'C kernels / numpy path, same run (medians of {args.rounds} rounds): total '
            f'{runs["c"][3] / runs["numpy"][3]:.2f}x, UCS updates '
            f'{runs["c"][2] / runs["numpy"][2]:.2f}x (lower is better); '
            f'learners identical: {"yes" if same else "NO"}'
        )
        for number, (c_run, numpy_run) in enumerate(zip(rounds['c'], rounds['numpy']), 1):
            first = 'numpy' if number % 2 == 0 else 'c'
            print(
                f'  round {number} ({first} first): total {c_run[3]:.2f} / {numpy_run[3]:.2f} s '
                f'= {c_run[3] / numpy_run[3]:.2f}x, UCS updates {c_run[2]:.2f} / '
                f'{numpy_run[2]:.2f} s = {c_run[2] / numpy_run[2]:.2f}x'
            )
    print(
        f'learned mask: best region {int(np.argmax(weights))} ({weights.max():.2f}), '
        f'worst region {int(np.argmin(weights))} ({weights.min():.2f})'
    )
    iterations = max(learner.iterations, 1)
    print()
    print(
        f'learner_node costs, {count} templates, validation window {window} frames '
        f"(learner_node's default validation_frames):"
    )
    print(f'{"part":<44} {"wall ms":>9} {"CPU ms":>9}')
    wall_ms, cpu_ms = (
        1000.0 * (differences_seconds + ucs_seconds) / iterations,
        1000.0 * training_cpu / iterations,
    )
    print(f'{"training iteration (differences + UCS)":<44} {wall_ms:>9.2f} {cpu_ms:>9.2f}')
    print(
        f'{"validation frame entering the window":<44} {1000.0 * guard["entry_s"] / window:>9.2f} '
        f'{1000.0 * guard["entry_cpu_s"] / window:>9.2f}'
    )
    label = f'guard per push (window + {guard["masks"]} masks)'
    print(f'{label:<44} {1000.0 * guard["push_s"]:>9.1f} {1000.0 * guard["push_cpu_s"]:>9.1f}')
    print(f'guard decision (cost only: these frames were trained on): {guard["reason"]}')
    return 0


def train(store, queries, index, grid, *, backend, args):
    """
    Train one learner on ``backend``; return it with its seconds.

    (learner, differences seconds, UCS seconds, total seconds, CPU seconds).
    """
    start = time.perf_counter()
    learner = SalienceLearner(grid, seed=args.seed, backend=backend)
    order = np.random.default_rng(args.seed)
    differences_seconds = ucs_seconds = 0.0
    cpu_start = time.process_time()
    inputs = [None] * index.size
    for _ in range(args.epochs):
        for i in order.permutation(index.size).tolist():
            began = time.perf_counter()
            if inputs[i] is None:  # as learn_salience: a frame's differences do not change
                inputs[i] = store.region_differences(queries[i])
            middle = time.perf_counter()
            learner.train(inputs[i], np.abs(index - i) <= args.tolerance)
            differences_seconds += middle - began
            ucs_seconds += time.perf_counter() - middle
    total = time.perf_counter() - start
    return learner, differences_seconds, ucs_seconds, total, time.process_time() - cpu_start


def median_run(results: list) -> tuple:
    """Return the run of ``results`` (as :func:`train` returns them) with the median total."""
    ordered = sorted(results, key=lambda run: run[3])
    return ordered[(len(ordered) - 1) // 2]


def guard_cost(
    store, frames, places, template_places, weights, *, grid, options, tolerance, repeats
):
    """
    Time the caching of the window's per-region differences and one guard evaluation.

    Seconds (wall and CPU) to cache the window's per-region differences, and the median seconds of
    one guard evaluation (build the ValidationSet, score the mask in force and every blend,
    decide).
    """
    began, cpu = time.perf_counter(), time.process_time()
    differences = [store.region_differences(frame) for frame in frames]
    entry_s, entry_cpu_s = time.perf_counter() - began, time.process_time() - cpu
    times, cpu_times, decision, masks = [], [], None, 0
    for _ in range(max(1, repeats)):
        began, cpu = time.perf_counter(), time.process_time()
        validation = ValidationSet(
            np.stack(differences), np.abs(places[:, None] - template_places[None, :]) <= tolerance
        )
        scored = []

        def score(mask):
            scored.append(mask)
            return validation_summary(
                validation, mask, grid=grid, options=options, backend=store.backend
            )

        decision = choose_mask(weights, score)
        times.append(time.perf_counter() - began)
        cpu_times.append(time.process_time() - cpu)
        masks = len(scored)
    return {
        'entry_s': entry_s,
        'entry_cpu_s': entry_cpu_s,
        'push_s': float(np.median(times)),
        'push_cpu_s': float(np.median(cpu_times)),
        'masks': masks,
        'reason': decision.reason,
    }


if __name__ == '__main__':
    raise SystemExit(main())
