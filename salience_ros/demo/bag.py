"""Write rosbag2 bags: the bundled synthetic demo route, or any image folder.

Both writers use ``rosbags`` (no ROS installation needed) with the ROS 2
Jazzy type store and rosbag2 metadata version 9 (the Jazzy format).

Topics
------
``/camera/image_raw``  sensor_msgs/msg/Image, ``frame_id`` "camera",
``header.stamp`` equal to the bag (log) time.
``/ground_truth/pose`` geometry_msgs/msg/PoseStamped, ``frame_id`` "map",
position in metres, yaw about +z; same stamps as the images.

Reproducibility
---------------
The bag bytes depend only on the arguments: stamps start at a fixed epoch
(:data:`DEMO_START_NS`), the rosbags mcap writer stores no wall-clock time,
random id or host information (its header names the library as
``rosbags-<version>``, so a different rosbags version may change bytes), and
zstd chunk compression is deterministic for a given zstd library.  The mcap
file is named after the bag directory, so the same seed written to the same
directory name gives identical bytes.
"""

from __future__ import annotations

import csv
import re
import shutil
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from .world import RouteWorld, render_route

__all__ = [
    "DEMO_SEED",
    "DEMO_START_NS",
    "IMAGE_TOPIC",
    "POSE_TOPIC",
    "bag_from_images",
    "demo_bag_info",
    "make_demo_bag",
]

#: Seed of the bundled demo bag (bags/demo_route).
DEMO_SEED = 3
#: Bag time of the first message of every bag written here (2023-11-14T22:13:20Z), ns.
DEMO_START_NS = 1_700_000_000_000_000_000
IMAGE_TOPIC = "/camera/image_raw"
POSE_TOPIC = "/ground_truth/pose"
#: custom_data keys written into the bag metadata.
KEY_TRAVERSE_FIRST_INDEX = "salience_ros.traverse_first_index"
KEY_TRAVERSE_START_NS = "salience_ros.traverse_start_ns"
KEY_GENERATOR = "salience_ros.generator"

_IMAGE_EXTS = {".png", ".jpg", ".jpeg"}


# --------------------------------------------------------------------------
# message helpers
# --------------------------------------------------------------------------


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


