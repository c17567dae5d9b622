"""``salience-ros run``: a bag through the node graph over DDS, recorded and scored."""
from __future__ import annotations

import sys
import time
from pathlib import Path

HELP = "replay a bag through the camera and SeqSLAM nodes over DDS, record and score"
DESCRIPTION = ("Start the SeqSLAM and camera nodes as separate processes (use_sim_time, the project's "
               "localhost Fast DDS profile), replay the bag(s) with /clock, record /place_match and "
               "/place_match/candidates to an mcap bag under --out and, when the bag carries ground "
               "truth (/ground_truth/pose), print recall at 100%% precision, AUC and recall@1.")


def add_arguments(parser) -> None:
    parser.add_argument("--bag", metavar="BAG", help="bag to replay (default: the bundled bags/demo_route)")
    parser.add_argument("--reference-bag", metavar="BAG", help="replay this first; its frames become the templates")
    parser.add_argument("--reference-frames", type=int, metavar="N",
                        help="the first N frames are the reference pass (default: from the demo bag's metadata)")
    parser.add_argument("--params-file", action="append", default=[], metavar="YAML",
                        help="extra ROS 2 parameter file(s) given to every node")
    parser.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE",
                        help="a seqslam_node parameter override, e.g. -p ds:=10")
    parser.add_argument("--rate", type=float, default=5.0, help="replay speed factor (default 5: 50 frames/s)")
    parser.add_argument("--tolerance-m", type=float, default=5.0, metavar="M",
                        help="a match within this many metres of the query's position is correct (default 5)")
    parser.add_argument("--learn", type=float, default=0.0, metavar="SECONDS",
                        help="also run the UCS learner node, pushing its mask to seqslam_node every SECONDS "
                             "of bag time (default 0: no learner)")
    parser.add_argument("--out", metavar="DIR", help="output folder (default out/run-<date>-<time>)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def main(args) -> int:
    from ..io.share import bundled_bag
    from ..reporting.figures import plot_pr_curves
    from ..reporting.tables import format_run_table
    from ..runner.run import RunError, run_graph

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
    print(format_run_table(bag.name, result.summary, tolerance_m=result.tolerance_m, queries=result.queries))
    figure = plot_pr_curves({bag.name: result.curve}, out / "pr_curve.png",
                            title=f"{bag.name} over DDS (tolerance {result.tolerance_m:g} m)")
    print(f"wrote {figure}")
    return 0 if lost == 0 else 1
