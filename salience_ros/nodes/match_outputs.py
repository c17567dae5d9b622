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
What seqslam_node makes of an accepted match besides ``place_match``: a pose, an image, markers.

Template poses: with ``pose_topic`` set, every pose message (``pose_type``: PoseStamped, Odometry
or NavSatFix) is kept by stamp, and each stored template takes the pose nearest its frame's stamp
within ``pose_tolerance`` s (a pose that comes after its frame is paired when it comes). Poses go
into the saved map and come back with it.

``place_match/pose`` (``geometry_msgs/PoseWithCovarianceStamped``): for each accepted match whose
template has a pose, that pose in the frame it was recorded in, the query frame's stamp, and the
covariance of :mod:`salience_ros.core.place_poses` (``pose_sigma_floor`` its ``min_sigma_m``).

``place_match/image`` (``sensor_msgs/Image``, rgb8): the query frame and the matched template
side by side with the mask, :mod:`salience_ros.core.match_image`'s layout, the query's header;
drawn only while someone subscribes.

``place_match/markers`` (``visualization_msgs/MarkerArray``, latched), when some template has a
pose; at most once a second (steady clock), after a change. Every marker is in the frame of the
first template pose (``header.frame_id``; templates in other frames are left out), stamp of the
latest accepted query, lifetime forever, one id per namespace (each array replaces the last):

* ``trajectory`` id 0, LINE_STRIP: the templates' positions in template order (blue);
* ``matches`` id 0, LINE_LIST: per accepted match (the last MATCH_LINES) a segment from the
  query's position (its own pose by stamp, when known) to the matched template's; a query without
  a pose gets a vertical segment PIN_HEIGHT_M above the template instead (orange);
