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
``salience-ros nordland``: ``salience-ros evaluate`` on Nordland summer <-> winter.

Both ways.
"""

from __future__ import annotations

from pathlib import Path
import sys


def _default_nordland() -> Path:
    """
    Return ``../shared/data/nordland`` beside the working directory, else beside the source.

    The working directory is the project root.
    """
    for root in (Path.cwd(), Path(__file__).resolve().parents[2]):
        candidate = root.parent / 'shared' / 'data' / 'nordland'
        if candidate.is_dir():
            return candidate
    return Path.cwd().parent / 'shared' / 'data' / 'nordland'


SHARED_NORDLAND = _default_nordland()

HELP = 'evaluate Nordland summer<->winter both ways'
DESCRIPTION = 'Evaluate both directions on the Nordland frames and write the figures under --out.'


def add_arguments(parser) -> None:
    parser.add_argument(
        '--nordland',
        default=str(SHARED_NORDLAND),
        metavar='DIR',
        help=f'folder with summer/ and winter/ (default {SHARED_NORDLAND})',
    )
    parser.add_argument(
        '--out', default='out/nordland', metavar='DIR', help='output folder (default out/nordland)'
    )


def main(args) -> int:
    from ..cli import main as salience_ros
    from ..io.files import check_writable

    nordland = Path(args.nordland)
    if not (nordland / 'summer').is_dir() or not (nordland / 'winter').is_dir():
        print(
            f'salience-ros nordland: error: no Nordland frames at {nordland} (expected summer/ '
            'and winter/); '
            f'pass --nordland DIR',
            file=sys.stderr,
        )
        return 2
    out = check_writable(args.out, what='--out', folder=True)
    status = 0
    for reference, query in (('summer', 'winter'), ('winter', 'summer')):
        print(f'== {reference} -> {query}', flush=True)
        status |= salience_ros(
            [
                'evaluate',
                '--reference',
                str(nordland / reference),
                '--query',
                str(nordland / query),
                '--tolerance',
                '2',
                '0',
                '5',
                '10',
                '--out',
                str(out / f'{reference}_to_{query}'),
                '--json',
                str(out / f'{reference}_to_{query}.json'),
            ]
        )
    return status
