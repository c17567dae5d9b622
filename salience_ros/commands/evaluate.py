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

"""``salience-ros evaluate``: online SeqSLAM over two image folders, scored, with figures."""

from __future__ import annotations

from pathlib import Path
import sys

from .options import add_matcher_arguments, frames, matcher_setup, read_folder

HELP = 'match a query image folder against a reference folder and score it'
DESCRIPTION = (
    'Run the online SeqSLAM matcher with the reference images as templates, one query '
    'frame at a time, and report recall at 100%% precision, PR AUC and recall@1. '
    'Images are taken in file-name order; the same index is the same place unless '
    '--ground-truth says otherwise.'
)


def add_arguments(parser) -> None:
    parser.add_argument(
        '--reference', required=True, metavar='DIR', help='folder of reference (template) images'
    )
    parser.add_argument('--query', required=True, metavar='DIR', help='folder of query images')
    parser.add_argument(
        '--ground-truth', metavar='CSV', help="CSV of 'query,reference' index pairs (0-based)"
    )
    parser.add_argument(
        '--tolerance',
        type=frames,
        nargs='+',
        default=[2],
        metavar='FRAMES',
        help='a match within this many frames of the truth is correct; more values add '
        'table rows, the first is used for files (default 2)',
    )
    parser.add_argument(
        '--out', metavar='DIR', help='write pr_curve.png, matches.csv, difference_matrix.png here'
    )
    parser.add_argument('--json', metavar='PATH', help='write the figures as JSON')
    parser.add_argument('--quiet', action='store_true', help='no progress bars')
    add_matcher_arguments(parser)


def _truth(args, *, templates: int, queries: int):
    """
    Return the true template of every query.

    ``--ground-truth``, else the same index (queries beyond the last template have no true match);
    notes on stderr say which queries have none.
    """
    import numpy as np

    from ..io.ground_truth import read_ground_truth

    if args.ground_truth:
        truth = read_ground_truth(args.ground_truth, queries=queries, templates=templates)
        missing = int(np.sum(truth < 0))
        if missing:
            print(
                f'note: {args.ground_truth} names {queries - missing} of the {queries} query '
                'frames; the other '
                f'{missing} count as having no true match',
                file=sys.stderr,
            )
        return truth
    truth = np.arange(queries)
    if templates != queries:
        beyond = max(queries - templates, 0)
        print(
            f'note: {templates} reference and {queries} query images; same index = same place'
            + (f', the last {beyond} queries have no true match' if beyond else ''),
            file=sys.stderr,
        )
        truth[truth >= templates] = -1
    return truth


def main(args) -> int:
    from ..core.evaluation import evaluate
    from ..io.files import check_writable
    from ..io.images import list_images
    from ..reporting.outputs import write_json, write_outputs
    from ..reporting.progress import Progress
    from ..reporting.tables import format_evaluation_table

    # every argument, file and output is checked before the first image is read
    setup = matcher_setup(args)
    pre, options = setup.preprocess, setup.options
    if args.out:
        check_writable(args.out, what='--out', folder=True)
    if args.json:
        check_writable(args.json, what='--json')
    reference_files, query_files = list_images(args.reference), list_images(args.query)
    truth = _truth(args, templates=len(reference_files), queries=len(query_files))
    templates = read_folder(
        args.reference, options=pre, progress=not args.quiet, files=reference_files
    )
    queries = read_folder(args.query, options=pre, progress=not args.quiet, files=query_files)
    bar = Progress(len(queries), label='matching', enabled=not args.quiet)
    first = evaluate(
        templates,
        queries,
        grid=setup.grid,
        options=options,
        mask=setup.mask,
        truth=truth,
        tolerance=args.tolerance[0],
        keep_matrix=args.out is not None,
        progress=bar.update,
    )
    bar.close()
    rows = [(f'tolerance {first.tolerance}', first)]
    for tolerance in args.tolerance[1:]:
        rows.append((f'tolerance {tolerance}', first.at_tolerance(tolerance)))
    print(
        f'reference {args.reference} ({len(templates)} templates) -> query {args.query} '
        f'({len(queries)} frames); {pre.width}x{pre.height}, patch {pre.patch_side}, ds '
        f'{options.ds}'
    )
    print(format_evaluation_table(rows))
    if args.out:
        for path in write_outputs(
            first, args.out, title=f'{Path(args.reference).name} -> {Path(args.query).name}'
        ):
            print(f'wrote {path}')
    if args.json:
        write_json(first.figures() | {'by_tolerance': [ev.figures() for _, ev in rows]}, args.json)
        print(f'wrote {args.json}')
    return 0
