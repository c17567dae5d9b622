"""Image folders: which files are frames, in which order, and how one is read.

A folder's frames are its files with one of :data:`IMAGE_SUFFIXES` (any letter case), not
recursive, in natural name order: digit runs compare as numbers, so ``img2`` comes before
``img10`` and zero-padded names sort as usual. ``evaluate``, ``experiment`` and
``bag-from-images`` all read folders through :func:`list_images`, so the same folder pairs
the same frames whichever path the data takes; :func:`load_frames` reads and preprocesses them.
"""
from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from pathlib import Path

import cv2
import numpy as np

from ..core.preprocess import PreprocessOptions, preprocess

#: File suffixes taken as images (the formats OpenCV reads on every platform).
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm")


class ImageFolderError(ValueError):
    """An image folder, image file or ground-truth file that cannot be read."""


def natural_key(name: str) -> list:
    """Sort key of a file name: digit runs as numbers, the rest case-folded."""
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r"(\d+)", name)]


def list_images(folder) -> list[Path]:
    """Image files of ``folder`` in natural name order; raises ImageFolderError if there are none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ImageFolderError(f"{folder}: not a folder")
    files = [p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()]
    if not files:
        raise ImageFolderError(f"{folder}: no images ({', '.join(IMAGE_SUFFIXES)})")
    return sorted(files, key=lambda p: natural_key(p.name))


def read_image(path) -> np.ndarray:
    """Read one image as uint8/uint16: greyscale (H, W), or RGB (H, W, 3) in that channel order.

    An alpha channel is dropped. Raises ImageFolderError when the file is not a readable image.
    """
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ImageFolderError(f"{path}: not a readable image")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[..., 0]
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2RGB if image.shape[2] == 4 else cv2.COLOR_BGR2RGB)
    return np.ascontiguousarray(image)


def load_frames(images, *, options: PreprocessOptions, progress: Callable[[], object] | None = None) -> np.ndarray:
    """Read and preprocess frames: (count, height, width) uint8.

    ``images``: a folder (its :func:`list_images`, in natural order) or a sequence of image paths.
    ``progress``: called after each frame.
    """
    files = list_images(images) if not isinstance(images, Sequence) or isinstance(images, str) else list(images)
    frames = np.empty((len(files), options.height, options.width), dtype=np.uint8)
    for k, path in enumerate(files):
        frames[k] = preprocess(read_image(path), options=options)
        if progress:
            progress()
    return frames
