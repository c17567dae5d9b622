"""Image folders and ground-truth files."""
from __future__ import annotations

import csv
from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm")


class ImageFolderError(ValueError):
    """An image folder or ground-truth file that cannot be read."""


def list_images(folder) -> list[Path]:
    """Image files of ``folder`` sorted by name; raises ImageFolderError if there are none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ImageFolderError(f"{folder}: not a folder")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
    if not files:
        raise ImageFolderError(f"{folder}: no images ({', '.join(IMAGE_SUFFIXES)})")
    return files


def read_image(path) -> np.ndarray:
    """Read one image as uint8/uint16, greyscale (H, W) or RGB (H, W, 3) channel order."""
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ImageFolderError(f"{path}: not a readable image")
    if image.ndim == 3:
        code = cv2.COLOR_BGRA2RGBA if image.shape[2] == 4 else cv2.COLOR_BGR2RGB
        image = cv2.cvtColor(image, code)
    return image


def read_ground_truth(path, *, queries: int) -> np.ndarray:
    """Read a CSV of ``query,reference`` index pairs (0-based, header optional).

    Returns the true reference index of each of ``queries`` query frames; -1 where
    the file names none (the query has no true match).
    """
    truth = np.full(queries, -1, dtype=np.int64)
    try:
        with open(path, newline="") as handle:
            for line_number, row in enumerate(csv.reader(handle), start=1):
                if not row or row[0].strip().startswith("#"):
                    continue
                try:
                    query, reference = int(row[0]), int(row[1])
                except (ValueError, IndexError):
                    if line_number == 1:
                        continue
                    raise ImageFolderError(f"{path}:{line_number}: expected 'query,reference' integers, got {row}")
                if not 0 <= query < queries:
                    raise ImageFolderError(f"{path}:{line_number}: query index {query} outside 0..{queries - 1}")
                truth[query] = reference
    except OSError as error:
        raise ImageFolderError(f"{path}: {error.strerror}") from error
    return truth