class _Msgs:
    """Builds and serialises the few message types needed."""

    def __init__(self) -> None:
        self.ts = _typestore()
        t = self.ts.types
        self.Time = t["builtin_interfaces/msg/Time"]
        self.Header = t["std_msgs/msg/Header"]
        self.Image = t["sensor_msgs/msg/Image"]
        self.PoseStamped = t["geometry_msgs/msg/PoseStamped"]
        self.Pose = t["geometry_msgs/msg/Pose"]
        self.Point = t["geometry_msgs/msg/Point"]
        self.Quaternion = t["geometry_msgs/msg/Quaternion"]

    def header(self, stamp_ns: int, frame_id: str):
        return self.Header(stamp=self.Time(sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000)),
                           frame_id=frame_id)

    def image(self, img: np.ndarray, stamp_ns: int, frame_id: str = "camera") -> bytes:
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
        return bytes(self.ts.serialize_cdr(msg, "sensor_msgs/msg/Image"))

    def pose(self, x: float, y: float, yaw: float, stamp_ns: int, frame_id: str = "map") -> bytes:
        msg = self.PoseStamped(
            header=self.header(stamp_ns, frame_id),
            pose=self.Pose(
                position=self.Point(x=float(x), y=float(y), z=0.0),
                orientation=self.Quaternion(x=0.0, y=0.0, z=float(np.sin(0.5 * yaw)), w=float(np.cos(0.5 * yaw))),
            ),
        )
        return bytes(self.ts.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped"))


def _encoding(img: np.ndarray) -> tuple[str, int]:
    """sensor_msgs/Image encoding and row step (bytes) for an array."""
    if img.dtype == np.uint8:
        depth = "8"
    elif img.dtype == np.uint16:
        depth = "16"
    else:
        raise ValueError(f"unsupported image dtype {img.dtype}")
    if img.ndim == 2:
        return f"mono{depth}", img.shape[1] * img.itemsize
    if img.ndim == 3 and img.shape[2] == 3:
        return f"rgb{depth}", img.shape[1] * 3 * img.itemsize
    raise ValueError(f"unsupported image shape {img.shape}")


def _open_writer(out_dir: Path, storage: str, overwrite: bool):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

    storage = storage.lower()
    if storage not in ("mcap", "sqlite3"):
        raise ValueError(f"storage must be 'mcap' or 'sqlite3', got {storage!r}")
    if out_dir.exists():
        if not overwrite:
            raise FileExistsError(f"{out_dir} exists (pass overwrite=True to replace it)")
        if not (out_dir / "metadata.yaml").exists() and any(out_dir.iterdir()):
            raise FileExistsError(f"{out_dir} exists and does not look like a rosbag2 directory; not removing it")
        shutil.rmtree(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    writer = Writer(out_dir, version=9, storage_plugin=plugin)
    if plugin == StoragePlugin.MCAP:
        # zstd chunk compression inside the mcap file; readers decompress transparently
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    return writer


def _period_ns(rate_hz: float) -> int:
    if not rate_hz > 0:
        raise ValueError("rate_hz must be > 0")
    return int(round(1e9 / rate_hz))


# --------------------------------------------------------------------------
# demo bag
# --------------------------------------------------------------------------


def make_demo_bag(
    out_dir: str | Path,
    *,
    seed: int = DEMO_SEED,
    frames_per_traverse: int = 300,
    rate_hz: float = 10.0,
    width: int = 256,
    height: int = 128,
    storage: str = "mcap",
    pause_s: float = 2.0,
    start_ns: int = DEMO_START_NS,
    overwrite: bool = False,
) -> Path:
    """Write the synthetic two-traverse demo route as a rosbag2 bag.

    Traverse 1 (clear day) is followed, after ``pause_s`` seconds without
    messages, by traverse 2 (changed conditions, different speed profile) of
    the same route; see :mod:`salience_ros.demo.world`.

    Args:
        out_dir: rosbag2 directory to create (must not exist unless
            ``overwrite``); the mcap file inside is ``<name>.mcap``.
        seed: world seed.
        frames_per_traverse: frames per traverse (~1.3 m of road per frame).
        rate_hz: camera rate (Hz); stamps are spaced ``1/rate_hz`` s.
        width, height: image size (pixels); images are ``rgb8``.  The
            defaults (2 x 300 frames of 256x128, exactly 4x the 64x32
            SeqSLAM resolution) are those of the bundled bag, ~6 MB; 320x160
            gives ~8.3 MB.
        storage: ``"mcap"`` (zstd chunk-compressed) or ``"sqlite3"``
            (uncompressed).
        pause_s: gap (s) between the last frame of traverse 1 and the first
            of traverse 2.
        start_ns: bag time (ns since the epoch) of the first frame.
        overwrite: replace an existing bag directory.

    Messages: ``/camera/image_raw`` (sensor_msgs/Image, rgb8, frame_id
    "camera") and ``/ground_truth/pose`` (geometry_msgs/PoseStamped,
    frame_id "map", x/y in metres, yaw in the quaternion) with identical
    stamps, ``header.stamp`` = bag time.  The traverse boundary is stored
    in the bag's ``custom_data`` (see :func:`demo_bag_info`):
    ``salience_ros.traverse_first_index`` = "0,<frames_per_traverse>" (index
    into the image stream) and ``salience_ros.traverse_start_ns``.

    Returns:
        The bag directory.
    """
    out_dir = Path(out_dir)
    period = _period_ns(rate_hz)
    n = int(frames_per_traverse)
    world = RouteWorld(seed)
    traverses = [render_route(seed=seed, frames=n, width=width, height=height, traverse=t, world=world) for t in (1, 2)]
    t2_start = start_ns + (n - 1) * period + int(round(pause_s * 1e9)) + period
    starts = [start_ns, t2_start]

    msgs = _Msgs()
    writer = _open_writer(out_dir, storage, overwrite)
    writer.set_custom_data(KEY_TRAVERSE_FIRST_INDEX, f"0,{n}")
    writer.set_custom_data(KEY_TRAVERSE_START_NS, ",".join(str(s) for s in starts))
    writer.set_custom_data(
        KEY_GENERATOR,
        f"salience_ros.demo.world seed={seed} frames_per_traverse={n} width={width} height={height} "
        f"rate_hz={rate_hz:g} pause_s={pause_s:g}",
    )
    with writer:
        img_conn = writer.add_connection(IMAGE_TOPIC, "sensor_msgs/msg/Image", typestore=msgs.ts)
        pose_conn = writer.add_connection(POSE_TOPIC, "geometry_msgs/msg/PoseStamped", typestore=msgs.ts)
        for trav, t0 in zip(traverses, starts):
            for k in range(len(trav)):
                stamp = t0 + k * period
                writer.write(img_conn, stamp, msgs.image(trav.images[k], stamp))
                writer.write(pose_conn, stamp, msgs.pose(trav.xy[k, 0], trav.xy[k, 1], trav.heading[k], stamp))
    return out_dir


def demo_bag_info(bag_dir: str | Path) -> dict:
    """Traverse boundaries of a bag written by :func:`make_demo_bag`.

    Returns:
        ``{"traverse_first_index": [0, n], "traverse_start_ns": [t1, t2],
        "generator": str}`` read from the bag's metadata ``custom_data``
        (empty lists if absent).
    """
    import yaml

    meta = yaml.safe_load((Path(bag_dir) / "metadata.yaml").read_text())
    custom = (meta.get("rosbag2_bagfile_information", {}) or {}).get("custom_data") or {}

    def ints(key: str) -> list[int]:
        v = custom.get(key, "")
        return [int(x) for x in str(v).split(",") if x.strip()]

    return {
        "traverse_first_index": ints(KEY_TRAVERSE_FIRST_INDEX),
        "traverse_start_ns": ints(KEY_TRAVERSE_START_NS),
        "generator": custom.get(KEY_GENERATOR, ""),
    }


# --------------------------------------------------------------------------
# image folder -> bag
# --------------------------------------------------------------------------


def _natural_key(name: str):
    return [int(p) if p.isdigit() else p.lower() for p in re.split(r"(\d+)", name)]


def list_images(image_dir: str | Path) -> list[Path]:
    """PNG / JPEG files in ``image_dir`` (not recursive), sorted by file name
    (natural order, so ``img2`` < ``img10``; zero-padded names sort as usual)."""
    d = Path(image_dir)
    if not d.is_dir():
        raise NotADirectoryError(d)
    files = [p for p in d.iterdir() if p.is_file() and p.suffix.lower() in _IMAGE_EXTS]
    return sorted(files, key=lambda p: _natural_key(p.name))


def _load_image(path: Path) -> np.ndarray:
    """Read an image as mono (H, W) if grey or all channels are equal, else RGB (H, W, 3)."""
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ValueError(f"cannot read image {path}")
    if img.ndim == 3 and img.shape[2] == 4:
        img = img[..., :3]
    if img.ndim == 3 and img.shape[2] == 1:
        img = img[..., 0]
    if img.ndim == 3:
        if np.array_equal(img[..., 0], img[..., 1]) and np.array_equal(img[..., 1], img[..., 2]):
            img = np.ascontiguousarray(img[..., 0])
        else:
            img = np.ascontiguousarray(img[..., ::-1])  # OpenCV BGR -> RGB
    return img


def _read_ground_truth_csv(path: Path) -> dict[int, tuple[float, float, float | None]]:
    """CSV with a header row and columns ``index, x, y`` (+ optional ``heading`` in rad)."""
    out: dict[int, tuple[float, float, float | None]] = {}
    with open(path, newline="") as fh:
        rows = csv.DictReader(fh)
        if rows.fieldnames is None:
            raise ValueError(f"{path}: empty ground-truth CSV")
        names = {n.strip().lower(): n for n in rows.fieldnames}
        for col in ("index", "x", "y"):
            if col not in names:
                raise ValueError(f"{path}: ground-truth CSV needs columns index,x,y (got {rows.fieldnames})")
        for row in rows:
            h = row.get(names["heading"], "") if "heading" in names else ""
            out[int(float(row[names["index"]]))] = (
                float(row[names["x"]]),
                float(row[names["y"]]),
                float(h) if str(h).strip() else None,
            )
    return out


def bag_from_images(
    image_dir: str | Path,
    out_dir: str | Path,
    *,
    rate_hz: float = 10.0,
    ground_truth: str | Path | Sequence[Sequence[float]] | None = None,
    topic: str = IMAGE_TOPIC,
    storage: str = "mcap",
    pose_topic: str = POSE_TOPIC,
    frame_id: str = "camera",
    start_ns: int = DEMO_START_NS,
    limit: int | None = None,
    overwrite: bool = False,
) -> Path:
    """Turn a folder of images into a rosbag2 bag.

    Images (``*.png``, ``*.jpg``, ``*.jpeg``) are taken in file-name order
    (natural sort) and published on ``topic`` as sensor_msgs/Image: ``mono8``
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
      ``heading`` in radians): a pose for every listed index (frames
      without a row get no pose);
    * a sequence of ``(x, y)`` or ``(x, y, heading)`` per frame.

    Args:
        image_dir: folder of images.
        out_dir: rosbag2 directory to create.
        rate_hz: frame rate (Hz).
        ground_truth: see above.
        topic: image topic.
        storage: ``"mcap"`` (zstd chunk-compressed) or ``"sqlite3"``.
        pose_topic: ground-truth topic.
        frame_id: image ``header.frame_id``.
        start_ns: bag time (ns) of the first frame.
        limit: only use the first ``limit`` images.
        overwrite: replace an existing bag directory.

    Returns:
        The bag directory.
    """
    out_dir = Path(out_dir)
    files = list_images(image_dir)
    if limit is not None:
        files = files[: int(limit)]
    if not files:
        raise FileNotFoundError(f"no png/jpg images in {image_dir}")
    period = _period_ns(rate_hz)

    gt: dict[int, tuple[float, float, float | None]]
    if ground_truth is None:
        gt = {i: (float(i), 0.0, None) for i in range(len(files))}
    elif isinstance(ground_truth, (str, Path)):
        gt = _read_ground_truth_csv(Path(ground_truth))
    else:
        gt = {}
        for i, row in enumerate(ground_truth):
            row = list(row)
            gt[i] = (float(row[0]), float(row[1]), float(row[2]) if len(row) > 2 else None)

    msgs = _Msgs()
    writer = _open_writer(out_dir, storage, overwrite)
    writer.set_custom_data("salience_ros.source", str(Path(image_dir).name))
    with writer:
        img_conn = writer.add_connection(topic, "sensor_msgs/msg/Image", typestore=msgs.ts)
        pose_conn = writer.add_connection(pose_topic, "geometry_msgs/msg/PoseStamped", typestore=msgs.ts)
        for i, path in enumerate(files):
            stamp = start_ns + i * period
            writer.write(img_conn, stamp, msgs.image(_load_image(path), stamp, frame_id))
            if i in gt:
                x, y, h = gt[i]
                writer.write(pose_conn, stamp, msgs.pose(x, y, 0.0 if h is None else h, stamp))
    return out_dir

