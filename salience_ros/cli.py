"""The ``salience-ros`` command line."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


from .io import parameters as settings
from .io.share import bundled_bag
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
    group.add_argument("--search-radius", type=int, metavar="TEMPLATES",
                       help="local search around the predicted place while localised (0 = always full)")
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
    if args.search_radius is not None:
        seqslam["search_radius"] = args.search_radius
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
    from .io.ground_truth import read_ground_truth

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
        rows.append((f"tolerance {tolerance}", first.at_tolerance(tolerance)))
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


def cmd_run(args) -> int:
    from .runner.run import RunError, run_graph
    from .reporting.figures import plot_pr_curves

    bag = Path(args.bag) if args.bag else bundled_bag()
    out = Path(args.out) if args.out else Path("out") / time.strftime("run-%Y%m%d-%H%M%S")
    try:
        result = run_graph(bag=bag, reference_bag=Path(args.reference_bag) if args.reference_bag else None,
                           reference_frames=args.reference_frames, params_files=[Path(p) for p in args.params_file],
                           rate=args.rate, out_dir=out, tolerance_m=args.tolerance_m, overrides=args.param,
                           learn_period=args.learn, progress=not args.quiet)
    except RunError as error:
        print(f"salience-ros run: error: {error}", file=sys.stderr)
        return 1
    lost = result.queries - result.received
    print(f"\n{result.received}/{result.queries} query frames answered over DDS ({lost} lost), "
          f"{result.accepted} accepted matches; recorded to {result.output_bag}")
    if result.summary is None:
        print("no ground truth in the bag: no evaluation")
        return 0 if lost == 0 else 1
    s = result.summary
    header = f"{'bag':<28} {'recall@100%P':>12} {'AUC':>7} {'recall@1':>9} {'tolerance':>10} {'queries':>8}"
    print(header + "\n" + "-" * len(header))
    print(f"{bag.name:<28} {s.recall_at_100p:>12.3f} {s.auc:>7.3f} {s.recall_at_1:>9.3f} "
          f"{result.tolerance_m:>8.1f} m {result.queries:>8d}")
    figure = plot_pr_curves({bag.name: result.curve}, out / "pr_curve.png",
                            title=f"{bag.name} over DDS (tolerance {result.tolerance_m:g} m)")
    print(f"wrote {figure}")
    return 0 if lost == 0 else 1


def cmd_make_demo_bag(args) -> int:
    from .demo.bag import make_demo_bag
    path = make_demo_bag(Path(args.out), seed=args.seed, frames_per_traverse=args.frames, overwrite=args.overwrite)
    print(f"wrote {path}")
    return 0


def cmd_bag_from_images(args) -> int:
    from .io.image_bags import bag_from_images
    path = bag_from_images(Path(args.folder), Path(args.out), rate_hz=args.rate, ground_truth=args.ground_truth,
                           storage=args.storage, overwrite=args.overwrite)
    print(f"wrote {path}")
    return 0


def cmd_experiment(args) -> int:
    from .commands.experiment import format_table, run_experiment

    out = Path(args.out) if args.out else Path("out") / time.strftime("experiment-%Y%m%d-%H%M%S")
    document = run_experiment(args.reference, args.query, train_fraction=args.train_fraction,
                              tolerance=args.tolerance, seed=args.seed, epochs=args.epochs, out_dir=out,
                              json_path=args.json, progress=not args.quiet)
    print(format_table(document))
    print(f"wrote {out}/ (experiment.png, salience.png, mask.npy, experiment.json)"
          + (f" and {args.json}" if args.json else ""))
    return 0


def cmd_bag_info(args) -> int:
    from .commands.bag_info import bag_info, format_bag_info
    print(format_bag_info(bag_info(args.bag)))
    return 0


def cmd_nordland(args) -> int:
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

    run = commands.add_parser(
        "run", help="replay a bag through the camera and SeqSLAM nodes over DDS, record and score",
        description="Start the SeqSLAM and camera nodes as separate processes (use_sim_time, the project's "
                    "localhost Fast DDS profile), replay the bag(s) with /clock, record /place_match and "
                    "/place_match/candidates to an mcap bag under --out and, when the bag carries ground "
                    "truth (/ground_truth/pose), print recall at 100%% precision, AUC and recall@1.")
    run.add_argument("--bag", metavar="BAG", help="bag to replay (default: the bundled bags/demo_route)")
    run.add_argument("--reference-bag", metavar="BAG", help="replay this first; its frames become the templates")
    run.add_argument("--reference-frames", type=int, metavar="N",
                     help="the first N frames are the reference pass (default: from the demo bag's metadata)")
    run.add_argument("--params-file", action="append", default=[], metavar="YAML",
                     help="extra ROS 2 parameter file(s) given to every node")
    run.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE",
                     help="a seqslam_node parameter override, e.g. -p ds:=10")
    run.add_argument("--rate", type=float, default=5.0, help="replay speed factor (default 5: 50 frames/s)")
    run.add_argument("--tolerance-m", type=float, default=5.0, metavar="M",
                     help="a match within this many metres of the query's position is correct (default 5)")
    run.add_argument("--learn", type=float, default=0.0, metavar="SECONDS",
                     help="also run the UCS learner node, pushing its mask to seqslam_node every SECONDS "
                          "of bag time (default 0: no learner)")
    run.add_argument("--out", metavar="DIR", help="output folder (default out/run-<date>-<time>)")
    run.add_argument("--quiet", action="store_true", help="no progress lines")
    run.set_defaults(handler=cmd_run)

    replay = commands.add_parser("replay", help="play a rosbag2 bag (mcap or db3) as recorded, with /clock",
                                 description="Run the replay node; see 'salience-ros replay BAG --help'.",
                                 add_help=False)
    replay.add_argument("replay_arguments", nargs=argparse.REMAINDER, help="BAG [--rate R] [--topics ...] ...")

    demo_bag = commands.add_parser("make-demo-bag", help="generate the synthetic two-traverse route bag",
                                   description="Write the bundled demo bag (bit for bit reproducible).")
    demo_bag.add_argument("--out", default="bags/demo_route", metavar="DIR", help="bag folder (default bags/demo_route)")
    demo_bag.add_argument("--seed", type=int, default=3, help="world seed (default 3, the bundled bag)")
    demo_bag.add_argument("--frames", type=int, default=300, help="frames per traverse (default 300)")
    demo_bag.add_argument("--overwrite", action="store_true", help="replace an existing bag")
    demo_bag.set_defaults(handler=cmd_make_demo_bag)

    from_images = commands.add_parser("bag-from-images", help="turn an image folder into a rosbag2 bag",
                                      description="Images in file-name order become /camera/image_raw at --rate; "
                                                  "/ground_truth/pose carries x = frame index unless a CSV "
                                                  "(index,x,y) gives positions in metres.")
    from_images.add_argument("folder", metavar="DIR")
    from_images.add_argument("--out", required=True, metavar="BAG")
    from_images.add_argument("--rate", type=float, default=10.0, metavar="HZ", help="frames per second (default 10)")
    from_images.add_argument("--ground-truth", metavar="CSV", help="positions per frame: index,x,y")
    from_images.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    from_images.add_argument("--overwrite", action="store_true", help="replace an existing bag")
    from_images.set_defaults(handler=cmd_bag_from_images)

    experiment = commands.add_parser(
        "experiment", help="the paper's experiment: learn the mask with UCS, compare the six masks",
        description="Learn region salience with UCS on the first --train-fraction of the route (reference "
                    "images as templates, query images with ground truth: same index = same place within "
                    "--tolerance frames), then evaluate the paper's six masks (Table 1) on the rest of the "
                    "route with the online matcher, and print recall at 100%% precision and AUC (Table 2).")
    experiment.add_argument("--reference", required=True, metavar="DIR")
    experiment.add_argument("--query", required=True, metavar="DIR")
    experiment.add_argument("--train-fraction", type=float, default=0.5, metavar="F",
                            help="share of the route (from its start) to learn on; the rest is held out (default 0.5)")
    experiment.add_argument("--tolerance", type=int, default=2, metavar="FRAMES", help="default 2")
    experiment.add_argument("--epochs", type=int, default=2, help="passes over the training frames (default 2)")
    experiment.add_argument("--seed", type=int, default=0)
    experiment.add_argument("--out", metavar="DIR", help="output folder (default out/experiment-<date>-<time>)")
    experiment.add_argument("--json", metavar="PATH", help="write the table and learned mask as JSON")
    experiment.add_argument("--quiet", action="store_true", help="no progress bars")
    experiment.set_defaults(handler=cmd_experiment)

    bag = commands.add_parser("bag", help="bag tools: 'bag info BAG'", description="Bag tools.")
    bag_commands = bag.add_subparsers(dest="bag_command", metavar="TOOL", required=True)
    info = bag_commands.add_parser("info", help="topics, types, counts, duration and storage of a bag",
                                   description="Print what a rosbag2 bag (mcap or sqlite3) holds.")
    info.add_argument("bag", metavar="BAG", help="bag folder, or a .mcap/.db3 file")
    info.set_defaults(handler=cmd_bag_info)

    demo = commands.add_parser("demo", help="the main job: the bundled bag through the node graph over DDS",
                               description="Same as 'salience-ros run' on the bundled bags/demo_route: replay, "
                                           "camera and SeqSLAM nodes as separate processes; prints progress and "
                                           "the evaluation, writes the recorded bag and a PR curve.")
    demo.add_argument("--out", metavar="DIR", help="output folder (default out/run-<date>-<time>)")
    demo.set_defaults(handler=lambda a: main(["run"] + (["--out", a.out] if a.out else [])))

    nordland = commands.add_parser("nordland", help="evaluate Nordland summer<->winter both ways",
                                   description="Evaluate both directions on the Nordland frames and write the "
                                               "figures under --out.")
    nordland.add_argument("--nordland", default=str(SHARED_NORDLAND), metavar="DIR",
                          help=f"folder with summer/ and winter/ (default {SHARED_NORDLAND})")
    nordland.add_argument("--out", default="out/nordland", metavar="DIR", help="output folder (default out/nordland)")
    nordland.set_defaults(handler=cmd_nordland)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["replay"]:  # the replay node parses its own options (and --help)
        from .commands.replay import replay_main
        return replay_main(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (ValueError, OSError) as error:
        print(f"salience-ros {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"salience-ros {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
