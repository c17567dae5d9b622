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
Per-frame latency of the online SeqSLAM matcher.

Against the memory-bandwidth bound and naive numpy.

For each frame size and template count: the matcher's per-frame latency (median, p95 over
--frames query frames, with a non-uniform mask) and, measured in the same run on the same
store, (a) the naive numpy masked SAD of eq. 2 (float conversion, per-pixel weights) and
(b) the bandwidth bound, the time to stream the stored template bytes once
(np.bitwise_xor.reduce over them viewed as 64-bit words), sampled between the frames so
that both see the same load on the machine. At the largest count it also runs
the localised search (``search_radius``) that follows the robot along the route, and at
--opencv-at templates the matcher without its C kernels (the numpy/OpenCV path). Prints
latency / bound (lower is better), naive / ours (higher is better), the stored bytes per
pixel, the cost of a mask change against the median frame, and late/early: the median
frame time of the last third of the frames over the first third's.

    scripts/venv-run python bench/seqslam_latency.py [--templates 1000 10000 100000 1000000]
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time

import numpy as np

sys.path.insert(
    0, str(Path(__file__).resolve().parents[1])
)  # this checkout, not an installed copy
from salience_ros.core.regions import RegionGrid  # noqa: E402
from salience_ros.core.seqslam import SeqSLAMMatcher, SeqSLAMOptions  # noqa: E402


def naive_difference(
    templates: np.ndarray, query: np.ndarray, weights: np.ndarray, *, chunk: int = 20000
):
    out = np.empty(templates.shape[0], dtype=np.float32)
    for start in range(0, templates.shape[0], chunk):
        block = templates[start:start + chunk].astype(np.float32)
        out[start:start + chunk] = (np.abs(block - query.astype(np.float32)) * weights).sum(
            axis=(1, 2)
        )
    return out / weights.sum() / 32.0


def route_queries(templates: np.ndarray, frames: int, *, first: int, rng) -> np.ndarray:
    """Return a revisit of templates first.. first+frames-1: the same places with sensor noise."""
    clean = templates[first:first + frames].astype(np.int16)
    noisy = clean + rng.integers(-20, 21, clean.shape, dtype=np.int16)
    return np.clip(noisy, 0, 255).astype(np.uint8)


def latency(
    matcher: SeqSLAMMatcher,
    queries: np.ndarray,
    words: np.ndarray,
    warm: int = 25,
    bound_every: int = 4,
) -> tuple[float, float, float, float, float]:
    """
    Measure the frame times, tracking, bandwidth bound and drift of one route.

    Median and p95 frame time (ms), the fraction of frames tracked along the route, the bound (ms):
    one stream over the store after every ``bound_every``-th frame, so both are sampled over the
    same stretch of a noisy machine; and the drift: the median time of the last third of the frames
    over the first third's (1 = no growth with frames processed).
    """
    times, bounds, found = [], [], []
    for k, query in enumerate(queries):
        start = time.perf_counter()
        match = matcher.match(query)
        elapsed = time.perf_counter() - start
        if k >= warm:
            times.append(1000.0 * elapsed)
            if k % bound_every == 0:
                start = time.perf_counter()
                np.bitwise_xor.reduce(words)
                bounds.append(1000.0 * (time.perf_counter() - start))
        found.append(match.template_index)
    third = max(len(times) // 3, 1)
    return (
        float(np.median(times)),
        float(np.percentile(times, 95)),
        float(np.mean(np.diff(found) == 1)),
        float(np.median(bounds)),
        float(np.median(times[-third:]) / np.median(times[:third])),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--templates', type=int, nargs='+', default=[1000, 10000, 100000, 1000000])
    parser.add_argument('--sizes', nargs='+', default=['48x16', '64x32'])
    parser.add_argument(
        '--frames', type=int, default=225, help='query frames per row (the first 25 warm up)'
    )
    parser.add_argument(
        '--search-radius',
        type=int,
        default=200,
        help='localised search radius at the largest count',
    )
    parser.add_argument(
        '--opencv-at',
        type=int,
        default=100000,
        help='also time the numpy/OpenCV path at this count',
    )
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print(
        f'{"size":>6} {"templates":>9} {"search":>7} {"median ms":>10} {"p95 ms":>8} '
        f'{"bound ms":>9} '
        f'{"median/bound":>13} {"naive ms":>9} {"naive/ours":>11} {"tracked":>8} {"B/px":>5} '
        f'{"mask/frame":>11} '
        f'{"late/early":>10}'
    )
    for size in args.sizes:
        width, height = (int(v) for v in size.split('x'))
        grid = RegionGrid(height, width)
        mask = np.linspace(0.2, 1.0, grid.size).astype(np.float32)
        weights = grid.expand(mask)
        for count in args.templates:
            templates = rng.integers(0, 256, (count, height, width), dtype=np.uint8)
            queries = route_queries(templates, args.frames, first=count // 3, rng=rng)
            matcher = SeqSLAMMatcher(grid, options=SeqSLAMOptions(), mask=mask)
            matcher.load_templates(templates)
            words = templates.reshape(-1).view(np.uint64)  # as many bytes as the store holds
            naive_frames = 3 if count >= 100000 else 10
            start = time.perf_counter()
            for query in queries[:naive_frames]:
                naive_difference(templates, query, weights)
            naive = 1000.0 * (time.perf_counter() - start) / naive_frames
            runs = [('full', matcher)]
            if count == args.opencv_at and matcher.backend.name == 'kernels':
                opencv = SeqSLAMMatcher(grid, options=SeqSLAMOptions(), mask=mask, backend='numpy')
                opencv.load_templates(templates)
                runs.append(('opencv', opencv))
            if count == max(args.templates):
                runs.append(('local', matcher.with_options(search_radius=args.search_radius)))
            per_pixel = matcher.stored_bytes / (count * height * width)
            for search, run in runs:
                run.reset_sequence()
                median, p95, tracked, bound, drift = latency(run, queries, words)
                changes = []
                for k in range(11):
                    start = time.perf_counter()
                    run.set_mask(mask if k % 2 else mask[::-1])
                    changes.append(1000.0 * (time.perf_counter() - start))
                run.set_mask(mask)
                print(
                    f'{size:>6} {count:>9} {search:>7} {median:>10.2f} {p95:>8.2f} {bound:>9.2f} '
                    f'{median / bound:>12.1f}x {naive:>9.1f} {naive / median:>10.1f}x '
                    f'{tracked:>8.2f} '
                    f'{per_pixel:>5.2f} {np.median(changes) / median:>10.4f}x {drift:>9.2f}x',
                    flush=True,
                )
            del templates, matcher, runs


if __name__ == '__main__':
    main()
