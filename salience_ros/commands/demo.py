"""``salience-ros demo``: the main job, ``salience-ros run`` on the bundled bag."""
from __future__ import annotations

HELP = "the main job: the bundled bag through the node graph over DDS"
DESCRIPTION = ("Same as 'salience-ros run' on the bundled bags/demo_route: replay, camera and SeqSLAM nodes "
               "as separate processes; prints progress and the evaluation, writes the recorded bag and a PR curve.")


def add_arguments(parser) -> None:
    parser.add_argument("--out", metavar="DIR", help="output folder (default out/run-<date>-<time>)")


def main(args) -> int:
    from ..cli import main as salience_ros
    return salience_ros(["run"] + (["--out", args.out] if args.out else []))
