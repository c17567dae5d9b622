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

"""sensor_msgs Image / CompressedImage <-> numpy, with the reason when a message is unusable."""

from __future__ import annotations

import cv2
import numpy as np

#: Supported raw encodings: (channels, numpy dtype, channel order to RGB(A)).
ENCODINGS = {
    'mono8': (1, np.uint8, None),
    'mono16': (1, np.uint16, None),
    'rgb8': (3, np.uint8, None),
    'bgr8': (3, np.uint8, [2, 1, 0]),
    'rgba8': (4, np.uint8, None),
    'bgra8': (4, np.uint8, [2, 1, 0, 3]),
}
#: Largest image accepted, in pixels (width x height), unless a caller says otherwise.
DEFAULT_MAX_PIXELS = 8192 * 8192


class ImageMessageError(ValueError):
    """
    An image message that cannot be turned into an array (the message says why).

    Each kind of bad image is a subclass; ``kind`` names it in counts and throttled logs.
    """

    kind = 'bad image'


class ShortDataError(ImageMessageError):
    """Fewer data bytes than the image's layout needs (raw), or no data at all (compressed)."""

    kind = 'short data'


class BadStepError(ImageMessageError):
    """A raw image whose ``step`` is shorter than one row of pixels."""

    kind = 'bad step'


class UnsupportedEncodingError(ImageMessageError):
    """A raw encoding not in :data:`ENCODINGS`."""

    kind = 'unsupported encoding'


class ZeroSizeError(ImageMessageError):
    """Width or height 0."""

    kind = 'zero size'


class TooLargeError(ImageMessageError):
    """More pixels than the caller's ``max_pixels``."""

    kind = 'too large'


class UndecodableError(ImageMessageError):
    """Compressed data that is not a decodable jpeg/png image."""

    kind = 'undecodable'


class NotMono8Error(ImageMessageError):
    """A frame that should be a processed mono8 frame and has another encoding."""

    kind = 'not mono8'


class WrongSizeError(ImageMessageError):
    """A frame whose size differs from the frames it is compared with."""

    kind = 'wrong size'


def _check_size(width: int, height: int, max_pixels: int) -> None:
    if width <= 0 or height <= 0:
        raise ZeroSizeError(f'image has zero size ({width}x{height})')
    if width * height > max_pixels:
        raise TooLargeError(
            f'image of {width}x{height} pixels exceeds the limit of {max_pixels} pixels'
        )


def image_to_array(message, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """
    Return a ``sensor_msgs/msg/Image`` as (H, W) grey or (H, W, 3|4) RGB(A) array.

    A view where possible.

    Honours ``step`` (row padding) and ``is_bigendian`` (mono16). Raises
    an ImageMessageError subclass for unsupported encodings, zero or oversized images, a step
    shorter than a row and data shorter than ``step x height``.
    """
    encoding = message.encoding.lower()
    if encoding not in ENCODINGS:
        raise UnsupportedEncodingError(
            f'unsupported encoding {message.encoding!r}; supported: {", ".join(ENCODINGS)}'
        )
    channels, dtype, order = ENCODINGS[encoding]
    width, height, step = int(message.width), int(message.height), int(message.step)
    _check_size(width, height, max_pixels)
    item = np.dtype(dtype).itemsize
    row_bytes = width * channels * item
    if step < row_bytes:
        raise BadStepError(
            f'step {step} is shorter than a {encoding} row of {width} pixels ({row_bytes} bytes)'
        )
    data = message.data
    size = len(data)
    if size < step * (height - 1) + row_bytes:
        raise ShortDataError(
            f'data has {size} bytes, {encoding} {width}x{height} with step {step} '
            f'needs {step * height}'
        )
    buffer = np.frombuffer(data, dtype=np.uint8)
    rows = np.lib.stride_tricks.as_strided(buffer, shape=(height, row_bytes), strides=(step, 1))
    byte_order = '>' if message.is_bigendian else '<'
    pixels = rows.view(np.dtype(dtype).newbyteorder(byte_order) if item > 1 else dtype)
    image = (
        pixels.reshape(height, width, channels) if channels > 1 else pixels.reshape(height, width)
    )
    if item > 1:
        image = image.astype(dtype)  # native byte order
    if order is not None:
        image = image[:, :, order]
    return image


def compressed_to_array(message, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """Return a ``sensor_msgs/msg/CompressedImage`` (jpeg/png) as a grey or RGB array."""
    data = np.frombuffer(bytes(message.data), dtype=np.uint8)
    if data.size == 0:
        raise ShortDataError('compressed image has no data')
    image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    if image is None:
        raise UndecodableError(
            f'compressed data ({data.size} bytes, format {message.format!r}) is not a '
            f'decodable jpeg/png image'
        )
    _check_size(image.shape[1], image.shape[0], max_pixels)
    if image.ndim == 3:
        image = cv2.cvtColor(
            image, cv2.COLOR_BGRA2RGBA if image.shape[2] == 4 else cv2.COLOR_BGR2RGB
        )
    return image


def mono8_frame(message) -> np.ndarray:
    """
    Return a processed frame (``sensor_msgs/msg/Image``, mono8) as a (H, W) uint8 array.

    C-contiguous.

    Raises NotMono8Error for another encoding (a float ``32FC1``/``64FC1`` frame, the only kind
    that can hold NaN, with its count of NaN/inf values), else the errors of
    :func:`image_to_array`.
    """
    encoding = message.encoding
    if encoding == 'mono8':
        return np.ascontiguousarray(image_to_array(message))
    float_types = {'32FC1': np.float32, '64FC1': np.float64}
    if encoding.upper() in float_types:
        dtype = np.dtype(float_types[encoding.upper()]).newbyteorder(
            '>' if message.is_bigendian else '<'
        )
        data = bytes(message.data)
        values = np.frombuffer(data[: len(data) - len(data) % dtype.itemsize], dtype=dtype)
        bad = int(np.count_nonzero(~np.isfinite(values)))
        raise NotMono8Error(
            f'{encoding} frame with {bad} NaN/inf of {values.size} values: expected a mono8 '
            "processed frame (the camera node's output)"
        )
    raise NotMono8Error(f'expected a mono8 processed frame, got {encoding!r}')


def mono8_message(message_type, frame: np.ndarray, *, header):
    """Return a ``sensor_msgs/msg/Image`` of encoding mono8 carrying ``frame`` (uint8, H x W)."""
    frame = np.ascontiguousarray(frame, dtype=np.uint8)
    if frame.ndim != 2:
        raise ValueError(f'mono8 frame must be 2-D, got shape {frame.shape}')
    message = message_type()
    message.header = header
    message.height, message.width = frame.shape
    message.encoding = 'mono8'
    message.is_bigendian = 0
    message.step = frame.shape[1]
    message.data = frame.tobytes()
    return message
