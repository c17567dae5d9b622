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
Broken input into real camera node processes.

Each bad message is logged with its reason, counted and skipped, the node keeps running and every
good message still comes out.

All nodes are child processes with ``ros_env`` (own ROS_DOMAIN_ID, the localhost Fast DDS
profile); this process publishes and observes on ``rclpy_context``.

Defined behaviours checked here:

* camera node: short data, unsupported encodings (yuv422, 32FC1, bayer), zero size, more than
  ``max_pixels``, a step shorter than a row, undecodable compressed data -> skipped with the
  reason (logged at most every 5 s per kind), counted (``skipped N bad images`` at shutdown);
* the malformed bags of ../shared (Image claiming 640x480 rgb8 with 30 bytes, CompressedImage of
  10 bytes), interleaved with good images in a bag written by ``write_bag`` and replayed (remapped)
  by the replay node into two camera nodes (raw and compressed): every good image comes out.

The SeqSLAM node's broken-input tests (bad frames, odd stamps, invalid masks while frames flow) are
in test/nodes/test_seqslam_node.py, the learner's (ground truth stops) in test_learner_node.py.
"""

from __future__ import annotations

from pathlib import Path
import sys

from builtin_interfaces.msg import Time
import cv2
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from salience_ros.core.preprocess import preprocess, PreprocessOptions
from salience_ros.io.bags import open_bag, write_bag
from salience_ros.io.image_messages import image_to_array
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import Header
from support.paths import needs_shared_data, shared_data
from support.ros import Probe, stamp as _stamp

pytestmark = pytest.mark.ros
MALFORMED = shared_data('malformed_bags')
RELIABLE = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
T0 = 1_700_000_000_000_000_000


def _raw(image: np.ndarray, encoding: str, k: int) -> Image:
    message = Image(
        header=Header(frame_id='cam', stamp=_stamp(k)),
        height=image.shape[0],
        width=image.shape[1],
        encoding=encoding,
        is_bigendian=0,
    )
    rows = image.reshape(image.shape[0], -1).view(np.uint8)
    message.step, message.data = rows.shape[1], rows.tobytes()
    return message


def _camera(processes, ros_env, *extra, name='camera_node'):
    return processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.camera_node',
            '--ros-args',
            '--params-file',
            'config/camera_node.yaml',
            '-r',
            f'__node:={name}',
            '-p',
            'input_depth:=500',
            *extra,
        ],
        env=ros_env,
        ready='ready:',
        timeout=60,
        name=name,
    )


# -- camera node ----------------------------------------------------------------------------------


def test_camera_node_skips_every_kind_of_bad_image_and_keeps_the_good(
    rclpy_context, ros_env, processes
):
    camera = _camera(processes, ros_env, '-p', 'max_pixels:=100000')
    probe = Probe(rclpy_context)
    frames = probe.record(Image, '/salience/frame')
    publisher = probe.node.create_publisher(Image, '/image_raw', RELIABLE)
    probe.connected(publisher, '/salience/frame')
    rng = np.random.default_rng(5)
    messages, good = [], []
    bad_kinds = {}

    def add_bad(message, reason):
        messages.append(message)
        bad_kinds[reason] = bad_kinds.get(reason, 0) + 1

    for k in range(40):
        if k % 3 == 0:  # a good rgb8 image
            image = rng.integers(0, 256, (120, 160, 3), dtype=np.uint8)
            messages.append(_raw(image, 'rgb8', k))
            good.append((k, image))
            continue
        variant = k % 8
        if variant == 1:
            short = _raw(rng.integers(0, 256, (120, 160, 3), dtype=np.uint8), 'rgb8', k)
            short.data = short.data[:30]
            add_bad(short, 'data has 30 bytes')
        elif variant == 2:
            add_bad(
                _raw(rng.integers(0, 256, (120, 160, 2), dtype=np.uint8), 'yuv422', k),
                "unsupported encoding 'yuv422'",
            )
        elif variant == 3:
            add_bad(
                _raw(np.full((120, 160), np.nan, np.float32), '32FC1', k),
                "unsupported encoding '32FC1'",
            )
        elif variant == 4:
            add_bad(
                Image(
                    header=Header(stamp=_stamp(k)), encoding='mono8', height=0, width=160, step=160
                ),
                'zero size',
            )
        elif (
            variant == 5
        ):  # 400 x 300 = 120 000 pixels > max_pixels 100 000 (data never looked at)
            add_bad(
                Image(
                    header=Header(stamp=_stamp(k)),
                    encoding='mono8',
                    height=300,
                    width=400,
                    step=400,
                    data=b'\0' * 16,
                ),
                'exceeds the limit of 100000 pixels',
            )
        elif variant == 6:
            add_bad(
                Image(
                    header=Header(stamp=_stamp(k)),
                    encoding='rgb8',
                    height=2,
                    width=100,
                    step=10,
                    data=b'\0' * 20,
                ),
                'step 10 is shorter',
            )
        else:
            add_bad(
                _raw(rng.integers(0, 256, (120, 160), dtype=np.uint8), 'bayer_rggb8', k),
                "unsupported encoding 'bayer_rggb8'",
            )
    probe.publish_all(publisher, messages)
    assert probe.spin_until(lambda: len(frames) == len(good), 30), camera.output
    assert [f.header.stamp.sec for f in frames] == [2000 + k for k, _ in good]
    for frame, (_, image) in zip(frames, good):
        assert np.array_equal(
            image_to_array(frame), preprocess(image, options=PreprocessOptions())
        )
    # one log line per kind within 5 s (the first of its kind, with its full reason); the camera
    # node's kind is the reason's first words, so all unsupported encodings are one kind
    warnings = [line for line in camera.output.splitlines() if 'skipped image' in line]
    kinds = [
        '): data has',
        '): unsupported encoding',
        '): image has zero size',
        'exceeds the limit',
        '): step',
    ]
    assert len(warnings) == len(kinds), warnings
    for kind in kinds:
        assert sum(kind in line for line in warnings) == 1, (kind, warnings)
    first_encoding = next(r for r in bad_kinds if r.startswith('unsupported encoding'))
    for reason in bad_kinds:
        if not reason.startswith('unsupported encoding') or reason == first_encoding:
            assert any(reason in line for line in warnings), (reason, warnings)
    assert camera.returncode is None  # still running
    assert camera.stop() == 0
    assert (
        f'published {len(good)} frames, skipped {sum(bad_kinds.values())} bad images'
        in camera.output
    )


def _malformed_mixed_bag(source: Path, target: Path) -> tuple[Path, list[int], list[int], list]:
    """Return the malformed bag's Image and CompressedImage messages interleaved with good ones."""
    with open_bag(source) as bag:
        bad = {m.msgtype: [] for m in bag.messages()}
        for m in bag.messages():
            bad[m.msgtype].append(m.rawdata)
    bad_images, bad_compressed = (
        bad['sensor_msgs/msg/Image'],
        bad['sensor_msgs/msg/CompressedImage'],
    )
    assert len(bad_images) == len(bad_compressed) == 2
    rng = np.random.default_rng(9)
    records, good_raw, good_compressed, images = [], [], [], []
    for k in range(12):
        t = T0 + k * 40_000_000
        image = rng.integers(0, 256, (96, 128, 3), dtype=np.uint8)
        images.append(image)
        header = Header(frame_id='good', stamp=Time(sec=3000 + k, nanosec=0))
        message = _raw(image, 'rgb8', 0)
        message.header = header
        records.append(
            (
                '/test/sensor_msgs/image',
                'sensor_msgs/msg/Image',
                t,
                bytes(serialize_message(message)),
            )
        )
        good_raw.append(3000 + k)
        png = CompressedImage(
            header=header, format='png', data=cv2.imencode('.png', image[..., ::-1])[1].tobytes()
        )
        records.append(
            (
                '/test/sensor_msgs/compressed_image',
                'sensor_msgs/msg/CompressedImage',
                t + 1_000_000,
                bytes(serialize_message(png)),
            )
        )
        good_compressed.append(3000 + k)
        if k in (2, 7):  # the malformed messages, as recorded, between good ones
            j = 0 if k == 2 else 1
            records.append(
                ('/test/sensor_msgs/image', 'sensor_msgs/msg/Image', t + 2_000_000, bad_images[j])
            )
            records.append(
                (
                    '/test/sensor_msgs/compressed_image',
                    'sensor_msgs/msg/CompressedImage',
                    t + 3_000_000,
                    bad_compressed[j],
                )
            )
    return write_bag(target, records), good_raw, good_compressed, images


