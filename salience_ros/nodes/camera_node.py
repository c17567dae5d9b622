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
Camera node: camera images in (``image_raw``), processed frames (mono8) out on ``salience/frame``.

Names are relative: ``-r __ns:=/robot1`` moves both, ``-r image_raw:=/my/camera`` the input. The
input is a sensor subscription (best effort unless ``qos_overrides`` say otherwise); the frame size
is fixed while running (seqslam_node's map holds frames of one size).
"""

from __future__ import annotations

# First: a Ctrl-C during the imports below ends the process quietly.
from .stopping import quiet_imports

quiet_imports(__name__)

import sys  # noqa: E402, I100

from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import CompressedImage, Image  # noqa: E402

from . import declarations  # noqa: E402
from .toolkit import (  # noqa: E402
    final_log,
    FRAMES,
    NodeDiagnostics,
    qos_text,
    run,
    sensor_subscription,
    ThrottledWarnings,
    ValidatedParameters,
)
from ..core.preprocess import preprocess, PreprocessOptions  # noqa: E402
from ..io.image_messages import compressed_to_array, image_to_array, mono8_message  # noqa: E402
from ..io.parameters import CHOICES, roi_from  # noqa: E402
from ..io.positions import stamp_ns  # noqa: E402

NAME = 'camera_node'
#: A kind of bad image is logged at most once per this many seconds (the first one always).
LOG_INTERVAL_S = 5.0


class CameraNode(Node):
    """Preprocess every camera image with the core and publish it with the input's header."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self._rejected = ThrottledWarnings(self.get_logger(), interval_s=LOG_INTERVAL_S)
        self.published = 0
        self._parameter_guard = ValidatedParameters(
            self, validate=self._validate, apply=self._apply
        )
        values = self._parameter_guard.declare(declarations.camera_node())
        self._options = self._options_from(values)
        self._max_pixels = values['max_pixels']
        self._input_type = values['input_type']
        self._publisher = self.create_publisher(Image, values['output_topic'], FRAMES)
        message_type = CompressedImage if self._input_type == 'compressed' else Image
        self._subscription = sensor_subscription(
            self, message_type, values['input_topic'], self._on_image, depth=values['input_depth']
        )
        self.diagnostics = NodeDiagnostics(
            self, expects='images', timeout_s=values['input_timeout'], values=self._figures
        )
        self.get_logger().info(
            f'ready: {self._subscription.topic_name} ({message_type.__name__}, '
            f'{qos_text(self._subscription)}) -> {self._publisher.topic_name} '
            f'{self._options.width}x{self._options.height}, patch {self._options.patch_side}, '
            f'roi {self._options.roi}'
        )

    @staticmethod
    def _options_from(values: dict) -> PreprocessOptions:
        return PreprocessOptions(
            width=int(values['frame_width']),
            height=int(values['frame_height']),
            patch_side=int(values['patch_side']),
            roi=roi_from(values['roi']),
        )

    def _current(self) -> dict:
        names = ('frame_width', 'frame_height', 'patch_side', 'roi')
        return {n: self.get_parameter(n).value for n in names if self.has_parameter(n)}

    def _validate(self, changes: dict) -> str | None:
        if 'input_type' in changes and changes['input_type'] not in CHOICES[NAME]['input_type']:
            return f"input_type must be 'image' or 'compressed', got {changes['input_type']!r}"
        if 'roi' in changes:
            roi = list(changes['roi'])
            if len(roi) != 4 or any(int(v) < 0 for v in roi):
                return f'roi must be 4 integers >= 0 [x, y, width, height], got {roi}'
        merged = self._current() | {
            k: v
            for k, v in changes.items()
            if k in ('frame_width', 'frame_height', 'patch_side', 'roi')
        }
        if len(merged) == 4:
            self._options_from(merged)  # raises ValueError with the reason
        return None

    def _apply(self, changes: dict) -> None:
        if {'frame_width', 'frame_height', 'patch_side', 'roi'} & set(changes):
            self._options = self._options_from(self._current())
            self.get_logger().info(f'preprocessing now {self._options}')
        if 'max_pixels' in changes:
            self._max_pixels = int(changes['max_pixels'])

    def _figures(self) -> dict:
        options = self._options
        return {
            'frame_size': f'{options.width}x{options.height}',
            'patch_side': options.patch_side,
            'input': self._subscription.topic_name,
            'output': self._publisher.topic_name,
        }

    def _on_image(self, message) -> None:
        self.diagnostics.received()
        try:
            if self._input_type == 'compressed':
                image = compressed_to_array(message, max_pixels=self._max_pixels)
            else:
                image = image_to_array(message, max_pixels=self._max_pixels)
            frame = preprocess(image, options=self._options)
        except ValueError as error:  # ImageMessageError (one class per kind) or the core's reason
            stamp = message.header.stamp
            self.diagnostics.skip(ThrottledWarnings.kind_of(error))
            self._rejected.warn_error(
                error,
                lambda count, error=error: (
                    f'skipped image {stamp.sec}.{stamp.nanosec:09d} '
                    f'({count} so far like it): {error}'
                ),
            )
            return
        self._publisher.publish(mono8_message(Image, frame, header=message.header))
        self.published += 1
        self.diagnostics.sent(stamp_ns(message.header))

    def destroy_node(self) -> None:
        total = self._rejected.total
        final_log(
            self,
            'info',
            f'published {self.published} frames, skipped {total} bad images'
            + (f' ({dict(self._rejected.counts)})' if total else ''),
        )
        super().destroy_node()


def main(argv=None) -> int:
    return run(CameraNode, argv, name=NAME)


if __name__ == '__main__':
    sys.exit(main())
