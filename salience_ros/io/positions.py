"""Ground-truth messages -> positions in metres, and pairing positions with frames by stamp."""
from __future__ import annotations

import math
from bisect import bisect_left, insort

import numpy as np

EARTH_RADIUS_M = 6_371_000.0


class LocalProjection:
    """Latitude/longitude (degrees) -> local east/north metres around the first fix (equirectangular)."""

    def __init__(self) -> None:
        self.origin: tuple[float, float] | None = None

    def __call__(self, latitude: float, longitude: float) -> tuple[float, float]:
        if not (math.isfinite(latitude) and math.isfinite(longitude)):
            raise ValueError(f"fix is not finite: latitude {latitude}, longitude {longitude}")
        if self.origin is None:
            self.origin = (latitude, longitude)
        lat0, lon0 = self.origin
        east = math.radians(longitude - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
        north = math.radians(latitude - lat0) * EARTH_RADIUS_M
        return east, north


def stamp_ns(header) -> int:
    """A message header's stamp in nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def position_of(message, projection: LocalProjection) -> tuple[float, float, float]:
    """x, y, z in metres of a PoseStamped, Odometry or NavSatFix message."""
    if hasattr(message, "latitude"):
        east, north = projection(message.latitude, message.longitude)
        return east, north, float(message.altitude) if math.isfinite(message.altitude) else 0.0
    pose = message.pose.pose if hasattr(message, "twist") else message.pose
    return float(pose.position.x), float(pose.position.y), float(pose.position.z)


class PositionBuffer:
    """Recent positions by stamp; a frame's position is the nearest one within a tolerance.

    Keeps at most ``capacity`` positions (the oldest stamps go first); stamps may arrive out of order.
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
        """The position nearest in stamp to ``stamp`` within the tolerance, else None."""
        k = bisect_left(self._stamps, stamp)
        near = [self._stamps[j] for j in (k - 1, k) if 0 <= j < len(self._stamps)]
        if not near:
            return None
        best = min(near, key=lambda s: abs(s - stamp))
        return self._positions[best] if abs(best - stamp) <= self.tolerance_ns else None
