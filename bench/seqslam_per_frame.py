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
Milliseconds per query frame of the online matcher against the number of templates.

Beside it, measured in the same run on the same frames: a naive numpy baseline
(float conversion and per-pixel weighted mean absolute difference against every
template, the textbook eq. 2). Prints the ratio naive / ours (higher is better).

    scripts/venv-run python bench/seqslam_per_frame.py [--templates 1000 10000 100000] [--size
    48x16]
"""

from __future__ import annotations

import argparse
from pathlib import Path
import statistics
import sys
import time

import numpy as np

sys.path.insert(
    0, str(Path(__file__).resolve().parents[1])
)  # this checkout, not an installed copy
from salience_ros.core.regions import RegionGrid  # noqa: E402
from salience_ros.core.seqslam import SeqSLAMMatcher, SeqSLAMOptions  # noqa: E402


def naive_difference(templates: np.ndarray, query: np.ndarray, weights: np.ndarray) -> np.ndarray:
    difference = np.abs(templates.astype(np.float32) - query.astype(np.float32)) * weights
    return difference.sum(axis=(1, 2)) / weights.sum() / 32.0


def timed(function, repeats: int) -> list[float]:
    times = []
    for k in range(repeats):
        start = time.perf_counter()
        function(k)
        times.append(1000.0 * (time.perf_counter() - start))
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--templates', type=int, nargs='+', default=[1000, 10000, 100000])
    parser.add_argument('--size', default='48x16', help='frame WIDTHxHEIGHT (paper 48x16)')
    parser.add_argument('--frames', type=int, default=50, help='query frames timed per size')
    parser.add_argument('--ds', type=int, default=SeqSLAMOptions().ds)
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split('x'))
    grid = RegionGrid(height, width)
    rng = np.random.default_rng(0)
    mask = rng.random(grid.size).astype(np.float32) + 0.1
    weights = grid.expand(mask)
    print(
        f'frames {width}x{height}, 3x6 regions with a mask, ds {args.ds}, {args.frames} query '
        'frames each'
    )
    print(
        f'{"templates":>10} {"ours diff ms":>13} {"ours match ms":>14} {"naive diff ms":>14} '
        f'{"naive/ours diff":>16}'
    )
    for count in args.templates:
        templates = rng.integers(0, 256, (count, height, width), dtype=np.uint8)
        queries = rng.integers(0, 256, (args.frames, height, width), dtype=np.uint8)
        matcher = SeqSLAMMatcher(grid, options=SeqSLAMOptions(ds=args.ds), mask=mask)
        matcher.load_templates(templates)
        ours_diff = timed(lambda k: matcher.difference_column(queries[k]), args.frames)
        ours_match = timed(lambda k: matcher.match(queries[k]), args.frames)
        naive = timed(
            lambda k: naive_difference(templates, queries[k], weights), max(5, args.frames // 5)
        )
        assert np.allclose(
            matcher.difference_column(queries[0]),
            naive_difference(templates, queries[0], weights),
            rtol=1e-4,
        )
        d, m, n = (statistics.median(t) for t in (ours_diff, ours_match, naive))
        print(f'{count:>10} {d:>13.2f} {m:>14.2f} {n:>14.2f} {n / d:>15.1f}x')


if __name__ == '__main__':
    main()
