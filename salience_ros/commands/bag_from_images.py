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
``salience-ros bag-from-images``.

An image folder as a rosbag2 bag of camera frames and positions.
"""

from __future__ import annotations

from pathlib import Path

HELP = 'turn an image folder into a rosbag2 bag'
DESCRIPTION = (
    'Images in file-name order become /camera/image_raw at --rate; /ground_truth/pose carries '
    'x = frame index unless a CSV (index,x,y) gives positions in metres.'
)


def add_arguments(parser) -> None:
    parser.add_argument('folder', metavar='DIR')
    parser.add_argument('--out', required=True, metavar='BAG')
    parser.add_argument(
        '--rate', type=float, default=10.0, metavar='HZ', help='frames per second (default 10)'
    )
    parser.add_argument(
        '--ground-truth',
        metavar='CSV',
        help='positions per frame: a header index,x,y[,heading] and a row for every frame',
    )
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    parser.add_argument('--overwrite', action='store_true', help='replace an existing bag')


def main(args) -> int:
    from ..io.image_bags import bag_from_images, period_ns

    try:
        period_ns(args.rate)
    except ValueError as error:
        raise ValueError(f'--rate: {error}') from None
    # bag_from_images checks --out, the folder and the CSV before it writes anything
    path = bag_from_images(
        Path(args.folder),
        Path(args.out),
        rate_hz=args.rate,
        ground_truth=args.ground_truth,
        storage=args.storage,
        overwrite=args.overwrite,
    )
    print(f'wrote {path}')
    return 0
