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
``salience-ros advise-fov``: where to point a camera with a limited field of view (paper 5.1).

Protocol:

1. Load both folders (shipped camera / seqslam defaults); frame ``i`` of the query folder shows
   the place of frame ``i`` of the reference folder.
2. The first ``--learn-fraction`` of the route is the learning part, the rest is held out.
3. The salience learner (ground truth: templates within ``--tolerance`` frames) learns on the
   learning part, ``--epochs`` passes, seed ``--seed``.
4. Every window of whole regions with at most ``--max-regions`` regions is matched with only its
   regions (its binary mask) on the learning part and on the held-out part.
5. The recommended window is chosen on the learning part: of the windows whose PR AUC there (the
   guard's objective) is within ``TIE_MARGIN`` of the best, the smallest (then the higher learned
   salience). Its held-out figures are what to expect; it is given as a camera_node ``roi`` in
   input pixels.

The JSON document lists the ``windows`` best first by held-out matching (recall at 100%
precision, then AUC), each with its ``regions``, ``roi``, ``recall_at_100p``, ``auc``,
``recall_at_1``, its learning-part figures and learned ``salience``; and ``recommended``.
"""

from __future__ import annotations

from pathlib import Path
import time

import numpy as np

from .options import add_learning_arguments, read_folder
from ..core.field_of_view import (
    region_windows,
    score_windows,
    Window,
    window_roi,
    window_salience,
)
from ..core.guard import objective, ValidationSet
from ..core.loop_closure import loop_closure_places
from ..core.salience import learn_salience
from ..core.seqslam import TemplateStore
from ..io import parameters as settings

#: PR AUC differences on the learning part below this are ties (its noise between neighbouring
#: windows); a smaller window that ties is the better advice for a limited field of view.
TIE_MARGIN = 0.01

HELP = 'recommend a limited field of view: rank camera windows of whole regions by matching'
DESCRIPTION = (
    'Learn region salience on the first part of the route (reference images as templates, query '
    'images with ground truth: same index = same place within --tolerance frames), match with '
    'only each window of whole regions (1 region, 1x2, 2x2, a row, ...) on the learning part and '
    'on the held-out rest, and recommend the best window on the learning part as a camera_node '
    'roi, with its held-out recall.'
)


def add_arguments(parser) -> None:
    parser.add_argument('--reference', required=True, metavar='DIR')
    parser.add_argument('--query', required=True, metavar='DIR')
    parser.add_argument(
        '--max-regions',
        type=int,
        metavar='K',
        help='largest window, in regions (default: up to the whole grid)',
    )
    parser.add_argument(
        '--learn-fraction',
        type=float,
        default=0.5,
        metavar='F',
        help='share of the route (its start) to learn and choose on; the rest is held out '
        '(default 0.5)',
    )
    parser.add_argument('--seed', type=int, default=0, help="the learner's seed (default 0)")
    parser.add_argument(
        '--supervision',
        choices=settings.SUPERVISIONS,
        default='ground-truth',
        help='what tells the learner and the choice the correct templates on the learning part: '
        "the ground truth (same index), or the matcher's own confident loop closures (the "
        'ground truth then only scores the held-out part); default ground-truth',
    )
    add_learning_arguments(parser, epochs=2, out='advise-fov')


def check_arguments(*, max_regions, learn_fraction: float, epochs: int, seed: int) -> None:
    """Raise ValueError naming the first argument that cannot be used."""
    if max_regions is not None and max_regions < 1:
        raise ValueError(f'--max-regions must be an integer >= 1, got {max_regions}')
    if not 0.0 < learn_fraction < 1.0:
        raise ValueError(f'--learn-fraction must be in (0, 1), got {learn_fraction}')
    if int(epochs) != epochs or epochs < 1:
        raise ValueError(f'--epochs must be an integer >= 1, got {epochs}')
    if int(seed) != seed or seed < 0:
        raise ValueError(f'--seed must be an integer >= 0, got {seed}')


def main(args) -> int:
    from ..io.files import check_writable
    from ..io.images import list_images

    check_arguments(
        max_regions=args.max_regions,
        learn_fraction=args.learn_fraction,
        epochs=args.epochs,
        seed=args.seed,
    )
    out = Path(args.out) if args.out else Path('out') / time.strftime('advise-fov-%Y%m%d-%H%M%S')
    check_writable(out, what='--out', folder=True)
    if args.json:
        check_writable(args.json, what='--json')
    files = list_images(args.reference), list_images(args.query)
    document = advise(
        files[0],
        files[1],
        max_regions=args.max_regions,
        learn_fraction=args.learn_fraction,
        tolerance=args.tolerance,
        epochs=args.epochs,
        seed=args.seed,
        progress=not args.quiet,
        supervision=args.supervision,
    )
    from ..reporting.figures import plot_windows
    from ..reporting.outputs import write_json
    from ..reporting.tables import format_windows_table

    write_json(document, out / 'advise_fov.json')
    if args.json:
        write_json(document, args.json)
    from ..io.images import read_image

    plot_windows(read_image(files[0][len(files[0]) // 2]), document, out / 'windows.png')
    print(format_windows_table(document))
    print(
        f'wrote {out}/ (advise_fov.json, windows.png)' + (f' and {args.json}' if args.json else '')
    )
    return 0


def _summary(summary) -> dict:
    return {
        'recall_at_100p': float(summary.recall_at_100p),
        'auc': float(summary.auc),
        'recall_at_1': float(summary.recall_at_1),
    }


def _validation(
    reference, query, rows, places, *, grid, options, tolerance, progress
) -> ValidationSet:
    """Return the part ``rows`` as a ValidationSet; ``places``: each query's place, -1 unknown."""
    store = TemplateStore(grid, offsets=options.offsets)
    store.load_templates(reference[rows])
    differences = []
    for i in rows:
        differences.append(store.region_differences(query[i]))
        progress()
    known = places[rows] >= 0
    correct = (np.abs(places[rows][:, None] - rows[None, :]) <= tolerance) & known[:, None]
    return ValidationSet(np.stack(differences), correct)


