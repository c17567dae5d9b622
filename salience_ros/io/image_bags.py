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
Write rosbag2 bags of camera frames and ground-truth poses (an image folder, or the demo route).

:func:`bag_images` reads a bag's camera images back as arrays.

The writers use ``rosbags`` (no ROS installation needed) with the ROS 2 Jazzy type store and
rosbag2 metadata version 9 (the Jazzy format).

Topics
------
``/camera/image_raw``  sensor_msgs/msg/Image, ``frame_id`` "camera",
``header.stamp`` equal to the bag (log) time.
``/ground_truth/pose`` geometry_msgs/msg/PoseStamped, ``frame_id`` "map",
position in metres, yaw about +z; same stamps as the images.

The names are absolute, as a camera driver in the ``/camera`` namespace records them; a
namespaced replay publishes them in its namespace (``/robot1/camera/image_raw``), and the graph's
camera node reads ``camera/image_raw`` (its own default is ``image_raw``).

A bag of several traverses of one route says where each begins in its metadata's
``custom_data`` (:func:`traverse_info`), so ``salience-ros run`` knows where the reference
pass ends.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
import math
import os
from pathlib import Path
import shutil
from typing import Sequence

import numpy as np

from .bags import jazzy_typestore, open_bag
from .files import check_writable
from .ground_truth import GroundTruthError, read_positions_csv
from .image_messages import image_to_array
from .images import ImageFolderError, list_images, read_image

__all__ = [
    'BAG_START_NS',
    'IMAGE_TOPIC',
    'POSE_TOPIC',
    'BagMessages',
    'bag_from_images',
    'bag_images',
    'bag_output',
    'check_bag_output',
    'open_writer',
    'period_ns',
    'second_traverse_start',
    'traverse_info',
]

#: Bag time of the first message of every bag written here (2023-11-14T22:13:20Z), ns.
BAG_START_NS = 1_700_000_000_000_000_000
IMAGE_TOPIC = '/camera/image_raw'
POSE_TOPIC = '/ground_truth/pose'
#: custom_data keys written into the bag metadata.
KEY_TRAVERSE_FIRST_INDEX = 'salience_ros.traverse_first_index'
KEY_TRAVERSE_START_NS = 'salience_ros.traverse_start_ns'
KEY_GENERATOR = 'salience_ros.generator'


class BagMessages:
    """Builds and serialises the few message types needed."""

    def __init__(self) -> None:
        self.ts = jazzy_typestore()
        t = self.ts.types
        self.Time = t['builtin_interfaces/msg/Time']
        self.Header = t['std_msgs/msg/Header']
        self.Image = t['sensor_msgs/msg/Image']
        self.PoseStamped = t['geometry_msgs/msg/PoseStamped']
        self.Pose = t['geometry_msgs/msg/Pose']
        self.Point = t['geometry_msgs/msg/Point']
        self.Quaternion = t['geometry_msgs/msg/Quaternion']

    def header(self, stamp_ns: int, frame_id: str):
        return self.Header(
            stamp=self.Time(
                sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000)
            ),
            frame_id=frame_id,
        )

    def image(self, img: np.ndarray, stamp_ns: int, frame_id: str = 'camera') -> bytes:
        enc, step = _encoding(img)
        msg = self.Image(
            header=self.header(stamp_ns, frame_id),
            height=int(img.shape[0]),
            width=int(img.shape[1]),
            encoding=enc,
            is_bigendian=0,
            step=step,
            data=np.ascontiguousarray(img).reshape(-1).view(np.uint8),
        )
        return bytes(self.ts.serialize_cdr(msg, 'sensor_msgs/msg/Image'))

    def pose(self, x: float, y: float, yaw: float, stamp_ns: int, frame_id: str = 'map') -> bytes:
        msg = self.PoseStamped(
            header=self.header(stamp_ns, frame_id),
            pose=self.Pose(
                position=self.Point(x=float(x), y=float(y), z=0.0),
                orientation=self.Quaternion(
                    x=0.0, y=0.0, z=float(np.sin(0.5 * yaw)), w=float(np.cos(0.5 * yaw))
                ),
            ),
        )
        return bytes(self.ts.serialize_cdr(msg, 'geometry_msgs/msg/PoseStamped'))


def _mono_if_grey(img: np.ndarray) -> np.ndarray:
    """
    Return a colour image whose channels are all equal as one channel.

    mono8 is a third of rgb8.
    """
    if (
        img.ndim == 3
        and np.array_equal(img[..., 0], img[..., 1])
        and np.array_equal(img[..., 1], img[..., 2])
    ):
        return np.ascontiguousarray(img[..., 0])
    return img


def _encoding(img: np.ndarray) -> tuple[str, int]:
    """sensor_msgs/Image encoding and row step (bytes) for an array."""
    if img.dtype == np.uint8:
        depth = '8'
    elif img.dtype == np.uint16:
        depth = '16'
    else:
        raise ValueError(f'unsupported image dtype {img.dtype}')
    if img.ndim == 2:
        return f'mono{depth}', img.shape[1] * img.itemsize
    if img.ndim == 3 and img.shape[2] == 3:
        return f'rgb{depth}', img.shape[1] * 3 * img.itemsize
    raise ValueError(f'unsupported image shape {img.shape}')


