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
The bundled synthetic demo bag: the route world of :mod:`.world` driven twice, as a rosbag2 bag.

Written with :mod:`salience_ros.io.image_bags` (topics, message layout, traverse metadata).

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

from pathlib import Path

from .world import render_route, RouteWorld, second_traverse_conditions
from ..io.image_bags import (
    bag_output,
    BAG_START_NS,
    BagMessages,
    check_bag_output,
    IMAGE_TOPIC,
    KEY_GENERATOR,
    KEY_TRAVERSE_FIRST_INDEX,
    KEY_TRAVERSE_START_NS,
    open_writer,
    period_ns,
    POSE_TOPIC,
)

__all__ = ['DEMO_SEED', 'DEMO_START_NS', 'make_demo_bag']

#: Seed of the bundled demo bag (bags/demo_route).
DEMO_SEED = 3
#: Bag time of the first message of the demo bag, ns.
DEMO_START_NS = BAG_START_NS


def make_demo_bag(
    out_dir: str | Path,
    *,
    seed: int = DEMO_SEED,
    frames_per_traverse: int = 300,
    rate_hz: float = 10.0,
    width: int = 256,
    height: int = 128,
    storage: str = 'mcap',
    pause_s: float = 2.0,
    start_ns: int = DEMO_START_NS,
    overwrite: bool = False,
    second_traverse: str = 'changed',
) -> Path:
    """
    Write the synthetic two-traverse demo route as a rosbag2 bag.

    Traverse 1 (clear day) is followed, after ``pause_s`` seconds without
    messages, by traverse 2 (changed conditions, different speed profile) of
    the same route; see :mod:`salience_ros.demo.world`.

    :param out_dir: rosbag2 directory to create (must not exist unless
        ``overwrite``); the mcap file inside is ``<name>.mcap``.
    :param seed: world seed.
    :param frames_per_traverse: frames per traverse (~1.3 m of road per frame).
    :param rate_hz: camera rate (Hz); stamps are spaced ``1/rate_hz`` s.
    :param width, height: image size (pixels); images are ``rgb8``.  The
        defaults (2 x 300 frames of 256x128, exactly 4x the 64x32
        SeqSLAM resolution) are those of the bundled bag, ~6 MB; 320x160
        gives ~8.3 MB.
    :param storage: ``"mcap"`` (zstd chunk-compressed) or ``"sqlite3"``
        (uncompressed).
    :param pause_s: gap (s) between the last frame of traverse 1 and the first
        of traverse 2.
    :param start_ns: bag time (ns since the epoch) of the first frame.
    :param overwrite: replace an existing bag directory.
    :param second_traverse: ``"changed"`` (another day: the bundled bag) or ``"same-day"``
        (the route driven again in one session, a loop for map mode; see
        :func:`salience_ros.demo.world.second_traverse_conditions`).

    Messages: ``/camera/image_raw`` (sensor_msgs/Image, rgb8, frame_id
    "camera") and ``/ground_truth/pose`` (geometry_msgs/PoseStamped,
    frame_id "map", x/y in metres, yaw in the quaternion) with identical
    stamps, ``header.stamp`` = bag time.  The traverse boundary is stored
    in the bag's ``custom_data`` (see :func:`salience_ros.io.image_bags.traverse_info`):
    ``salience_ros.traverse_first_index`` = "0,<frames_per_traverse>" (index
    into the image stream) and ``salience_ros.traverse_start_ns``.

    Every argument and the output folder are checked before the route is rendered; a failure
    while writing leaves no partial bag (and a replaced one in place).

    Returns the bag directory.
    """
    period = period_ns(rate_hz)
    n = int(frames_per_traverse)
    if n != frames_per_traverse or n < 2:
        raise ValueError(f'frames per traverse must be an integer >= 2, got {frames_per_traverse}')
    if int(seed) != seed or seed < 0:
        raise ValueError(f'seed must be an integer >= 0, got {seed}')
    if width < 8 or height < 8:
        raise ValueError(f'image size must be at least 8 x 8 pixels, got {width} x {height}')
    if not pause_s >= 0:
        raise ValueError(f'pause must be >= 0 s, got {pause_s}')
    if storage.lower() not in ('mcap', 'sqlite3'):
        raise ValueError(f"storage must be 'mcap' or 'sqlite3', got {storage!r}")
    conditions = {1: None, 2: second_traverse_conditions(second_traverse)}
    out_dir = check_bag_output(out_dir, overwrite=overwrite)
    world = RouteWorld(seed)
    traverses = [
        render_route(
            seed=seed,
            frames=n,
            width=width,
            height=height,
            traverse=t,
            world=world,
            conditions=conditions[t],
        )
        for t in (1, 2)
    ]
    t2_start = start_ns + (n - 1) * period + int(round(pause_s * 1e9)) + period
    starts = [start_ns, t2_start]

    msgs = BagMessages()
    with bag_output(out_dir, overwrite=overwrite):
        _write(
            open_writer(out_dir, storage),
            msgs,
            traverses,
            starts,
            period,
            n=n,
            seed=seed,
            width=width,
            height=height,
            rate_hz=rate_hz,
            pause_s=pause_s,
            second_traverse=second_traverse,
        )
    return out_dir


def _write(
    writer,
    msgs: BagMessages,
    traverses,
    starts,
    period: int,
    *,
    n: int,
    seed: int,
    width: int,
    height: int,
    rate_hz: float,
    pause_s: float,
    second_traverse: str,
) -> None:
    writer.set_custom_data(KEY_TRAVERSE_FIRST_INDEX, f'0,{n}')
    writer.set_custom_data(KEY_TRAVERSE_START_NS, ','.join(str(s) for s in starts))
    writer.set_custom_data(
        KEY_GENERATOR,
        f'salience_ros.demo.world seed={seed} frames_per_traverse={n} width={width} '
        f'height={height} '
        f'rate_hz={rate_hz:g} pause_s={pause_s:g}'
        + ('' if second_traverse == 'changed' else f' second_traverse={second_traverse}'),
    )
    with writer:
        img_conn = writer.add_connection(IMAGE_TOPIC, 'sensor_msgs/msg/Image', typestore=msgs.ts)
        pose_conn = writer.add_connection(
            POSE_TOPIC, 'geometry_msgs/msg/PoseStamped', typestore=msgs.ts
        )
        for trav, t0 in zip(traverses, starts):
            for k in range(len(trav)):
                stamp = t0 + k * period
                writer.write(img_conn, stamp, msgs.image(trav.images[k], stamp))
                writer.write(
                    pose_conn,
                    stamp,
                    msgs.pose(trav.xy[k, 0], trav.xy[k, 1], trav.heading[k], stamp),
                )
