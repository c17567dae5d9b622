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
Image folders: which files are frames, in which order, and how one is read.

A folder's frames are its files with one of :data:`IMAGE_SUFFIXES` (any letter case), not
recursive, in natural name order: digit runs compare as numbers, so ``img2`` comes before
``img10`` and zero-padded names sort as usual. ``evaluate``, ``experiment`` and
``bag-from-images`` all read folders through :func:`list_images`, so the same folder pairs
the same frames whichever path the data takes; :func:`load_frames` reads and preprocesses them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
import re

import cv2
import numpy as np

from ..core.preprocess import preprocess, PreprocessOptions

#: File suffixes taken as images (the formats OpenCV reads on every platform).
IMAGE_SUFFIXES = ('.png', '.jpg', '.jpeg', '.bmp', '.tif', '.tiff', '.pgm', '.ppm')


class ImageFolderError(ValueError):
    """An image folder, image file or ground-truth file that cannot be read."""


def natural_key(name: str) -> list:
    """Sort key of a file name: digit runs as numbers, the rest case-folded."""
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r'(\d+)', name)]


def list_images(folder) -> list[Path]:
    """
    Return the image files of ``folder`` in natural name order.

    Raises ImageFolderError if there are none.
    """
    folder = Path(folder)
    if not folder.exists():
        raise ImageFolderError(f'{folder}: no such folder')
    if not folder.is_dir():
        raise ImageFolderError(f'{folder}: not a folder (a file)')
    files = [p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()]
    if not files:
        raise ImageFolderError(f'{folder}: no images ({", ".join(IMAGE_SUFFIXES)})')
    return sorted(files, key=lambda p: natural_key(p.name))


#: PNG's last chunk (length 0, type IEND, its CRC): a PNG without it was cut short.
_PNG_END = b'IEND\xaeB`\x82'


def incomplete_reason(data: bytes) -> str | None:
    """
    Why ``data`` (a whole file) is a JPEG or PNG cut short, or None.

    OpenCV decodes a JPEG that lacks its end with a warning and grey rows where the data is
    missing, so the end is checked here: a JPEG's end-of-image marker (FFD9) must follow its
    last start-of-scan (FFDA; neither pair can occur inside entropy-coded data), a PNG must hold
    its IEND chunk. Other formats: OpenCV refuses them when short.
    """
    if data[:3] == b'\xff\xd8\xff':
        scan = data.rfind(b'\xff\xda')
        if scan < 0 or data.rfind(b'\xff\xd9') < scan:
            return 'JPEG cut short (no end-of-image marker after its image data)'
    elif data[:8] == b'\x89PNG\r\n\x1a\n' and _PNG_END not in data[-4096:]:
        return 'PNG cut short (no IEND chunk)'
    return None


def read_image(path) -> np.ndarray:
    """
    Read one image as uint8/uint16: greyscale (H, W), or RGB (H, W, 3) in that channel order.

    An alpha channel is dropped. Raises ImageFolderError naming the file when it cannot be read,
    is not an image, or is a JPEG/PNG cut short (:func:`incomplete_reason`).
    """
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise ImageFolderError(f'{path}: cannot read: {error.strerror or error}') from None
    reason = incomplete_reason(data)
    if reason:
        raise ImageFolderError(f'{path}: {reason}')
    previous = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(
        cv2.utils.logging.LOG_LEVEL_SILENT
    )  # a bad file: our one line only
    try:
        image = (
            cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
            if data
            else None
        )
    finally:
        cv2.utils.logging.setLogLevel(previous)
    if image is None:
        raise ImageFolderError(f'{path}: not a readable image')
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[..., 0]
    if image.ndim == 3:
        image = cv2.cvtColor(
            image, cv2.COLOR_BGRA2RGB if image.shape[2] == 4 else cv2.COLOR_BGR2RGB
        )
    return np.ascontiguousarray(image)


def load_frames(
    images, *, options: PreprocessOptions, progress: Callable[[], object] | None = None
) -> np.ndarray:
    """
    Read and preprocess frames: (count, height, width) uint8.

    ``images``: a folder (its :func:`list_images`, in natural order) or a sequence of image paths.
    ``progress``: called after each frame.
    """
    files = (
        list_images(images)
        if not isinstance(images, Sequence) or isinstance(images, str)
        else list(images)
    )
    frames = np.empty((len(files), options.height, options.width), dtype=np.uint8)
    for k, path in enumerate(files):
        frames[k] = preprocess(read_image(path), options=options)
        if progress:
            progress()
    return frames
