"""Training time of the salience learner on Nordland (issue 5: all 2400 frames, < 60 s).

The paper's learner (UCS over the 3x6 regions, section 3.3) sees every winter frame
against the 2400 summer templates, ``--epochs`` passes in a seeded random order, as
``salience-ros experiment`` trains (there on the first half of the route only). Prints the
time of the two parts measured in the same run: the template store's per-region differences of
each frame to every template (the learner's input) and the UCS updates, their total
against the 60 s target (lower is better), and the learned mask's best and worst region.

    scripts/venv-run python bench/salience_training.py [--nordland DIR] [--frames 2400] [--epochs 2]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from salience_ros.io import parameters as settings  # noqa: E402
from salience_ros.io.images import load_frames  # noqa: E402
from salience_ros.core.regions import RegionGrid  # noqa: E402
from salience_ros.core.salience import SalienceLearner  # noqa: E402
from salience_ros.core.seqslam import TemplateStore  # noqa: E402

TARGET_SECONDS = 60.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nordland", type=Path, default=ROOT.parent / "shared" / "data" / "nordland")
    parser.add_argument("--frames", type=int, default=2400, help="frames of the route to train on (default 2400)")
    parser.add_argument("--epochs", type=int, default=2)
    parser.add_argument("--tolerance", type=int, default=2, help="a template within this many frames is correct")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if not (args.nordland / "summer").is_dir() or not (args.nordland / "winter").is_dir():
        print(f"skipped: no Nordland frames at {args.nordland} (expected summer/ and winter/)")
        return 0
    camera, seqslam = settings.default_parameters("camera_node"), settings.default_parameters("seqslam_node")
    options = settings.preprocess_options(camera)
    grid = RegionGrid(options.height, options.width, rows=int(seqslam["mask_rows"]), cols=int(seqslam["mask_cols"]))
    templates = load_frames(args.nordland / "summer", options=options, progress=False)[:args.frames]
    queries = load_frames(args.nordland / "winter", options=options, progress=False)[:args.frames]
    count = min(len(templates), len(queries))

    start = time.perf_counter()
    store = TemplateStore(grid, offsets=settings.seqslam_options(seqslam, width=options.width).offsets)
    store.load_templates(templates[:count])
    learner = SalienceLearner(grid, seed=args.seed)
    order = np.random.default_rng(args.seed)
    index = np.arange(count)
    differences_seconds = ucs_seconds = 0.0
    for _ in range(args.epochs):
        for i in order.permutation(count).tolist():
            began = time.perf_counter()
            region_differences = store.region_differences(queries[i])
            middle = time.perf_counter()
            learner.train(region_differences, np.abs(index - i) <= args.tolerance)
            differences_seconds += middle - began
            ucs_seconds += time.perf_counter() - middle
    total = time.perf_counter() - start
    weights = learner.region_weights()
    print(f"salience learner on Nordland summer -> winter: {count} frames x {args.epochs} epochs, "
          f"{learner.iterations} UCS iterations, grid {grid.rows}x{grid.cols}")
    print(f"{'part':<28} {'seconds':>8}")
    print(f"{'region differences (SAD)':<28} {differences_seconds:>8.2f}")
    print(f"{'UCS updates':<28} {ucs_seconds:>8.2f}")
    print(f"{'total':<28} {total:>8.2f}   {total / TARGET_SECONDS:.3f}x the {TARGET_SECONDS:.0f} s target")
    print(f"learned mask: best region {int(np.argmax(weights))} ({weights.max():.2f}), "
          f"worst region {int(np.argmin(weights))} ({weights.min():.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
