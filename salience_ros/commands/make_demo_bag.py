"""``salience-ros make-demo-bag``: write the bundled synthetic route bag (bit for bit reproducible)."""
from __future__ import annotations

from pathlib import Path

HELP = "generate the synthetic two-traverse route bag"
DESCRIPTION = "Write the bundled demo bag (bit for bit reproducible)."


def add_arguments(parser) -> None:
    parser.add_argument("--out", default="bags/demo_route", metavar="DIR", help="bag folder (default bags/demo_route)")
    parser.add_argument("--seed", type=int, default=3, help="world seed (default 3, the bundled bag)")
    parser.add_argument("--frames", type=int, default=300, help="frames per traverse (default 300)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing bag")


def main(args) -> int:
    from ..demo.bag import make_demo_bag
    path = make_demo_bag(Path(args.out), seed=args.seed, frames_per_traverse=args.frames, overwrite=args.overwrite)
    print(f"wrote {path}")
    return 0
