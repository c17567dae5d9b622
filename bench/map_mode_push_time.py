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
How early a mask must come in map mode to lift recall at 100 % precision on the second loop.

Runs the shipped camera_node preprocessing and seqslam_node matcher in map mode (match each
frame against the earlier ones but the ``exclude_recent`` newest, then store it) over bags of a
route driven twice, offline and deterministic, with the uniform mask until a given query of the
second pass and another mask from that query on: what a live learner's push does, at a chosen
moment. Scored as ``salience-ros run`` scores a map-mode run (``runner.scoring.score_run``: the
second pass against the first, 5 m). Masks: ``uniform``, ``horizon`` (the middle row of the 3x6
grid alone, a ceiling chosen with the ground truth), ``adjacency`` (what ``learner_node``'s
``salience_source: adjacency`` learns from the frames before the push, in order, as it does:
:class:`~salience_ros.core.adjacency.AdjacencySalience`; no ground truth, no loop closure) and any
``--mask NAME=w1,...,w18``.

``--random-masks N``: the noise floor of a push. N masks drawn at random (each weight uniform in
``[1 - --random-spread, 1]``, the largest set to 1, as a learner's mask is scaled), each pushed
at each ``--push-at``; per push point the change over uniform in each figure (higher is better):
mean, lowest and highest, and in how many masks lower / higher. A live run's change smaller
than that spread is what any mask of that size does, not a finding.

    scripts/venv-run python bench/map_mode_push_time.py BAG [BAG ...] [--push-at 0 100 200] \
        [--random-masks 20 --random-spread 0.125]
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from salience_ros.core.adjacency import AdjacencySalience  # noqa: E402
from salience_ros.core.preprocess import preprocess  # noqa: E402
from salience_ros.core.regions import validate_mask  # noqa: E402
from salience_ros.core.seqslam.matcher import SeqSLAMMatcher  # noqa: E402
from salience_ros.io.bags import BagError  # noqa: E402
from salience_ros.io.ground_truth import frame_positions  # noqa: E402
from salience_ros.io.image_bags import bag_images  # noqa: E402
from salience_ros.io.parameters import shipped_matcher  # noqa: E402
from salience_ros.runner.scoring import Frames, score_run  # noqa: E402


def builtin_masks(rows: int, cols: int) -> dict[str, np.ndarray | None]:
    """
    Return the uniform, middle-row (horizon band) and adjacency masks of a rows x cols grid.

    The adjacency mask is None: :func:`map_mode_run` learns it as the frames come.
    """
    horizon = np.zeros((rows, cols))
    horizon[rows // 2] = 1.0
    return {'uniform': np.ones(rows * cols), 'horizon': horizon.ravel(), 'adjacency': None}


def bag_frames(bag: Path, shipped) -> np.ndarray:
    """Return the bag's camera images as processed frames, in replay order."""
    return np.array([preprocess(image, options=shipped.preprocess) for image in bag_images(bag)])


def map_mode_run(frames: np.ndarray, shipped, *, mask, push_at: int) -> tuple:
    """
    Match every frame in map mode, the uniform mask before frame ``push_at``, ``mask`` after.

    ``mask`` None: the adjacency weights of the frames before ``push_at`` (as learner_node's
    ``salience_source: adjacency``: each frame against the two before it and the frames it meets).
    Returns per frame (template index, score): score a unitless margin, higher = more distinct,
    NaN for a partial sequence; (-1, NaN) before any template could be met; and the mask pushed.
    """
    matcher = SeqSLAMMatcher(shipped.grid, options=shipped.options)
    exclude = int(shipped.seqslam['exclude_recent'])
    salience = AdjacencySalience(shipped.grid.size) if mask is None else None
    templates, scores = np.full(len(frames), -1), np.full(len(frames), np.nan)
    for index, frame in enumerate(frames):
        if index == push_at:
            mask = salience.weights() if salience is not None else mask
            matcher.set_mask(mask)
        if salience is not None and index < push_at and index > exclude:
            salience.add_frame(matcher.region_differences(frame), exclude_recent=exclude)
        match = matcher.match(frame, exclude_recent=exclude)
        if match is not None:
            templates[index], scores[index] = match.template_index, match.score
        matcher.add_template(frame)
    return templates, scores, mask


def score(templates, scores, frames: Frames, *, reference: int):
    """Score the second pass as ``salience-ros run`` does (map mode, 5 m)."""
    queries = np.arange(reference, len(frames.stamps_ns))
    answered = queries[templates[queries] >= 0]
    return score_run(
        candidate_stamps=frames.stamps_ns[answered], matches=templates[answered],
        scores=scores[answered], accepted_stamps=[], frames=frames, reference_frames=reference,
        template_stamps=frames.stamps_ns, template_learning=False, tolerance_m=5.0,
        map_mode=True,
    )


def parse_mask(text: str, regions: int) -> tuple[str, np.ndarray]:
    name, _, weights = text.partition('=')
    if not name or not weights:
        raise ValueError(f'--mask must be NAME=w1,...,w{regions}, got {text!r}')
    return name, validate_mask([float(w) for w in weights.split(',')], regions=regions)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('bags', type=Path, nargs='+', help='bags of a route driven twice')
    parser.add_argument(
        '--push-at', type=int, nargs='+', default=[0, 50, 100, 150, 200],
        help='second-pass queries from which the mask applies (0 = the whole second pass)',
    )
    parser.add_argument(
        '--mask', action='append', default=[], metavar='NAME=w1,...,w18',
        help='another mask to push (repeatable); uniform, horizon and adjacency always run',
    )
    parser.add_argument('--random-masks', type=int, default=0, metavar='N',
                        help='also N random masks near uniform (the noise floor of a push)')
    parser.add_argument('--random-spread', type=float, default=0.125, metavar='S',
                        help='random weights uniform in [1 - S, 1] (0 < S <= 1)')
    args = parser.parse_args(argv)
    if args.random_masks < 0:
        parser.error(f'--random-masks must be >= 0, got {args.random_masks}')
    if not 0 < args.random_spread <= 1:
        parser.error(f'--random-spread must be in (0, 1], got {args.random_spread}')
    shipped = shipped_matcher()
    masks = builtin_masks(shipped.grid.rows, shipped.grid.cols)
    try:
        masks.update(parse_mask(text, shipped.grid.size) for text in args.mask)
    except ValueError as exc:
        parser.error(str(exc))
    if any(at < 0 for at in args.push_at):
        parser.error('--push-at: second-pass queries are >= 0')
    for bag in args.bags:
        if not bag.exists():
            parser.error(f'{bag}: no such bag')
    print(f'{"bag":<12} {"mask":<10} {"push at":>8} {"R@100P":>7} {"AUC":>6} {"R@1":>6}  '
          'highest wrong (query: score)')
    for bag in args.bags:
        try:
            frames = bag_frames(bag, shipped)
            positions = frame_positions(bag)
        except BagError as exc:
            print(f'{bag}: {exc}', file=sys.stderr)
            return 2
        placed = Frames(positions.stamps_ns, positions.positions)
        reference = len(frames) // 2
        uniform = None
        for name, mask in masks.items():
            for at in [0] if name == 'uniform' else args.push_at:
                templates, scores, pushed = map_mode_run(
                    frames, shipped, mask=mask, push_at=reference + at
                )
                result = score(templates, scores, placed, reference=reference)
                s, wrong = result.summary, result.highest_wrong
                if name == 'uniform':
                    uniform = s
                worst = '-' if wrong is None else f'{wrong.query}: {wrong.score:.3f}'
                print(f'{bag.name:<12} {name:<10} {at if name != "uniform" else "-":>8} '
                      f'{s.recall_at_100p:>7.3f} {s.auc:>6.3f} {s.recall_at_1:>6.3f}  {worst}'
                      + ('' if mask is not None
                         else f'  mask {np.round(pushed.astype(float), 2).tolist()}'))
        if args.random_masks:
            noise_floor(bag.name, frames, placed, shipped, uniform, reference=reference,
                        push_at=args.push_at, count=args.random_masks, spread=args.random_spread)
    return 0


FIGURES = ('recall_at_100p', 'auc', 'recall_at_1')


def random_masks(count: int, regions: int, *, spread: float, seed: int = 0) -> np.ndarray:
    """Return ``count`` masks, each weight uniform in [1 - spread, 1], the largest 1."""
    masks = np.random.default_rng(seed).uniform(1.0 - spread, 1.0, (count, regions))
    return masks / masks.max(axis=1, keepdims=True)


def noise_floor(name, frames, placed, shipped, uniform, *, reference, push_at, count, spread):
    """Print, per push point, the change random near-uniform masks make over uniform."""
    masks = random_masks(count, shipped.grid.size, spread=spread)
    print(f'\n{name}: {count} random masks, weights in [{1 - spread:g}, 1], change over uniform: '
          'mean (lowest .. highest); masks lower / higher')
    for at in push_at:
        changes = np.array([
            [getattr(summary, f) - getattr(uniform, f) for f in FIGURES]
            for summary in (
                score(*map_mode_run(frames, shipped, mask=mask, push_at=reference + at)[:2],
                      placed, reference=reference).summary
                for mask in masks
            )
        ])
        cells = [
            f'{label} {c.mean():+.3f} ({c.min():+.3f} .. {c.max():+.3f}); '
            f'{int((c < -1e-9).sum())} / {int((c > 1e-9).sum())}'
            for label, c in zip(('R@100P', 'AUC', 'R@1'), changes.T)
        ]
        print(f'  push at {at:>3}: ' + '   '.join(cells))


if __name__ == '__main__':
    raise SystemExit(main())
