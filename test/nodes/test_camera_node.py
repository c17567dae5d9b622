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
camera_node over DDS: every supported encoding, compressed input, bad images skipped.

Processes run with the project's localhost profile (FASTRTPS_DEFAULT_PROFILES_FILE,
ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT) and their own ROS_DOMAIN_ID via conftest.
"""

from __future__ import annotations

import sys

from builtin_interfaces.msg import Time
import cv2
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from salience_ros.core.preprocess import preprocess, PreprocessOptions
from salience_ros.io.image_messages import image_to_array
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import Header
from support.ros import Probe

pytestmark = pytest.mark.ros
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def _raw(image: np.ndarray, encoding: str, *, pad: int = 0, big_endian: bool = False) -> Image:
    message = Image(encoding=encoding, height=image.shape[0], width=image.shape[1])
    rows = image.astype(image.dtype.newbyteorder('>' if big_endian else '<')).reshape(
        image.shape[0], -1
    )
    rows = rows.view(np.uint8)
    padded = np.zeros((rows.shape[0], rows.shape[1] + pad), np.uint8)
    padded[:, : rows.shape[1]] = rows
    message.step, message.is_bigendian, message.data = (
        padded.shape[1],
        int(big_endian),
        padded.tobytes(),
    )
    return message


class Camera(Probe):
    """Publishes camera messages of ``message_type``; records the processed frames."""

    def __init__(self, context, message_type):
        super().__init__(context, 'camera_probe')
        self.input = self.node.create_publisher(message_type, '/image_raw', RELIABLE)
        self.frames = self.record(Image, '/salience/frame')

    def send(self, messages):
        self.connected(self.input, '/salience/frame')
        for k, message in enumerate(messages):
            message.header = Header(frame_id='cam', stamp=Time(sec=k, nanosec=7))
        self.publish_all(self.input, messages)


def _start(processes, ros_env, *extra):
    return processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.camera_node',
            '--ros-args',
            '--params-file',
            'config/camera_node.yaml',
            *extra,
        ],
        env=ros_env,
        ready='ready:',
        timeout=60,
        name='camera',
    )


def test_every_encoding_and_bad_images_are_skipped(rclpy_context, ros_env, processes):
    camera = _start(processes, ros_env, '-p', 'input_depth:=100')
    probe = Camera(rclpy_context, Image)
    rng = np.random.default_rng(71)
    rgb = rng.integers(0, 256, (120, 200, 3), dtype=np.uint8)
    grey16 = rng.integers(0, 65536, (120, 200), dtype=np.uint16)
    good = [
        (_raw(rgb[..., 0], 'mono8'), rgb[..., 0]),
        (_raw(grey16, 'mono16', big_endian=True), grey16),
        (_raw(grey16, 'mono16', pad=6), grey16),
        (_raw(rgb, 'rgb8', pad=5), rgb),
        (_raw(rgb[..., ::-1].copy(), 'bgr8'), rgb),
        (_raw(np.dstack([rgb, np.full(rgb.shape[:2], 9, np.uint8)]), 'rgba8'), rgb),
        (
            _raw(np.dstack([rgb[..., ::-1], np.full(rgb.shape[:2], 9, np.uint8)]), 'bgra8', pad=3),
            rgb,
        ),
    ]
    short = _raw(rgb, 'rgb8')
    short.data = short.data[:30]
    unknown = _raw(rgb, 'yuv422')
    empty = Image(encoding='mono8', height=0, width=0, step=0)
    messages = [
        good[0][0],
        short,
        *[m for m, _ in good[1:4]],
        unknown,
        empty,
        *[m for m, _ in good[4:]],
    ]
    probe.send(messages)
    assert probe.spin_until(lambda: len(probe.frames) == len(good)), camera.output
    options = PreprocessOptions()
    for frame, (_, source) in zip(probe.frames, good):
        assert frame.encoding == 'mono8' and frame.header.frame_id == 'cam'
        assert np.array_equal(image_to_array(frame), preprocess(source, options=options))
    assert [f.header.stamp.sec for f in probe.frames] == [0, 2, 3, 4, 7, 8, 9]
    camera.wait_for_line(r'data has 30 bytes', timeout=5)
    camera.wait_for_line(r"unsupported encoding 'yuv422'", timeout=5)
    camera.wait_for_line(r'zero size', timeout=5)
    assert camera.returncode is None  # still running
    assert camera.stop() == 0
    assert 'skipped 3 bad images' in camera.output


def test_compressed_jpeg_and_png_and_garbage(rclpy_context, ros_env, processes):
    camera = _start(processes, ros_env, '-p', 'input_type:=compressed')
    probe = Camera(rclpy_context, CompressedImage)
    rng = np.random.default_rng(72)
    rgb = (rng.random((64, 128, 3)) * 255).astype(np.uint8)
    png = CompressedImage(format='png', data=cv2.imencode('.png', rgb[..., ::-1])[1].tobytes())
    jpeg = CompressedImage(format='jpeg', data=cv2.imencode('.jpg', rgb[..., ::-1])[1].tobytes())
    garbage = CompressedImage(format='jpeg', data=b'0123456789')
    probe.send([png, garbage, jpeg])
    assert probe.spin_until(lambda: len(probe.frames) == 2), camera.output
    assert np.array_equal(
        image_to_array(probe.frames[0]), preprocess(rgb, options=PreprocessOptions())
    )
    camera.wait_for_line(r'not a decodable jpeg/png image', timeout=5)


def test_bad_start_up_parameters_are_refused(ros_env, processes):
    node = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.camera_node',
            '--ros-args',
            '-p',
            'roi:=[0, 0, 10]',
        ],
        env=ros_env,
        name='camera',
    )
    assert node.wait(timeout=60) == 2
    assert 'roi must be 4 integers' in node.output