* ``match`` id 0, SPHERE: the latest matched template (green).
"""

from __future__ import annotations

from bisect import bisect_left
from collections import deque

from geometry_msgs.msg import Point, PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import Image, NavSatFix
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from .toolkit import LATCHED, RELIABLE, reliable, sensor_subscription, ThrottledWarnings
from ..core.match_image import match_image
from ..core.place_poses import (
    match_covariance,
    sequence_spread,
    sequence_templates,
    TemplatePoses,
    validate_pose,
)
from ..io.positions import LocalProjection, pose_of, PoseBuffer, stamp_ns

POSE_TYPES = {'pose': PoseStamped, 'odometry': Odometry, 'navsatfix': NavSatFix}
POSE_TOPIC = 'place_match/pose'
IMAGE_TOPIC = 'place_match/image'
MARKERS_TOPIC = 'place_match/markers'
MARKERS_PERIOD_S = 1.0
MATCH_LINES = 1000
PIN_HEIGHT_M = 2.0
LINE_WIDTH_M = 0.2
SPHERE_M = 1.0
#: Poses queued for the node (and templates waiting for their pose).
POSE_DEPTH = 1000
COLOURS = {'trajectory': (0.2, 0.4, 1.0), 'matches': (1.0, 0.55, 0.0), 'match': (0.1, 0.9, 0.2)}


def pose_message(
    stamp, pose: np.ndarray, frame_id: str, covariance: np.ndarray
) -> PoseWithCovarianceStamped:
    """Build a PoseWithCovarianceStamped of ``pose`` (x, y, z, qx, qy, qz, qw) at ``stamp``."""
    message = PoseWithCovarianceStamped()
    message.header.stamp = stamp
    message.header.frame_id = frame_id
    position, orientation = message.pose.pose.position, message.pose.pose.orientation
    position.x, position.y, position.z = (float(v) for v in pose[:3])
    orientation.x, orientation.y, orientation.z, orientation.w = (float(v) for v in pose[3:])
    message.pose.covariance = [float(v) for v in np.asarray(covariance).ravel()]
    return message


def rgb8_message(image: np.ndarray, *, header) -> Image:
    """Build an rgb8 Image of ``image`` ((height, width, 3) uint8)."""
    message = Image()
    message.header = header
    message.height, message.width = image.shape[:2]
    message.encoding = 'rgb8'
    message.step = 3 * image.shape[1]
    message.data = np.ascontiguousarray(image, dtype=np.uint8).tobytes()
    return message


def _marker(namespace: str, kind: int, *, frame_id: str, stamp, scale: float) -> Marker:
    marker = Marker(ns=namespace, id=0, type=kind, action=Marker.ADD, frame_locked=False)
    marker.header.frame_id = frame_id
    marker.header.stamp = stamp
    marker.pose.orientation.w = 1.0
    marker.scale.x = marker.scale.y = marker.scale.z = scale
    marker.color = ColorRGBA(
        r=COLOURS[namespace][0], g=COLOURS[namespace][1], b=COLOURS[namespace][2], a=1.0
    )
    return marker


def _point(xyz) -> Point:
    return Point(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


def markers_message(
    positions: np.ndarray,
    lines: list[tuple[np.ndarray | None, int]],
    *,
    frame_id: str,
    stamp,
    latest: int | None,
) -> MarkerArray:
    """
    Build the module's MarkerArray from template ``positions`` ((count, 3), NaN rows unknown).

    ``lines``: (query position or None, matched template) per accepted match; ``latest``: the
    latest matched template (None: no sphere).
    """
    known = ~np.isnan(positions[:, 0])
    markers = []
    if known.sum() >= 2:
        trajectory = _marker(
            'trajectory', Marker.LINE_STRIP, frame_id=frame_id, stamp=stamp, scale=LINE_WIDTH_M
        )
        trajectory.points = [_point(p) for p in positions[known]]
        markers.append(trajectory)
    segments = _marker(
        'matches', Marker.LINE_LIST, frame_id=frame_id, stamp=stamp, scale=LINE_WIDTH_M / 2
    )
    for query, template in lines:
        if not known[template]:
            continue
        end = positions[template]
        start = end + (0.0, 0.0, PIN_HEIGHT_M) if query is None else query
        segments.points += [_point(start), _point(end)]
    if segments.points:
        markers.append(segments)
    if latest is not None and known[latest]:
        sphere = _marker('match', Marker.SPHERE, frame_id=frame_id, stamp=stamp, scale=SPHERE_M)
        sphere.pose.position = _point(positions[latest])
        markers.append(sphere)
    return MarkerArray(markers=markers)


class MatchOutputs:
    """seqslam_node's template poses, pose input and its place_match/pose, image and markers."""

    def __init__(self, node, settings: dict) -> None:
        self._node = node
        self._settings = settings
        self.poses = TemplatePoses()
        self.projection = LocalProjection()
        self._buffer = PoseBuffer(tolerance_ns=int(settings['pose_tolerance'] * 1e9))
        self._pending: deque[tuple[int, int]] = deque(
            maxlen=POSE_DEPTH
        )  # (template, stamp) without a pose
        self._lines: deque[tuple[int, int]] = deque(maxlen=MATCH_LINES)  # (query stamp, template)
        self._latest: tuple[object, int] | None = None  # (query stamp, template)
        self._unplaced: list[int] = []  # sorted query stamps drawn as pins when last published
        self._changed = False
        self.published = {'pose': 0, 'image': 0, 'markers': 0}
        self._bad_poses = ThrottledWarnings(node.get_logger())
        self._pose_publisher = node.create_publisher(
            PoseWithCovarianceStamped, POSE_TOPIC, RELIABLE
        )
        self._image_publisher = node.create_publisher(Image, IMAGE_TOPIC, reliable(1))
        self._markers_publisher = node.create_publisher(MarkerArray, MARKERS_TOPIC, LATCHED)
        if settings['pose_topic']:
            subscription = sensor_subscription(
                node,
                POSE_TYPES[settings['pose_type']],
                settings['pose_topic'],
                self._on_pose,
                depth=POSE_DEPTH,
            )
            node.get_logger().info(
                f'template poses: {subscription.topic_name} ({settings["pose_type"]}) -> '
                f'{self._pose_publisher.topic_name}, {self._markers_publisher.topic_name}'
            )
        node.create_timer(
            MARKERS_PERIOD_S, self._publish_markers, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

    @staticmethod
    def problem(changes: dict) -> str | None:
        """Return why ``changes`` to this part's parameters are refused, else None."""
        kind = changes.get('pose_type')
        if kind is not None and kind not in POSE_TYPES:
            return f'pose_type must be one of {", ".join(POSE_TYPES)}, got {kind!r}'
        return None

    # -- template poses ------------------------------------------------------
    def load(self, poses: np.ndarray | None, frame_ids, count: int, geo_origin) -> None:
        """Take a loaded map's poses (None: a map without poses, ``count`` templates)."""
        self.poses = TemplatePoses(
            np.full((count, 7), np.nan) if poses is None else poses,
            [''] * count if poses is None else frame_ids,
        )
        if geo_origin is not None:
            self.projection.origin = tuple(geo_origin)
        self._changed = bool(self.poses.known.any())

    def stored(self, stamp: int) -> None:
        """Record the pose of the template just stored from a frame stamped ``stamp`` (ns)."""
        index = self.poses.append()
        if self._settings['pose_topic'] and not self._pair(index, stamp):
            self._pending.append((index, stamp))

    def _pair(self, index: int, stamp: int) -> bool:
        found = self._buffer.lookup_pose(stamp)
        if found is None:
            return False
        self.poses.set(index, *found)
        self._changed = True
        return True

    def _on_pose(self, message) -> None:
        try:
            pose, frame_id = pose_of(message, self.projection)
            validate_pose(pose)
        except ValueError as error:
            self._bad_poses.warn(
                'pose',
                lambda count, error=error: f'skipped pose message ({count} so far): {error}',
            )
            return
        stamp = stamp_ns(message.header)
        self._buffer.add_pose(stamp, pose, frame_id)
        newest, tolerance = self._buffer.newest, self._buffer.tolerance_ns
        k = bisect_left(self._unplaced, stamp - tolerance)
        if k < len(self._unplaced) and self._unplaced[k] <= stamp + tolerance:
            self._changed = True  # a query's pose came after its match: draw its segment
        waiting = [
            (i, s) for i, s in self._pending if not self._pair(i, s) and s + tolerance >= newest
        ]
        self._pending = deque(waiting, maxlen=POSE_DEPTH)

    # -- an accepted match -----------------------------------------------------
    def matched(self, header, frame: np.ndarray, match, matcher) -> None:
        """Publish what an accepted ``match`` of ``frame`` (its message ``header``) gives."""
        if self._image_publisher.get_subscription_count() > 0:
            image = match_image(
                frame, matcher.template(match.template_index), grid=matcher.grid, mask=matcher.mask
            )
            self._image_publisher.publish(rgb8_message(image, header=header))
            self.published['image'] += 1
        self._lines.append((stamp_ns(header), match.template_index))
        self._latest = (header.stamp, match.template_index)
        self._changed = True
        found = self.poses.pose(match.template_index)
        if found is None:
            return
        pose, frame_id = found
        path = sequence_templates(match.template_index, velocity=match.velocity, frames=match.ds)
        along = [self.poses.pose(int(i)) for i in path]
        spread = sequence_spread([p[0][:3] if p is not None else (np.nan,) * 3 for p in along])
        covariance = match_covariance(
            score=match.score, spread=spread, min_sigma_m=self._settings['pose_sigma_floor']
        )
        self._pose_publisher.publish(pose_message(header.stamp, pose, frame_id, covariance))
        self.published['pose'] += 1

    def _publish_markers(self) -> None:
        known = self.poses.known
        if not self._changed or not known.any():
            return
        self._changed = False
        frame_ids = self.poses.frame_ids()
        frame_id = frame_ids[int(np.argmax(known))]
        positions = self.poses.poses()[:, :3]
        positions[np.array([f != frame_id for f in frame_ids], dtype=bool)] = np.nan
        lines, self._unplaced = [], []
        for query_stamp, template in self._lines:
            query = self._buffer.lookup_pose(query_stamp)
            lines.append(
                (query[0][:3] if query is not None and query[1] == frame_id else None, template)
            )
            if query is None:
                self._unplaced.append(query_stamp)
        self._unplaced.sort()
        stamp, latest = self._latest if self._latest is not None else (Header().stamp, None)
        self._markers_publisher.publish(
            markers_message(positions, lines, frame_id=frame_id, stamp=stamp, latest=latest)
        )
        self.published['markers'] += 1
