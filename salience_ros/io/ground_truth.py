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
Ground truth: which template is each query's place, or where each frame was.

* :func:`read_ground_truth`: a CSV of ``query,reference`` index pairs (image folders);
* :func:`read_positions_csv`: a CSV of ``index,x,y[,heading]`` positions in metres
  (``bag-from-images --ground-truth``);
* :func:`frame_positions`: the position of every camera frame of a bag, paired by stamp.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
import math

import numpy as np

from .bags import BagError, jazzy_typestore, open_bag
from .images import ImageFolderError
from .positions import stamp_ns

POSE_TYPES = ('geometry_msgs/msg/PoseStamped', 'nav_msgs/msg/Odometry')


@dataclass(frozen=True)
class FramePositions:
    """
    Header stamps (ns) of a bag's camera frames in order, and their positions.

    Positions in metres; NaN = unknown.
    """

    stamps_ns: np.ndarray
    positions: np.ndarray


def frame_positions(
    bag_path,
    *,
    image_topic: str = '/camera/image_raw',
    pose_topic: str = '/ground_truth/pose',
    pairing_tolerance_ns: int = 50_000_000,
) -> FramePositions:
    """
    Return the stamps of every image on ``image_topic`` and the pose nearest in stamp.

    Within the tolerance.

    Poses may be ``geometry_msgs/msg/PoseStamped`` or ``nav_msgs/msg/Odometry``; a
    bag without ``pose_topic`` gives NaN positions. A recording cut short (an mcap file
    without a valid footer) is read up to the cut, and a folder without metadata.yaml from its
    storage files, as the replay node plays them.
    """
    store = jazzy_typestore()
    image_stamps: list[int] = []
    pose_stamps: list[int] = []
    xyz: list[tuple[float, float, float]] = []
    with open_bag(bag_path, reindex=True, recover=True) as bag:
        if image_topic not in bag.topics:
            raise BagError(
                bag_path, f'no {image_topic} topic (has: {", ".join(bag.topics) or "none"})'
            )
        topics = [image_topic] + ([pose_topic] if pose_topic in bag.topics else [])
        try:
            for topic, msgtype, _, raw in bag.messages(topics):
                message = store.deserialize_cdr(raw, msgtype)
                if topic == image_topic:
                    image_stamps.append(stamp_ns(message.header))
                elif msgtype in POSE_TYPES:
                    pose = message.pose.pose if msgtype.endswith('Odometry') else message.pose
                    pose_stamps.append(stamp_ns(message.header))
                    xyz.append((pose.position.x, pose.position.y, pose.position.z))
        except BagError:
            if not bag.salvaged_files:
                raise  # damage inside an intact-looking bag; a cut-short one ends at its cut
    stamps = np.asarray(image_stamps, dtype=np.int64)
    positions = np.full((stamps.size, 3), np.nan)
    if pose_stamps:
        order = np.argsort(pose_stamps)
        known = np.asarray(pose_stamps, dtype=np.int64)[order]
        values = np.asarray(xyz)[order]
        right = np.clip(np.searchsorted(known, stamps), 0, known.size - 1)
        left = np.clip(right - 1, 0, known.size - 1)
        nearest = np.where(
            np.abs(known[left] - stamps) <= np.abs(known[right] - stamps), left, right
        )
        close = np.abs(known[nearest] - stamps) <= pairing_tolerance_ns
        positions[close] = values[nearest[close]]
    return FramePositions(stamps, positions)


class GroundTruthError(ImageFolderError):
    """A ground-truth file that cannot be used (names the file and line)."""


def _rows(path):
    """
    ``(line number, fields)`` of a CSV, blank and ``#`` lines left out.

    GroundTruthError if unreadable.
    """
    try:
        with open(path, newline='') as handle:
            rows = [
                (n, [f.strip() for f in row]) for n, row in enumerate(csv.reader(handle), start=1)
            ]
    except OSError as error:
        raise GroundTruthError(f'{path}: {error.strerror or error}') from None
    except (csv.Error, UnicodeDecodeError) as error:
        raise GroundTruthError(f'{path}: not a CSV text file ({error})') from None
    return [(n, row) for n, row in rows if any(row) and not row[0].startswith('#')]


