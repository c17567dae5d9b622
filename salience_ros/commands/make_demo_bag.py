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
``salience-ros make-demo-bag``.

Write the bundled synthetic route bag (bit for bit reproducible).
"""

from __future__ import annotations

from pathlib import Path

HELP = 'generate the synthetic two-traverse route bag'
DESCRIPTION = 'Write the bundled demo bag (bit for bit reproducible).'


def add_arguments(parser) -> None:
    parser.add_argument(
        '--out',
        default='bags/demo_route',
        metavar='DIR',
        help='bag folder (default bags/demo_route)',
    )
    parser.add_argument(
        '--seed', type=int, default=3, help='world seed, >= 0 (default 3, the bundled bag)'
    )
    parser.add_argument(
        '--frames', type=int, default=300, help='frames per traverse, >= 2 (default 300)'
    )
    parser.add_argument(
        '--second-traverse',
        choices=('changed', 'same-day'),
        default='changed',
        help='the second traverse on another day (default, the bundled bag) or the same day (the '
        'route driven again in one session: a loop for map mode)',
    )
    parser.add_argument('--overwrite', action='store_true', help='replace an existing bag')


def main(args) -> int:
    from ..demo.bag import make_demo_bag

    if args.frames < 2:
        raise ValueError(f'--frames must be >= 2 frames per traverse, got {args.frames}')
    if args.seed < 0:
        raise ValueError(f'--seed must be >= 0, got {args.seed}')
    # make_demo_bag checks the output folder (and its arguments again) before it renders anything
    path = make_demo_bag(
        Path(args.out),
        seed=args.seed,
        frames_per_traverse=args.frames,
        overwrite=args.overwrite,
        second_traverse=args.second_traverse,
    )
    print(f'wrote {path}')
    return 0
