"""The ``salience-ros`` command line."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from . import settings
from .core.regions import RegionGrid, validate_mask



def _default_nordland() -> Path:
    """``../shared/data/nordland`` beside the working directory (the project root), else beside the source."""
    for root in (Path.cwd(), Path(__file__).resolve().parents[1]):
        candidate = root.parent / "shared" / "data" / "nordland"
        if candidate.is_dir():
            return candidate
    return Path.cwd().parent / "shared" / "data" / "nordland"


SHARED_NORDLAND = _default_nordland()


def _floats(text: str) -> list[float]:
    try:
        return [float(v) for v in text.replace(",", " ").split()]
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from error


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 64x32, got {text!r}") from error
    return width, height


def _add_matcher_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("matcher (defaults: config/camera_node.yaml, config/seqslam_node.yaml)")
    group.add_argument("--params-file", action="append", default=[], metavar="YAML",
                       help="ROS 2 parameter file(s) overriding the shipped defaults (camera_node, seqslam_node)")
    group.add_argument("--size", type=_size, metavar="WxH", help="processed frame size in pixels, e.g. 48x16")
    group.add_argument("--patch-side", type=int, metavar="PX", help="patch normalisation side (0 = off)")
    group.add_argument("--ds", type=int, metavar="FRAMES", help="sequence length in frames")
    group.add_argument("--mask", type=_floats, metavar="W,W,...",
                       help="region weights, row-major (rows x cols numbers)")
    group.add_argument("--mask-file", metavar="PATH", help="region weights from .npy or .yaml")
    group.add_argument("--grid", type=_size, metavar="COLSxROWS", help="region grid, default 6x3 (paper)")


def _parameters(args) -> tuple[dict, dict]:
    camera = settings.default_parameters("camera_node")
    seqslam = settings.default_parameters("seqslam_node")
    for path in args.params_file:
        camera.update(settings.read_parameters(path, "camera_node"))
        seqslam.update(settings.read_parameters(path, "seqslam_node"))
    if args.size:
        camera["frame_width"], camera["frame_height"] = args.size
    if args.patch_side is not None:
        camera["patch_side"] = args.patch_side
    if args.ds is not None:
        seqslam["ds"] = args.ds
    if args.grid:
        seqslam["mask_cols"], seqslam["mask_rows"] = args.grid
        seqslam["mask"] = [1.0] * (args.grid[0] * args.grid[1])
    if args.mask_file:
        seqslam["mask"] = settings.mask_from_file(args.mask_file).tolist()
    elif seqslam.get("mask_file"):
        seqslam["mask"] = settings.mask_from_file(seqslam["mask_file"]).tolist()
    if args.mask:
        seqslam["mask"] = args.mask
    return camera, seqslam


def _setup(args):
    camera, seqslam = _parameters(args)
    pre = settings.preprocess_options(camera)
    grid = RegionGrid(pre.height, pre.width, rows=int(seqslam["mask_rows"]), cols=int(seqslam["mask_cols"]))
    mask = validate_mask(seqslam["mask"], regions=grid.size)
    return pre, grid, settings.seqslam_options(seqslam, width=pre.width), mask


def cmd_evaluate(args) -> int:
    from .commands.evaluate import evaluate, format_table, load_frames, write_json, write_outputs
    from .io.images import read_ground_truth

    pre, grid, options, mask = _setup(args)
    templates = load_frames(args.reference, options=pre, progress=not args.quiet)
    queries = load_frames(args.query, options=pre, progress=not args.quiet)
    truth = read_ground_truth(args.ground_truth, queries=len(queries)) if args.ground_truth else None
    if truth is None and len(templates) != len(queries):
        print(f"note: {len(templates)} reference and {len(queries)} query images; same index = same place",
              file=sys.stderr)
    first = evaluate(templates, queries, grid=grid, options=options, mask=mask, truth=truth,
                     tolerance=args.tolerance[0], keep_matrix=args.out is not None, progress=not args.quiet)
    rows = [(f"tolerance {first.tolerance}", first)]
    for tolerance in args.tolerance[1:]:
        rows.append((f"tolerance {tolerance}", _rescore(first, tolerance)))
    print(f"reference {args.reference} ({len(templates)} templates) -> query {args.query} "
          f"({len(queries)} frames); {pre.width}x{pre.height}, patch {pre.patch_side}, ds {options.ds}")
    print(format_table(rows))
    if args.out:
        for path in write_outputs(first, args.out, title=f"{Path(args.reference).name} -> {Path(args.query).name}"):
            print(f"wrote {path}")
    if args.json:
        write_json(first, args.json, by_tolerance=[ev.figures() for _, ev in rows])
        print(f"wrote {args.json}")
    return 0


def _rescore(ev, tolerance: int):
    from .commands.evaluate import Evaluation
    from .core.evaluation import Summary, correct_by_index, precision_recall

    correct = correct_by_index(ev.matches, ev.truth, tolerance=tolerance)
    positives = max(int(np.sum(ev.truth >= 0)), 1)
    return Evaluation(ev.matches, ev.scores, ev.truth, correct, tolerance,
                      Summary.of(ev.scores, correct, positives=positives),
                      precision_recall(ev.scores, correct, positives=positives), ev.ms_per_frame, None)


def cmd_demo(args) -> int:
    nordland = Path(args.nordland)
    if not (nordland / "summer").is_dir() or not (nordland / "winter").is_dir():
        print(f"demo: no Nordland frames at {nordland} (expected summer/ and winter/); "
              f"pass --nordland DIR", file=sys.stderr)
        return 2
    out = Path(args.out)
    status = 0
    for reference, query in (("summer", "winter"), ("winter", "summer")):
        print(f"== {reference} -> {query}", flush=True)
        status |= main(["evaluate", "--reference", str(nordland / reference), "--query", str(nordland / query),
                        "--tolerance", "2", "0", "5", "10", "--out", str(out / f"{reference}_to_{query}"),
                        "--json", str(out / f"{reference}_to_{query}.json")])
    return status


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="salience-ros",
        description="Online SeqSLAM place recognition with learned image-region salience (ROS 2 Jazzy).",
        epilog="Run 'salience-ros COMMAND --help' for a command's options.")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    evaluate = commands.add_parser(
        "evaluate", help="match a query image folder against a reference folder and score it",
        description="Run the online SeqSLAM matcher with the reference images as templates, one query "
                    "frame at a time, and report recall at 100%% precision, PR AUC and recall@1. "
                    "Images are taken in file-name order; the same index is the same place unless "
                    "--ground-truth says otherwise.")
    evaluate.add_argument("--reference", required=True, metavar="DIR", help="folder of reference (template) images")
    evaluate.add_argument("--query", required=True, metavar="DIR", help="folder of query images")
    evaluate.add_argument("--ground-truth", metavar="CSV", help="CSV of 'query,reference' index pairs (0-based)")
    evaluate.add_argument("--tolerance", type=int, nargs="+", default=[2], metavar="FRAMES",
                          help="a match within this many frames of the truth is correct; more values add "
                               "table rows, the first is used for files (default 2)")
    evaluate.add_argument("--out", metavar="DIR", help="write pr_curve.png, matches.csv, difference_matrix.png here")
    evaluate.add_argument("--json", metavar="PATH", help="write the figures as JSON")
    evaluate.add_argument("--quiet", action="store_true", help="no progress bars")
    _add_matcher_arguments(evaluate)
    evaluate.set_defaults(handler=cmd_evaluate)

    demo = commands.add_parser("demo", help="the main job: evaluate Nordland summer<->winter both ways",
                               description="Evaluate both directions on the Nordland frames and write the "
                                           "figures under --out.")
    demo.add_argument("--nordland", default=str(SHARED_NORDLAND), metavar="DIR",
                      help=f"folder with summer/ and winter/ (default {SHARED_NORDLAND})")
    demo.add_argument("--out", default="out/demo", metavar="DIR", help="output folder (default out/demo)")
    demo.set_defaults(handler=cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (ValueError, OSError) as error:
        print(f"salience-ros {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