def advise(
    reference_files,
    query_files,
    *,
    max_regions: int | None = None,
    learn_fraction: float = 0.5,
    tolerance: int = 2,
    epochs: int = 2,
    seed: int = 0,
    progress: bool = False,
    frames: tuple | None = None,
    supervision: str = 'ground-truth',
) -> dict:
    """
    Return the document of the module docstring.

    ``supervision`` "loop-closure": the learning part's places come from its confident loop
    closures (:func:`~salience_ros.core.loop_closure.loop_closure_places`) for the learner and
    the choice; the held-out part is scored by the ground truth.

    ``reference_files`` / ``query_files``: the folders' images, in order (their first image's
    size is the camera's); ``frames``: optional already preprocessed (reference, query) arrays
    instead of reading the files.
    """
    from ..io.images import read_image
    from ..reporting.progress import Progress

    check_arguments(
        max_regions=max_regions, learn_fraction=learn_fraction, epochs=epochs, seed=seed
    )
    settings.check_supervision(supervision)
    shipped = settings.shipped_matcher()
    pre, grid, options = shipped.preprocess, shipped.grid, shipped.options
    count = min(len(reference_files), len(query_files))
    split = int(round(learn_fraction * count))
    if split <= options.ds or count - split <= options.ds:
        raise ValueError(
            f'{count} frames with --learn-fraction {learn_fraction} leave {split} learning and '
            f'{count - split} held-out frames; each part needs more than ds={options.ds}'
        )
    windows = region_windows(grid, max_regions=max_regions)
    image = read_image(reference_files[0])
    input_size = (int(image.shape[1]), int(image.shape[0]))
    if frames is None:
        reference = read_folder(
            Path(reference_files[0]).parent,
            options=pre,
            progress=progress,
            files=list(reference_files[:count]),
        )
        query = read_folder(
            Path(query_files[0]).parent,
            options=pre,
            progress=progress,
            files=list(query_files[:count]),
        )
    else:
        reference, query = (np.asarray(f)[:count] for f in frames)
    learn, held_out = np.arange(split), np.arange(split, count)
    bar = Progress(
        epochs * learn.size + count + 2 * len(windows),
        label='advise-fov',
        unit='steps',
        enabled=progress,
    )
    truth = np.arange(count)  # the ground truth: query i shows place i
    places = truth
    if supervision == 'loop-closure':
        bar.stage('loop closures')
        places, _ = loop_closure_places(
            reference, query, learn, grid=grid, options=options,
            threshold=float(shipped.seqslam['match_threshold']),
        )
        places[held_out] = truth[held_out]
    trained = learn[places[learn] >= 0]
    bar.stage('learning salience')
    learner = learn_salience(
        reference[learn],
        query[trained],
        grid=grid,
        tolerance=tolerance,
        epochs=epochs,
        seed=seed,
        options=options,
        template_index=learn,
        query_index=places[trained],
        progress=bar.update,
    )
    bar.update(epochs * (learn.size - trained.size))
    weights = learner.region_weights()
    bar.stage('region differences')
    parts = {
        name: _validation(
            reference, query, rows, places, grid=grid, options=options, tolerance=tolerance,
            progress=bar.update,
        )
        for name, rows in (('learning', learn), ('held_out', held_out))
    }
    bar.stage('matching each window')
    scored = {}
    for name, validation in parts.items():
        scored[name] = score_windows(windows, validation, grid=grid, options=options)
        bar.update(len(windows))
    bar.close()
    whole = [Window(0, 0, grid.rows, grid.cols)]
    uniform = {
        name: _summary(score_windows(whole, v, grid=grid, options=options)[0])
        for name, v in parts.items()
    }
    entries = []
    for k, window in enumerate(windows):
        entries.append(
            {
                'regions': window.regions(grid),
                'shape': window.shape,
                'roi': list(window_roi(window, grid, input_size=input_size, roi=pre.roi)),
                **_summary(scored['held_out'][k]),
                'learning_part': _summary(scored['learning'][k]),
                'salience': window_salience(window, weights, grid),
                'area_fraction': float(grid.pixel_counts[window.regions(grid)].sum() / grid.height
                                       / grid.width),
            }
        )
    learned = [objective(summary) for summary in scored['learning']]
    near = [k for k in range(len(windows)) if learned[k] >= max(learned) - TIE_MARGIN]
    chosen = min(near, key=lambda k: (len(windows[k].regions(grid)), -entries[k]['salience'], k))
    recommended = dict(entries[chosen])
    recommended['reason'] = (
        f'the smallest of the {len(near)} windows within {TIE_MARGIN} of the best PR AUC on the '
        f'learning part ({max(learned):.3f}; this one {learned[chosen]:.3f}), of {len(windows)}'
    )
    ranked = sorted(entries, key=lambda e: (-e['recall_at_100p'], -e['auc']))
    worst = min(entries, key=lambda e: e['auc'])
    return {
        'frames': count,
        'learning_frames': int(learn.size),
        'held_out_frames': int(held_out.size),
        'grid': [grid.rows, grid.cols],
        'input_size': list(input_size),
        'camera_roi': None if pre.roi is None else [int(v) for v in pre.roi],
        'max_regions': max_regions,
        'tolerance': int(tolerance),
        'epochs': int(epochs),
        'seed': int(seed),
        'supervision': supervision,
        'learning_frames_trained': int(trained.size),
        'salience': [float(w) for w in weights],
        'whole_view': uniform,
        'windows': ranked,
        'recommended': recommended,
        'worst': worst,
    }