@needs_shared_data('malformed_bags')
@pytest.mark.parametrize('name', ['test_bag_mcap', 'test_bag_sqlite3'])
def test_malformed_bag_replayed_into_camera_nodes(
    name, tmp_path, rclpy_context, ros_env, processes
):
    bag, good_raw, good_compressed, images = _malformed_mixed_bag(
        MALFORMED / name, tmp_path / 'mixed'
    )
    # reliable inputs, as run makes them: best effort may drop a 900 KB frame on a busy machine,
    # and this test is about which frames are skipped, not about the link
    raw_camera = _camera(
        processes,
        ros_env,
        '-p',
        'input_topic:=/camera/image_raw',
        '-p',
        'qos_overrides./camera/image_raw.subscription.reliability:=reliable',
    )
    compressed_camera = _camera(
        processes,
        ros_env,
        '-p',
        'input_topic:=/camera/compressed',
        '-p',
        'qos_overrides./camera/compressed.subscription.reliability:=reliable',
        '-p',
        'input_type:=compressed',
        '-p',
        'output_topic:=/salience/frame_compressed',
        name='camera_compressed',
    )
    probe = Probe(rclpy_context)
    raw_frames = probe.record(Image, '/salience/frame')
    compressed_frames = probe.record(Image, '/salience/frame_compressed')
    # the replay waits for the cameras' subscriptions, not for ours to the cameras: match those
    # first
    assert probe.spin_until(
        lambda: (
            probe.node.count_publishers('/salience/frame') >= 1
            and probe.node.count_publishers('/salience/frame_compressed') >= 1
        ),
        20,
    )
    probe.spin_until(lambda: False, 0.5)  # let the cameras' side of the match settle too
    replay = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.cli',
            'replay',
            str(bag),
            '--no-clock',
            '--wait-for-subscribers',
            '20',
            '--remap',
            '/test/sensor_msgs/image:=/camera/image_raw',
            '/test/sensor_msgs/compressed_image:=/camera/compressed',
        ],
        env=ros_env,
        name='replay',
    )
    assert probe.spin_until(
        lambda: (
            replay.returncode is not None
            and len(raw_frames) == len(good_raw)
            and len(compressed_frames) == len(good_compressed)
        ),
        40,
    ), raw_camera.output + compressed_camera.output + replay.output
    assert replay.wait(10) == 0
    assert [f.header.stamp.sec for f in raw_frames] == good_raw
    assert [f.header.stamp.sec for f in compressed_frames] == good_compressed
    for frame, image in zip(raw_frames, images):
        assert np.array_equal(
            image_to_array(frame), preprocess(image, options=PreprocessOptions())
        )
    raw_camera.wait_for_line(r'data has 30 bytes, rgb8 640x480', timeout=5)
    compressed_camera.wait_for_line(
        r"compressed data \(10 bytes, format 'jpeg'\) is not a decodable", timeout=5
    )
    assert raw_camera.returncode is None and compressed_camera.returncode is None
    assert raw_camera.stop() == 0 and compressed_camera.stop() == 0
    assert f'published {len(good_raw)} frames, skipped 2 bad images' in raw_camera.output
    assert (
        f'published {len(good_compressed)} frames, skipped 2 bad images'
        in compressed_camera.output
    )
