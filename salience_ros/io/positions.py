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

"""Ground-truth messages -> positions in metres, and pairing positions with frames by stamp."""

from __future__ import annotations

from bisect import bisect_left, insort
import math

import numpy as np

EARTH_RADIUS_M = 6_371_000.0


class LocalProjection:
    """
    Latitude/longitude (degrees) -> local east/north metres around the first fix.

    Equirectangular.
    """

    def __init__(self) -> None:
        self.origin: tuple[float, float] | None = None

    def __call__(self, latitude: float, longitude: float) -> tuple[float, float]:
        if not (math.isfinite(latitude) and math.isfinite(longitude)):
            raise ValueError(f'fix is not finite: latitude {latitude}, longitude {longitude}')
        if self.origin is None:
            self.origin = (latitude, longitude)
        lat0, lon0 = self.origin
        east = math.radians(longitude - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
        north = math.radians(latitude - lat0) * EARTH_RADIUS_M
        return east, north


def stamp_ns(header) -> int:
    """Return a message header's stamp in nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def position_of(message, projection: LocalProjection) -> tuple[float, float, float]:
    """x, y, z in metres of a PoseStamped, Odometry or NavSatFix message."""
    if hasattr(message, 'latitude'):
        east, north = projection(message.latitude, message.longitude)
        return east, north, float(message.altitude) if math.isfinite(message.altitude) else 0.0
    pose = message.pose.pose if hasattr(message, 'twist') else message.pose
    return float(pose.position.x), float(pose.position.y), float(pose.position.z)


#: The frame of a pose made from a NavSatFix: east, north, up metres around the projection's
#: origin.
GEO_FRAME = 'local_enu'


def pose_of(message, projection: LocalProjection) -> tuple[np.ndarray, str]:
    """
    Return the pose (x, y, z, qx, qy, qz, qw) and frame id of a pose or fix message.

    PoseStamped, Odometry or NavSatFix.

    A NavSatFix gives its projected position in :data:`GEO_FRAME` and no rotation (0, 0, 0, 1).
    """
    if hasattr(message, 'latitude'):
        return np.array([*position_of(message, projection), 0.0, 0.0, 0.0, 1.0]), GEO_FRAME
    pose = message.pose.pose if hasattr(message, 'twist') else message.pose
    p, q = pose.position, pose.orientation
    return np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w], dtype=np.float64), str(
        message.header.frame_id
    )


class PositionBuffer:
    """
    Recent positions by stamp; a frame's position is the nearest one within a tolerance.

    Keeps at most ``capacity`` positions (the oldest stamps go first); stamps may arrive out of
    order.
    """

    def __init__(self, *, tolerance_ns: int, capacity: int = 10_000) -> None:
        self.tolerance_ns = int(tolerance_ns)
        self.capacity = int(capacity)
        self._stamps: list[int] = []
        self._positions: dict[int, np.ndarray] = {}

    def add(self, stamp: int, position) -> None:
        if stamp not in self._positions:
            insort(self._stamps, stamp)
        self._positions[stamp] = np.asarray(position, dtype=np.float64)
        while len(self._stamps) > self.capacity:
            del self._positions[self._stamps.pop(0)]

    @property
    def newest(self) -> int | None:
        return self._stamps[-1] if self._stamps else None

    def lookup(self, stamp: int) -> np.ndarray | None:
        """Return the position nearest in stamp to ``stamp`` within the tolerance, else None."""
        k = bisect_left(self._stamps, stamp)
        near = [self._stamps[j] for j in (k - 1, k) if 0 <= j < len(self._stamps)]
        if not near:
            return None
        best = min(near, key=lambda s: abs(s - stamp))
        return self._positions[best] if abs(best - stamp) <= self.tolerance_ns else None


class PoseBuffer(PositionBuffer):
    """A :class:`PositionBuffer` of poses that also keeps each pose's frame id."""

    def __init__(self, *, tolerance_ns: int, capacity: int = 10_000) -> None:
        super().__init__(tolerance_ns=tolerance_ns, capacity=capacity)
        self._frames: dict[int, str] = {}

    def add_pose(self, stamp: int, pose, frame_id: str) -> None:
        """Keep ``pose`` in ``frame_id`` at ``stamp`` (ns)."""
        self.add(stamp, pose)
        self._frames[stamp] = frame_id
        if len(self._frames) > 2 * self.capacity:  # the evicted poses' frames, now and then
            self._frames = {s: self._frames[s] for s in self._stamps}

    def lookup_pose(self, stamp: int) -> tuple[np.ndarray, str] | None:
        """Return the pose nearest in stamp within the tolerance and its frame id, else None."""
        k = bisect_left(self._stamps, stamp)
        near = [self._stamps[j] for j in (k - 1, k) if 0 <= j < len(self._stamps)]
        if not near:
            return None
        best = min(near, key=lambda s: abs(s - stamp))
        if abs(best - stamp) > self.tolerance_ns:
            return None
        return self._positions[best], self._frames[best]
