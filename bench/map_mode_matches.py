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
Where a map-mode run's recall at 100 % precision is decided: its matches by part of the pass.

For each ``salience-ros run -p mode:=map`` output folder (its ``place_match`` recording and
``templates.npz``) of a bag driven twice: the second pass's queries in ``--parts`` equal parts,
each with its correct matches (template within ``--tolerance-m`` of the query, by the bag's
ground truth), the highest score of a correct one and of a wrong one (scores: unitless margin,
higher = more distinct; recall at 100 % precision counts the correct matches above the highest
wrong one), and the run's highest-scoring wrong matches, each to a first-pass frame or to one of
the query's own pass (a frame matched to its own route further back: the pass aliases with
itself). Scored as ``salience-ros run`` scores it (``runner.scoring.score_run``).

``--closures``: also the run's confident loop closures (``core.loop_closure.confident_matches``
with ``--neighbours`` and the shipped threshold and speeds, what the learner trains on without
ground truth), right (a second-pass query to a first-pass frame within ``--tolerance-m``) or
wrong, and the loops they close (frames from the template to the query), with a sum over the
runs at the end.

    scripts/venv-run python bench/map_mode_matches.py --bag BAG [--reference-frames N] RUN ...
    scripts/venv-run python bench/map_mode_matches.py --bag BAG --closures [--neighbours 3] RUN ...
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from salience_ros.core.loop_closure import confident_matches  # noqa: E402
from salience_ros.io.ground_truth import frame_positions  # noqa: E402
from salience_ros.io.parameters import default_parameters  # noqa: E402
from salience_ros.runner.scoring import (  # noqa: E402
    Frames,
    load_template_stamps,
    place_templates,
    score_run,
    wrong_matches,
)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--bag', type=Path, required=True, help='the bag the runs replayed')
    parser.add_argument(
        '--reference-frames', type=int, default=None, help='frames of the first pass (half)'
    )
    parser.add_argument('--tolerance-m', type=float, default=5.0)
    parser.add_argument('--parts', type=int, default=3)
    parser.add_argument('--wrong', type=int, default=5, help='highest-scoring wrong matches shown')
    parser.add_argument(
        '--closures', action='store_true',
        help='the confident loop closures instead: right or wrong, and the loops they close',
    )
    parser.add_argument('--neighbours', type=int, default=3, help='with --closures')
    parser.add_argument('runs', type=Path, nargs='+', help='salience-ros run output folders')
    args = parser.parse_args(argv)
    if args.neighbours < 1:
        parser.error('--neighbours must be >= 1')
    for run in args.runs:
        for needed in ('place_match', 'templates.npz'):
            if not (run / needed).exists():
                parser.error(f'{run}: no {needed} (not a salience-ros run output folder)')
    if args.parts < 1 or args.tolerance_m <= 0.0:
        parser.error('--parts must be >= 1 and --tolerance-m > 0')
    frames = frame_positions(args.bag)
    reference = args.reference_frames or len(frames.stamps_ns) // 2
    frames = Frames(frames.stamps_ns, frames.positions)
    if args.closures:
        right, wrong = [], []
        for run in args.runs:
            loops = closure_loops(run, frames, reference=reference, args=args)
            if loops is None:
                continue
            print(f'{run}: {describe(*loops)}')
            right.append(loops[0])
            wrong.append(loops[1])
        if right:
            every = describe(np.concatenate(right), np.concatenate(wrong))
            print(f'all {len(right)} scored runs: {every}')
        return 0
    for run in args.runs:
        report(run, frames, reference=reference, args=args)
    return 0


def scored_run(run: Path, frames: Frames, *, reference: int, args) -> tuple:
    """Return the run's candidates (stamps, matches, scores), template stamps and score."""
    stamps, matches, scores = candidates(run / 'place_match')
    template_stamps = load_template_stamps(run / 'templates.npz')
    result = score_run(  # as salience-ros run scores it
        candidate_stamps=stamps, matches=matches, scores=scores, accepted_stamps=[],
        frames=frames, reference_frames=reference, template_stamps=template_stamps,
        template_learning=False, tolerance_m=args.tolerance_m, map_mode=True,
    )
    return (stamps, matches, scores), template_stamps, result


