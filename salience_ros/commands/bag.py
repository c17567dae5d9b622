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

"""``salience-ros bag info BAG``: bag tools."""

from __future__ import annotations

HELP = "bag tools: 'bag info BAG'"
DESCRIPTION = 'Bag tools.'


def add_arguments(parser) -> None:
    tools = parser.add_subparsers(dest='bag_command', metavar='TOOL', required=True)
    info = tools.add_parser(
        'info',
        help='topics, types, counts, duration and storage of a bag',
        description='Print what a rosbag2 bag (mcap or sqlite3) holds.',
    )
    info.add_argument('bag', metavar='BAG', help='bag folder, or a .mcap/.db3 file')


def main(args) -> int:
    from ..io.bags import bag_summary
    from ..reporting.tables import format_bag_info

    if (
        args.bag_command == 'info'
    ):  # a bag that cannot be read: BagError, one line and exit 2 (cli)
        print(format_bag_info(bag_summary(args.bag)))
    return 0
