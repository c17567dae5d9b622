"""Ground truth: which template is each query's place, or where each frame was.

* :func:`read_ground_truth`: a CSV of ``query,reference`` index pairs (image folders);
* :func:`read_positions_csv`: a CSV of ``index,x,y[,heading]`` positions in metres
  (``bag-from-images --ground-truth``);
* :func:`frame_positions`: the position of every camera frame of a bag, paired by stamp.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass

import numpy as np

from .bags import BagError, jazzy_typestore, open_bag
from .images import ImageFolderError

POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Odometry")


@dataclass(frozen=True)
class FramePositions:
    """Header stamps (ns) of a bag's camera frames in order, and their positions (metres; NaN = unknown)."""

    stamps_ns: np.ndarray
    positions: np.ndarray


def _stamp(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def frame_positions(bag_path, *, image_topic: str = "/camera/image_raw", pose_topic: str = "/ground_truth/pose",
                    pairing_tolerance_ns: int = 50_000_000) -> FramePositions:
    """Stamps of every image on ``image_topic`` and the pose nearest in stamp (within the tolerance).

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
            raise BagError(bag_path, f"no {image_topic} topic (has: {', '.join(bag.topics) or 'none'})")
        topics = [image_topic] + ([pose_topic] if pose_topic in bag.topics else [])
        try:
            for topic, msgtype, _, raw in bag.messages(topics):
                message = store.deserialize_cdr(raw, msgtype)
                if topic == image_topic:
                    image_stamps.append(_stamp(message.header))
                elif msgtype in POSE_TYPES:
                    pose = message.pose.pose if msgtype.endswith("Odometry") else message.pose
                    pose_stamps.append(_stamp(message.header))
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
        nearest = np.where(np.abs(known[left] - stamps) <= np.abs(known[right] - stamps), left, right)
        close = np.abs(known[nearest] - stamps) <= pairing_tolerance_ns
        positions[close] = values[nearest[close]]
    return FramePositions(stamps, positions)


def read_ground_truth(path, *, queries: int) -> np.ndarray:
    """Read a CSV of ``query,reference`` index pairs (0-based, header optional).

    Returns the true reference index of each of ``queries`` query frames; -1 where
    the file names none (the query has no true match).
    """
    truth = np.full(queries, -1, dtype=np.int64)
    try:
        with open(path, newline="") as handle:
            for line_number, row in enumerate(csv.reader(handle), start=1):
                if not row or row[0].strip().startswith("#"):
                    continue
                try:
                    query, reference = int(row[0]), int(row[1])
                except (ValueError, IndexError):
                    if line_number == 1:
                        continue
                    raise ImageFolderError(f"{path}:{line_number}: expected 'query,reference' integers, got {row}")
                if not 0 <= query < queries:
                    raise ImageFolderError(f"{path}:{line_number}: query index {query} outside 0..{queries - 1}")
                truth[query] = reference
    except OSError as error:
        raise ImageFolderError(f"{path}: {error.strerror}") from error
    return truth


def read_positions_csv(path) -> dict[int, tuple[float, float, float | None]]:
    """A CSV with a header row and columns ``index, x, y`` (metres; optional ``heading`` in rad).

    Returns ``{frame index: (x, y, heading or None)}`` for the rows it has.
    """
    out: dict[int, tuple[float, float, float | None]] = {}
    with open(path, newline="") as handle:
        rows = csv.DictReader(handle)
        if rows.fieldnames is None:
            raise ValueError(f"{path}: empty ground-truth CSV")
        names = {n.strip().lower(): n for n in rows.fieldnames}
        for column in ("index", "x", "y"):
            if column not in names:
                raise ValueError(f"{path}: ground-truth CSV needs columns index,x,y (got {rows.fieldnames})")
        for row in rows:
            heading = row.get(names["heading"], "") if "heading" in names else ""
            out[int(float(row[names["index"]]))] = (
                float(row[names["x"]]), float(row[names["y"]]),
                float(heading) if str(heading).strip() else None)
    return out
