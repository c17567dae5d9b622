"""Ground truth from bags: the position (metres) of every camera frame, paired by stamp."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bags import BagError, open_bag

POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Odometry")


@dataclass(frozen=True)
class FramePositions:
    """Header stamps (ns) of a bag's camera frames in order, and their positions (metres; NaN = unknown)."""

    stamps_ns: np.ndarray
    positions: np.ndarray


def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def _stamp(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def frame_positions(bag_path, *, image_topic: str = "/camera/image_raw", pose_topic: str = "/ground_truth/pose",
                    pairing_tolerance_ns: int = 50_000_000) -> FramePositions:
    """Stamps of every image on ``image_topic`` and the pose nearest in stamp (within the tolerance).

    Poses may be ``geometry_msgs/msg/PoseStamped`` or ``nav_msgs/msg/Odometry``; a
    bag without ``pose_topic`` gives NaN positions. A recording cut short (an mcap file
    without a valid footer) is read up to the cut, as the replay node plays it.
    """
    store = _typestore()
    image_stamps: list[int] = []
    pose_stamps: list[int] = []
    xyz: list[tuple[float, float, float]] = []
    with open_bag(bag_path, recover=True) as bag:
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