def read_ground_truth(path, *, queries: int, templates: int | None = None) -> np.ndarray:
    """
    Read a CSV of ``query,reference`` index pairs.

    0-based, header optional, further columns ignored.

    Returns the true reference index of each of ``queries`` query frames; -1 where the file
    names none (that query has no true match: the caller says how many). Raises
    GroundTruthError naming the file and line for a row that is not two integers, a query
    outside ``0..queries-1``, a reference outside ``0..templates-1`` (negative included), a
    query given twice, and a file that names no query at all.
    """
    truth = np.full(queries, -1, dtype=np.int64)
    first_line: dict[int, int] = {}
    rows = _rows(path)
    for position, (line, row) in enumerate(rows):
        try:
            query, reference = int(row[0]), int(row[1])  # further columns are the user's
        except (ValueError, IndexError):
            if position == 0 and not any(f.lstrip('+-').isdigit() for f in row):
                continue  # a header
            raise GroundTruthError(
                f"{path}:{line}: expected 'query,reference' (two integers), got {','.join(row)!r}"
            ) from None
        if not 0 <= query < queries:
            raise GroundTruthError(
                f'{path}:{line}: query index {query} outside 0..{queries - 1} '
                f'({queries} query images)'
            )
        if reference < 0:
            raise GroundTruthError(
                f'{path}:{line}: reference index {reference} is negative (leave a query '
                'out of the file when it has no true match)'
            )
        if templates is not None and reference >= templates:
            raise GroundTruthError(
                f'{path}:{line}: reference index {reference} outside 0..{templates - 1} '
                f'({templates} reference images)'
            )
        if query in first_line:
            raise GroundTruthError(
                f'{path}:{line}: query {query} is given twice (also on line {first_line[query]})'
            )
        first_line[query] = line
        truth[query] = reference
    if not first_line:
        raise GroundTruthError(f"{path}: names no query frame (expected 'query,reference' rows)")
    return truth


def _finite(path, line: int, column: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise GroundTruthError(f'{path}:{line}: {column} {text!r} is not a number') from None
    if not math.isfinite(value):
        raise GroundTruthError(f'{path}:{line}: {column} is {text}, not a finite number')
    return value


def read_positions_csv(path) -> dict[int, tuple[float, float, float | None]]:
    """
    Return a CSV with a header row and columns ``index, x, y``.

    Metres; an optional ``heading`` in rad.

    Returns ``{frame index: (x, y, heading or None)}`` for the rows it has. Raises
    GroundTruthError naming the file and line for a non-integer or negative index, an index given
    twice, a value that is not a finite number, and a file without rows.
    """
    rows = _rows(path)
    if not rows:
        raise GroundTruthError(
            f'{path}: empty ground-truth CSV (expected a header index,x,y and rows)'
        )
    header = [name.lower() for name in rows[0][1]]
    for column in ('index', 'x', 'y'):
        if column not in header:
            raise GroundTruthError(
                f'{path}: ground-truth CSV needs columns index,x,y (got {",".join(rows[0][1])})'
            )
    where = {name: header.index(name) for name in ('index', 'x', 'y', 'heading') if name in header}
    out: dict[int, tuple[float, float, float | None]] = {}
    lines: dict[int, int] = {}
    for line, row in rows[1:]:
        if len(row) < len(header):
            raise GroundTruthError(
                f'{path}:{line}: {len(row)} fields, the header has {len(header)}'
            )
        text = row[where['index']]
        try:
            index = int(text)
        except ValueError:
            raise GroundTruthError(f'{path}:{line}: index {text!r} is not an integer') from None
        if index < 0:
            raise GroundTruthError(f'{path}:{line}: index {index} is negative')
        if index in lines:
            raise GroundTruthError(
                f'{path}:{line}: index {index} is given twice (also on line {lines[index]})'
            )
        lines[index] = line
        heading = row[where['heading']] if 'heading' in where else ''
        out[index] = (
            _finite(path, line, 'x', row[where['x']]),
            _finite(path, line, 'y', row[where['y']]),
            _finite(path, line, 'heading', heading) if heading else None,
        )
    if not out:
        raise GroundTruthError(f'{path}: no positions (a header and no rows)')
    return out
