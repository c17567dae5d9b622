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
Poses of the stored templates and the pose of a place match, with its covariance.

numpy, no ROS.

A pose is seven floats ``(x, y, z, qx, qy, qz, qw)``: a position in metres and a unit quaternion,
in the frame its source gave (a frame id kept beside it). A template whose pose is unknown has a
row of NaN and an empty frame id.

Covariance of a match's pose (:func:`match_covariance`), a 6 x 6 row-major matrix over
``(x, y, z, roll, pitch, yaw)`` as ``geometry_msgs/PoseWithCovariance`` orders it::

    spread  = mean distance (m) between consecutive known poses of the sequence's templates
    k       = 1 + 1 / max(score, SCORE_FLOOR)              (1 for score inf, 4.3 at score 0.3)
    sigma_p = k * max(spread, min_sigma_m)                 (m: x, y and z)
    sigma_a = k * angle_sigma_rad                          (rad: roll, pitch and yaw)
    covariance = diag(sigma_p², sigma_p², sigma_p², sigma_a², sigma_a², sigma_a²)

A template-level match places the robot only to about one template's spacing along the route
(the spread: how far the route moves per query frame over the matched sequence), and a weak
score (distinctiveness margin, higher is better) widens that.
"""

from __future__ import annotations

import math

import numpy as np

#: Scores below this count as this in the covariance (a score 0 match would give infinite spread).
SCORE_FLOOR = 0.01
#: Default rotational standard deviation (rad) of a match's orientation at score inf.
ANGLE_SIGMA_RAD = 0.1
UNKNOWN = np.full(7, np.nan)


def validate_pose(pose) -> np.ndarray:
    """Return ``pose`` as 7 float64; raise ValueError unless finite with a unit quaternion."""
    pose = np.asarray(pose, dtype=np.float64)
    if pose.shape != (7,):
        raise ValueError(f'a pose is 7 numbers (x, y, z, qx, qy, qz, qw), got shape {pose.shape}')
    if not np.all(np.isfinite(pose)):
        raise ValueError(f'pose is not finite: {pose.tolist()}')
    norm = float(np.linalg.norm(pose[3:]))
    if not abs(norm - 1.0) < 1e-3:
        raise ValueError(f'pose orientation is not a unit quaternion (norm {norm:.6f})')
    return pose


class TemplatePoses:
    """
    The pose of each stored template and its frame id, in template order.

    NaN rows where unknown.
    """

    def __init__(self, poses=None, frame_ids=()) -> None:
        poses = np.empty((0, 7)) if poses is None else np.array(poses, dtype=np.float64)
        if poses.ndim != 2 or poses.shape[1] != 7:
            raise ValueError(f'poses must be (count, 7), got shape {poses.shape}')
        frame_ids = [str(f) for f in frame_ids]
        if len(frame_ids) != poses.shape[0]:
            raise ValueError(f'{len(frame_ids)} frame ids for {poses.shape[0]} poses')
        known = ~np.all(np.isnan(poses), axis=1)
        self._rows: list[np.ndarray | None] = [
            validate_pose(row) if k else None for row, k in zip(poses, known)
        ]
        self._frames = [f if k else '' for f, k in zip(frame_ids, known)]

    @property
    def count(self) -> int:
        """Templates covered (known pose or not)."""
        return len(self._rows)

    @property
    def known(self) -> np.ndarray:
        """(count,) bool: which templates have a pose."""
        return np.array([row is not None for row in self._rows], dtype=bool)

    def poses(self) -> np.ndarray:
        """(count, 7) float64 poses, NaN rows where unknown (a copy)."""
        return np.array([UNKNOWN if row is None else row for row in self._rows]).reshape(-1, 7)

    def frame_ids(self) -> list[str]:
        """Each template's frame id ('' where its pose is unknown)."""
        return list(self._frames)

    def append(self) -> int:
        """Cover one more template, its pose unknown; return its index."""
        self._rows.append(None)
        self._frames.append('')
        return self.count - 1

    def set(self, index: int, pose, frame_id: str) -> None:  # noqa: A003
        """Record template ``index``'s pose (validated) in ``frame_id``."""
        if not 0 <= index < self.count:
            raise ValueError(f'template {index} outside 0..{self.count - 1}')
        self._rows[index] = validate_pose(pose)
        self._frames[index] = str(frame_id)

    def pose(self, index: int) -> tuple[np.ndarray, str] | None:
        """Template ``index``'s pose and frame id, or None when unknown."""
        if not 0 <= index < self.count:
            raise ValueError(f'template {index} outside 0..{self.count - 1}')
        row = self._rows[index]
        return None if row is None else (row.copy(), self._frames[index])


def sequence_templates(end: int, *, velocity: float, frames: int) -> np.ndarray:
    """
    Return the templates of a straight sequence path, newest first.

    The path ends at template ``end`` with slope ``velocity`` (templates per query frame) over
    ``frames`` query frames; indices before the first template are left out.
    """
    if end < 0 or frames < 1 or not math.isfinite(velocity):
        raise ValueError(
            f'need end >= 0, frames >= 1, a finite velocity; got {end}, {frames}, {velocity}'
        )
    back = np.rint(end - velocity * np.arange(frames)).astype(np.int64)
    return back[back >= 0]


def sequence_spread(positions) -> float:
    """Mean distance (m) between consecutive rows of ``positions`` ((n, 3), NaN rows left out)."""
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    positions = positions[~np.any(np.isnan(positions), axis=1)]
    if positions.shape[0] < 2:
        return 0.0
    return float(np.mean(np.linalg.norm(np.diff(positions, axis=0), axis=1)))


def match_covariance(
    *, score: float, spread: float, min_sigma_m: float, angle_sigma_rad: float = ANGLE_SIGMA_RAD
) -> np.ndarray:
    """Return the (6, 6) covariance of a match's pose; the formula is the module's."""
    if math.isnan(score) or score < 0:
        raise ValueError(f'score must be >= 0 (a full sequence), got {score}')
    if not (math.isfinite(spread) and spread >= 0):
        raise ValueError(f'spread must be a finite distance >= 0 m, got {spread}')
    if not (math.isfinite(min_sigma_m) and min_sigma_m > 0):
        raise ValueError(f'min_sigma_m must be finite and > 0 m, got {min_sigma_m}')
    if not (math.isfinite(angle_sigma_rad) and angle_sigma_rad > 0):
        raise ValueError(f'angle_sigma_rad must be finite and > 0, got {angle_sigma_rad}')
    k = 1.0 + 1.0 / max(score, SCORE_FLOOR)
    sigma_p = k * max(spread, min_sigma_m)
    sigma_a = k * angle_sigma_rad
    return np.diag([sigma_p**2] * 3 + [sigma_a**2] * 3)
