"""``salience-ros replay``: play a bag with the replay node (its own options: ``salience-ros replay BAG --help``)."""
from __future__ import annotations

import argparse

HELP = "play a rosbag2 bag (mcap or db3) as recorded, with /clock"
DESCRIPTION = "Run the replay node; see 'salience-ros replay BAG --help'."


def add_arguments(parser) -> None:
    parser.prefix_chars = "\0"  # every argument, --help too, goes to the replay node's own parser
    parser.add_argument("replay_arguments", nargs=argparse.REMAINDER, help="BAG [--rate R] [--topics ...] ...")


def main(args) -> int:
    from ..nodes.replay_node import replay_main
    return replay_main(args.replay_arguments + (["--ros-args", *args.ros_args] if args.ros_args else []))