def check_bag_output(out_dir, *, overwrite: bool, what: str = '--out') -> Path:
    """
    Refuse, before any work, a bag folder that cannot be written.

    It exists without ``overwrite`` (the commands' ``--overwrite``), it exists and is not a bag, or
    its folder is not writable. ``what`` names the argument in the error.
    """
    out_dir = Path(out_dir)
    if out_dir.exists():
        if not overwrite:
            raise FileExistsError(f'{what} {out_dir} exists (pass --overwrite to replace it)')
        if not out_dir.is_dir() or (
            not (out_dir / 'metadata.yaml').exists() and any(out_dir.iterdir())
        ):
            raise FileExistsError(
                f'{what} {out_dir} exists and does not look like a rosbag2 bag; not replacing it'
            )
    check_writable(out_dir.parent, what=what, folder=True)
    return out_dir


@contextmanager
def bag_output(out_dir, *, overwrite: bool) -> Iterator[Path]:
    """
    Write a bag into ``out_dir`` inside the block, losing nothing when it fails.

    :func:`check_bag_output` first. An existing bag (``overwrite``) is moved aside and removed
    only when the block succeeds; if the block raises (a bad image half-way, Ctrl-C), the
    partial bag is removed and the old one put back.
    """
    out_dir = check_bag_output(out_dir, overwrite=overwrite)
    backup = None
    if out_dir.exists():
        backup = out_dir.with_name(f'.{out_dir.name}.replaced-{os.getpid()}')
        shutil.rmtree(backup, ignore_errors=True)
        out_dir.rename(backup)
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        yield out_dir
    except BaseException:
        shutil.rmtree(out_dir, ignore_errors=True)
        if backup is not None:
            backup.rename(out_dir)
        raise
    if backup is not None:
        shutil.rmtree(backup, ignore_errors=True)