def closure_loops(run: Path, frames: Frames, *, reference: int, args) -> tuple | None:
    """
    Return the loops (frames) the run's right and its wrong confident loop closures close.

    Right as ``salience-ros run`` scores a match (a second-pass query, a first-pass template
    within ``--tolerance-m``); a first-pass query's closure is wrong. None: not scored.
    """
    (stamps, matches, scores), template_stamps, result = scored_run(
        run, frames, reference=reference, args=args
    )
    if result.correct is None:
        print(f'{run}: not scored: {result.why_unscored}')
        return None
    shipped = default_parameters('seqslam_node')
    confident = confident_matches(
        matches, scores, threshold=shipped['match_threshold'], neighbours=args.neighbours,
        speeds=(shipped['vmin'], shipped['vmax']),
    )
    query = place_templates(stamps, frames.stamps_ns)  # candidates come in arrival order too
    right = np.zeros(query.size, dtype=bool)
    right[query >= reference] = result.correct  # score_run's answers, in the same order
    placed = place_templates(template_stamps, frames.stamps_ns)
    known = (matches >= 0) & (matches < placed.size)
    template = np.where(known, placed[np.clip(matches, 0, placed.size - 1)], -1)
    confident &= (query >= 0) & (template >= 0)
    loops = query - template
    return loops[confident & right], loops[confident & ~right]


def describe(right, wrong) -> str:
    def span(loops):
        return f'loops {loops.min()} .. {loops.max()} frames' if loops.size else 'none'

    return (f'{right.size + wrong.size} confident loop closures, {right.size} right '
            f'({span(right)}), {wrong.size} wrong ({span(wrong)})')


def candidates(folder: Path) -> tuple:
    """Return the recorded candidates' (stamps ns, template indices, scores)."""
    from rosbags.highlevel import AnyReader

    rows = []
    with AnyReader([folder]) as reader:
        for connection, _, raw in reader.messages():
            if connection.topic.endswith('/candidates'):
                message = reader.deserialize(raw, connection.msgtype)
                stamp = message.header.stamp
                rows.append((stamp.sec * 10**9 + stamp.nanosec, message.point.x, message.point.y))
    data = np.array(rows, dtype=np.float64).reshape(-1, 3)
    return data[:, 0].astype(np.int64), data[:, 1].astype(np.int64), data[:, 2]


def report(run: Path, frames: Frames, *, reference: int, args) -> None:
    _, template_stamps, result = scored_run(run, frames, reference=reference, args=args)
    if result.correct is None:
        print(f'{run}: not scored: {result.why_unscored}')
        return
    index, score, correct = result.query_indices, result.scores, result.correct
    finite = np.isfinite(score)
    print(f'{run}: {result.queries} queries, {int(correct.sum())} correct')
    print(f'  {"queries":<12} {"correct":>8} {"best correct":>13} {"best wrong":>11}')
    for part in range(args.parts):
        low, high = part * result.queries // args.parts, (part + 1) * result.queries // args.parts
        inside = (index >= low) & (index < high) & finite

        def best(flags):
            return f'{score[flags].max():.3f}' if flags.any() else '-'

        print(f'  {f"{low}-{high - 1}":<12} {int((inside & correct).sum()):>8} '
              f'{best(inside & correct):>13} {best(inside & ~correct):>11}')
    placed = place_templates(template_stamps, frames.stamps_ns)
    for wrong in wrong_matches(result, placed, reference, most=args.wrong):
        print(f'  wrong: query {wrong.query} -> template {wrong.template} ({wrong.where()}), '
              f'score {wrong.score:.3f}')


if __name__ == '__main__':
    raise SystemExit(main())
