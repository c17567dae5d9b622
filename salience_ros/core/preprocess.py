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
Image preprocessing for SeqSLAM: greyscale, crop, area resize, patch normalisation.

A processed frame is a small ``uint8`` image whose pixels are patch-normalised
intensities: ``128 + QUANTISATION_SCALE * z`` clipped to 0..255, where ``z`` is
the pixel's deviation from its patch mean in units of the patch standard
deviation. One stored byte a pixel keeps the template store compact.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

#: Grey levels per patch standard deviation in a processed frame (z = +-4 fits in uint8).
QUANTISATION_SCALE = 32.0
#: Grey level of a pixel exactly at its patch mean.
QUANTISATION_OFFSET = 128.0


def to_greyscale(image: np.ndarray) -> np.ndarray:
    """
    Return ``image`` as a 2-D ``float32`` greyscale array with values in 0..1.

    Accepts ``uint8`` or ``uint16`` arrays shaped (H, W), (H, W, 1), (H, W, 3)
    (RGB channel order) or (H, W, 4) (RGBA; alpha is ignored). Colour is
    weighted 0.299 R + 0.587 G + 0.114 B, rounded to the input's integer levels.
    """
    image = np.asarray(image)
    if image.dtype == np.uint8:
        scale = 1.0 / 255.0
    elif image.dtype == np.uint16:
        scale = 1.0 / 65535.0
    else:
        raise ValueError(f'image dtype must be uint8 or uint16, got {image.dtype}')
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim == 2:
        grey = image.astype(np.float32)
    elif image.ndim == 3 and image.shape[2] in (3, 4):
        # OpenCV's fixed-point BT.601 weights: exact for grey stored as equal channels.
        code = cv2.COLOR_RGB2GRAY if image.shape[2] == 3 else cv2.COLOR_RGBA2GRAY
        grey = cv2.cvtColor(np.ascontiguousarray(image), code).astype(np.float32)
    else:
        raise ValueError(
            f'image must be (H, W), (H, W, 1), (H, W, 3) or (H, W, 4), got shape {image.shape}'
        )
    if grey.shape[0] == 0 or grey.shape[1] == 0:
        raise ValueError(f'image is empty: shape {image.shape}')
    return grey * np.float32(scale)


def crop(image: np.ndarray, roi: tuple[int, int, int, int] | None) -> np.ndarray:
    """
    Cut the region of interest ``roi = (x, y, width, height)`` in pixels out of ``image``.

    ``None`` returns ``image`` unchanged. The region must lie inside the image.
    """
    if roi is None:
        return image
    if len(roi) != 4:
        raise ValueError(f'roi must be (x, y, width, height), got {roi!r}')
    x, y, w, h = (int(v) for v in roi)
    height, width = image.shape[:2]
    if w <= 0 or h <= 0 or x < 0 or y < 0 or x + w > width or y + h > height:
        raise ValueError(f'roi {roi!r} is not inside the {width}x{height} image')
    return image[y:y + h, x:x + w]


def resize_area(image: np.ndarray, *, width: int, height: int) -> np.ndarray:
    """Resize a 2-D float image to ``width`` x ``height`` pixels with area interpolation."""
    if width <= 0 or height <= 0:
        raise ValueError(f'target size must be positive, got {width}x{height}')
    if image.shape[1] == width and image.shape[0] == height:
        return image.astype(np.float32, copy=False)
    return cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)


def patch_normalise(image: np.ndarray, *, patch_side: int) -> np.ndarray:
    """
    Return the per-patch z-score of a 2-D float image (``float32``, same shape).

    The image is tiled with ``patch_side`` x ``patch_side`` patches (edge patches
    are smaller when the side does not divide the image). Each pixel becomes its
    deviation from the patch mean divided by the patch standard deviation;
    pixels of a patch with zero variance become 0, so the result has no NaN.
    """
    image = np.asarray(image, dtype=np.float32)
    if image.ndim != 2:
        raise ValueError(f'patch_normalise needs a 2-D image, got shape {image.shape}')
    if patch_side < 1:
        raise ValueError(f'patch_side must be >= 1, got {patch_side}')
    if not np.all(np.isfinite(image)):
        raise ValueError('image contains NaN or infinite values')
    height, width = image.shape
    rows = -(-height // patch_side)
    cols = -(-width // patch_side)
    padded_h, padded_w = rows * patch_side, cols * patch_side
    values = np.zeros((padded_h, padded_w), dtype=np.float64)
    weight = np.zeros((padded_h, padded_w), dtype=np.float64)
    values[:height, :width] = image
    weight[:height, :width] = 1.0
    tiles = values.reshape(rows, patch_side, cols, patch_side)
    tile_weight = weight.reshape(rows, patch_side, cols, patch_side)
    count = tile_weight.sum(axis=(1, 3), keepdims=True)
    mean = tiles.sum(axis=(1, 3), keepdims=True) / count
    centred = (tiles - mean) * tile_weight
    std = np.sqrt((centred**2).sum(axis=(1, 3), keepdims=True) / count)
    flat = std <= 1e-6 * max(1.0, float(np.abs(mean).max()))
    z = np.where(flat, 0.0, centred / np.where(flat, 1.0, std))
    return z.reshape(padded_h, padded_w)[:height, :width].astype(np.float32)


def quantise(z: np.ndarray) -> np.ndarray:
    """Map patch z-scores to ``uint8`` grey levels (``128 + 32 z``, clipped to 0..255)."""
    return np.clip(np.rint(QUANTISATION_OFFSET + QUANTISATION_SCALE * z), 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class PreprocessOptions:
    """
    How a camera image becomes a SeqSLAM frame.

    ``width`` x ``height``: processed size in pixels (paper 48x16; OpenSeqSLAM 64x32).
    ``patch_side``: patch normalisation side in processed pixels (0 disables it).
    ``roi``: optional crop ``(x, y, width, height)`` in input pixels, applied first.
    """

    width: int = 64
    height: int = 32
    patch_side: int = 8
    roi: tuple[int, int, int, int] | None = None

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(f'processed size must be positive, got {self.width}x{self.height}')
        if self.patch_side < 0:
            raise ValueError(f'patch_side must be >= 0 (0 disables), got {self.patch_side}')
        if self.roi is not None and len(self.roi) != 4:
            raise ValueError(f'roi must be (x, y, width, height), got {self.roi!r}')


def preprocess(
    image: np.ndarray, *, options: PreprocessOptions = PreprocessOptions()
) -> np.ndarray:
    """
    Turn a camera image into a processed SeqSLAM frame (``uint8``, height x width).

    Greyscale, crop to ``options.roi``, area resize, patch normalisation, quantisation.
    With ``patch_side == 0`` the frame is the resized grey image scaled to 0..255.
    """
    grey = crop(to_greyscale(image), options.roi)
    small = resize_area(grey, width=options.width, height=options.height)
    if options.patch_side == 0:
        return np.clip(np.rint(small * 255.0), 0, 255).astype(np.uint8)
    return quantise(patch_normalise(small, patch_side=options.patch_side))
