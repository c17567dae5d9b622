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
SeqSLAM template maps on disk (``.npz``, no pickle), saved atomically.

Optional arrays (a map without them still loads, its poses unknown): ``poses`` ((count, 7)
float64 x, y, z, qx, qy, qz, qw; NaN rows where unknown), ``pose_frames`` ((count,) frame ids)
and ``geo_origin`` (latitude, longitude in degrees of the NavSatFix projection, when poses came
from fixes).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import zipfile

import numpy as np

from .files import write_atomically
from ..core.place_poses import TemplatePoses

FORMAT_VERSION = 1


class MapError(ValueError):
    """A map file that cannot be read or does not hold a valid map (the message names the file)."""


class MapNotFoundError(MapError):
    """No file at the map's path (a map not made yet)."""


@dataclass(frozen=True)
class TemplateMap:
    """
    Templates, their grid and their stamps (ns).

    Templates: (count, height, width) uint8 processed frames.
    """

    templates: np.ndarray
    rows: int
    cols: int
    stamps_ns: np.ndarray
    poses: np.ndarray | None = None
    pose_frames: tuple[str, ...] = ()
    geo_origin: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.templates.ndim != 3 or self.templates.dtype != np.uint8:
            raise MapError(
                f'templates must be (count, height, width) uint8, got {self.templates.shape} '
                f'{self.templates.dtype}'
            )
        if self.stamps_ns.shape != (self.templates.shape[0],):
            raise MapError(f'{self.stamps_ns.size} stamps for {self.templates.shape[0]} templates')
        if self.poses is not None:
            if self.poses.shape != (self.templates.shape[0], 7):
                raise MapError(
                    f'poses are {self.poses.shape}, expected ({self.templates.shape[0]}, 7)'
                )
            if len(self.pose_frames) != self.templates.shape[0]:
                raise MapError(
                    f'{len(self.pose_frames)} pose frames for {self.templates.shape[0]} templates'
                )


def _pose_arrays(template_map: TemplateMap) -> dict:
    if template_map.poses is None:
        return {}
    arrays = {
        'poses': template_map.poses.astype(np.float64),
        'pose_frames': np.array(template_map.pose_frames, dtype=np.str_).reshape(-1),
    }
    if template_map.geo_origin is not None:
        arrays['geo_origin'] = np.array(template_map.geo_origin, dtype=np.float64)
    return arrays


def _poses_of(archive) -> dict:
    if 'poses' not in archive.files:
        return {}
    origin = (
        tuple(float(v) for v in archive['geo_origin']) if 'geo_origin' in archive.files else None
    )
    TemplatePoses(archive['poses'], archive['pose_frames'])  # ValueError: not a map's poses
    return {
        'poses': archive['poses'].astype(np.float64),
        'pose_frames': tuple(str(f) for f in archive['pose_frames']),
        'geo_origin': origin,
    }


def save_map(path, template_map: TemplateMap) -> Path:
    """Write ``template_map`` to ``path`` atomically (temporary file, fsync, rename)."""

    def write(handle) -> None:
        np.savez(
            handle,
            version=np.int64(FORMAT_VERSION),
            templates=template_map.templates,
            grid=np.array([template_map.rows, template_map.cols], dtype=np.int64),
            stamps_ns=template_map.stamps_ns.astype(np.int64),
            **_pose_arrays(template_map),
        )

    return write_atomically(path, write)


def load_map(path) -> TemplateMap:
    """
    Read a map written by :func:`save_map`.

    Raise MapNotFoundError when there is no file, MapError with the reason when it is not a
    readable map.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            version = int(archive['version'])
            if version != FORMAT_VERSION:
                raise MapError(f'map format version {version}, expected {FORMAT_VERSION}')
            rows, cols = (int(v) for v in archive['grid'])
            return TemplateMap(
                archive['templates'], rows, cols, archive['stamps_ns'], **_poses_of(archive)
            )
    except MapError as error:
        raise MapError(f'{path}: {error}') from None
    except FileNotFoundError as error:
        raise MapNotFoundError(f'{path}: no such map file') from error
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as error:
        raise MapError(
            f'{path}: not a readable map file ({type(error).__name__}: {error})'
        ) from error