def open_writer(out_dir: Path, storage: str):
    """
    Return a rosbags writer (metadata version 9) for the new bag folder ``out_dir``.

    See :func:`bag_output`.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

    storage = storage.lower()
    if storage not in ('mcap', 'sqlite3'):
        raise ValueError(f"storage must be 'mcap' or 'sqlite3', got {storage!r}")
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    writer = Writer(out_dir, version=9, storage_plugin=plugin)
    if plugin == StoragePlugin.MCAP:
        # zstd chunk compression inside the mcap file; readers decompress transparently
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    return writer


def period_ns(rate_hz: float) -> int:
    """
    Nanoseconds between frames at ``rate_hz``.

    ValueError unless it is a finite rate > 0 (at most 1 GHz).
    """
    if not (math.isfinite(rate_hz) and 0 < rate_hz <= 1e9):
        raise ValueError(
            f'rate must be a number of frames per second > 0 (at most 1e9), got {rate_hz}'
        )
    return int(round(1e9 / rate_hz))


def _positions(
    ground_truth, frames: int, images: int
) -> dict[int, tuple[float, float, float | None]]:
    """
    Return every frame's position from ``ground_truth`` (see :func:`bag_from_images`).

    Else GroundTruthError: a bag whose frames lack positions would be scored on the frames that
    have them only.
    """
    if ground_truth is None:
        return {i: (float(i), 0.0, None) for i in range(frames)}
    if isinstance(ground_truth, (str, Path)):
        source = str(ground_truth)
        gt = read_positions_csv(Path(ground_truth))
    else:
        source = 'ground truth'
        gt = {}
        for i, row in enumerate(ground_truth):
            row = [float(v) for v in row]
            if len(row) not in (2, 3) or not all(math.isfinite(v) for v in row):
                raise GroundTruthError(
                    f'ground truth row {i}: expected finite (x, y[, heading]), got {row}'
                )
            gt[i] = (row[0], row[1], row[2] if len(row) > 2 else None)
    beyond = sorted(i for i in gt if i >= images)
    if beyond:
        raise GroundTruthError(
            f'{source}: index {beyond[0]} but the folder has {images} images (0..{images - 1})'
        )
    missing = [i for i in range(frames) if i not in gt]
    if missing:
        first = ', '.join(str(i) for i in missing[:5]) + (', ...' if len(missing) > 5 else '')
        raise GroundTruthError(
            f'{source}: no position for {len(missing)} of the {frames} frames (index {first}); '
            'every frame needs one'
        )
    return gt


def traverse_info(bag_dir: str | Path) -> dict:
    """
    Traverse boundaries of a bag that holds several traverses (the demo route).

    Returns ``{"traverse_first_index": [0, n], "traverse_start_ns": [t1, t2],
    "generator": str}`` read from the bag's metadata ``custom_data`` (empty lists if absent:
    also for a single storage file or a folder without metadata.yaml).
    """
    import yaml

    metadata = Path(bag_dir) / 'metadata.yaml'
    if not metadata.is_file():
        return {'traverse_first_index': [], 'traverse_start_ns': [], 'generator': ''}
    meta = yaml.safe_load(metadata.read_text())
    custom = (meta.get('rosbag2_bagfile_information', {}) or {}).get('custom_data') or {}

    def ints(key: str) -> list[int]:
        v = custom.get(key, '')
        return [int(x) for x in str(v).split(',') if x.strip()]

    return {
        'traverse_first_index': ints(KEY_TRAVERSE_FIRST_INDEX),
        'traverse_start_ns': ints(KEY_TRAVERSE_START_NS),
        'generator': custom.get(KEY_GENERATOR, ''),
    }


def bag_from_images(
    image_dir: str | Path,
    out_dir: str | Path,
    *,
    rate_hz: float = 10.0,
    ground_truth: str | Path | Sequence[Sequence[float]] | None = None,
    topic: str = IMAGE_TOPIC,
    storage: str = 'mcap',
    pose_topic: str = POSE_TOPIC,
    frame_id: str = 'camera',
    start_ns: int = BAG_START_NS,
    limit: int | None = None,
    overwrite: bool = False,
) -> Path:
    """
    Turn a folder of images into a rosbag2 bag.

    Images (:func:`salience_ros.io.images.list_images`: its suffixes, natural name
    order) are published on ``topic`` as sensor_msgs/Image: ``mono8``
    if the file is greyscale or RGB with equal channels, else ``rgb8``
    (16-bit files give ``mono16`` / ``rgb16``; an alpha channel is dropped).
    Frame ``i`` is stamped ``start_ns + i / rate_hz`` s (bag time =
    ``header.stamp``).

    Ground truth (geometry_msgs/PoseStamped on ``pose_topic``, frame_id
    "map", same stamps as the images, metres):

    * ``None``: position.x = frame index, y = 0, identity orientation, i.e.
      "a frame's index is its place" (datasets such as Nordland whose
      traverses are frame-aligned);
    * a CSV path with a header and columns ``index, x, y`` (optional
      ``heading`` in radians): a row for every frame (a missing, repeated or
      non-finite one is refused, naming the file, line or indices);
    * a sequence of finite ``(x, y)`` or ``(x, y, heading)``, one per frame.

    Nothing is written before the arguments and the ground truth are checked; an image that
    cannot be read stops the writing, removes the partial bag and keeps a replaced one
    (:func:`bag_output`).

    :param image_dir: folder of images.
    :param out_dir: rosbag2 directory to create.
    :param rate_hz: frame rate (Hz).
    :param ground_truth: see above.
    :param topic: image topic.
    :param storage: ``"mcap"`` (zstd chunk-compressed) or ``"sqlite3"``.
    :param pose_topic: ground-truth topic.
    :param frame_id: image ``header.frame_id``.
    :param start_ns: bag time (ns) of the first frame.
    :param limit: only use the first ``limit`` images.
    :param overwrite: replace an existing bag directory.

    Returns the bag directory.
    """
    period = period_ns(rate_hz)
    if storage.lower() not in ('mcap', 'sqlite3'):
        raise ValueError(f"storage must be 'mcap' or 'sqlite3', got {storage!r}")
    out_dir = check_bag_output(out_dir, overwrite=overwrite)
    files = list_images(image_dir)
    images = len(files)
    if limit is not None:
        files = files[: int(limit)]
    if not files:
        raise ImageFolderError(f'{image_dir}: no images left after limit={limit}')
    gt = _positions(ground_truth, len(files), images)

    msgs = BagMessages()
    with bag_output(out_dir, overwrite=overwrite):
        writer = open_writer(out_dir, storage)
        writer.set_custom_data('salience_ros.source', str(Path(image_dir).name))
        with writer:
            img_conn = writer.add_connection(topic, 'sensor_msgs/msg/Image', typestore=msgs.ts)
            pose_conn = writer.add_connection(
                pose_topic, 'geometry_msgs/msg/PoseStamped', typestore=msgs.ts
            )
            for i, path in enumerate(files):
                stamp = start_ns + i * period
                writer.write(
                    img_conn, stamp, msgs.image(_mono_if_grey(read_image(path)), stamp, frame_id)
                )
                x, y, h = gt[i]
                writer.write(pose_conn, stamp, msgs.pose(x, y, 0.0 if h is None else h, stamp))
    return out_dir


def second_traverse_start(bag) -> int | None:
    """
    Return the first frame index of a demo bag's second traverse, from its metadata.

    None when absent (no metadata.yaml, a single file, unreadable metadata: not a demo bag).
    """
    try:
        first = traverse_info(bag)['traverse_first_index']
    except Exception:  # noqa: BLE001
        return None
    return first[1] if len(first) > 1 else None


def bag_images(bag, *, topic: str = IMAGE_TOPIC) -> Iterator[np.ndarray]:
    """
    Yield the images on ``topic`` of ``bag`` as arrays, in replay order.

    Raises :class:`~salience_ros.io.bags.BagError` for an unreadable bag or a topic it lacks, and
    :class:`~salience_ros.io.image_messages.ImageMessageError` for an image that cannot be decoded.
    """
    typestore = jazzy_typestore()
    with open_bag(bag) as reader:
        for message in reader.messages([topic]):
            yield image_to_array(typestore.deserialize_cdr(message.rawdata, message.msgtype))
