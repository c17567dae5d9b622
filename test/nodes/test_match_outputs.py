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
seqslam_node's template poses and place_match outputs over DDS.

place_match/pose, place_match/image and place_match/markers.

One node process (a 40-place route, ds 5), this test process as camera, pose source and viewer:
template poses come before their frame for half the route and after it for the rest (both are
paired by stamp); one template has no pose. Then the saved map is loaded by a second node
without a pose topic, which still publishes the templates' poses.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, PoseStamped, PoseWithCovarianceStamped
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from salience_ros.core.match_image import GAP_PX
from salience_ros.io.image_messages import mono8_message
from salience_ros.io.maps import load_map
from sensor_msgs.msg import Image
from std_msgs.msg import Header
from std_srvs.srv import Trigger
from support.images import route_pair
from support.ros import Probe, RELIABLE
from support.seqslam_route import start_seqslam
from visualization_msgs.msg import Marker, MarkerArray

pytestmark = pytest.mark.ros
PLACES = 40
NO_POSE = 7  # the template sent without a pose
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def _template_pose(k: int) -> tuple[float, ...]:
    yaw = 0.1 * k
    return (3.0 * k, -1.0 * k, 0.5, 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def _query_position(k: int) -> tuple[float, float, float]:
    return (3.0 * k + 0.4, -1.0 * k, 0.5)


def _pose_message(sec: int, pose) -> PoseStamped:
    message = PoseStamped(header=Header(frame_id='map', stamp=Time(sec=sec, nanosec=7)))
    p, q = message.pose.position, message.pose.orientation
    p.x, p.y, p.z = pose[:3]
    q.x, q.y, q.z, q.w = pose[3:] if len(pose) == 7 else (0.0, 0.0, 0.0, 1.0)
    return message


def _frame(image, sec: int) -> Image:
    return mono8_message(
        Image, image, header=Header(frame_id='cam', stamp=Time(sec=sec, nanosec=0))
    )


def _send(probe, frames, poses, images, *, first_sec: int, pose_of, pose_first) -> None:
    """Each image as a frame and, unless ``pose_of(k)`` is None, its pose (before or after it)."""
    for k, image in enumerate(images):
        frame = (frames, _frame(image, first_sec + k))
        pose = pose_of(k)
        messages = [frame]
        if pose is not None:
            stamped = (poses, _pose_message(first_sec + k, pose))
            messages = [stamped, frame] if pose_first(k) else [frame, stamped]
        for publisher, message in messages:
            probe.publish_all(publisher, [message])


def _pose_tuple(message: PoseWithCovarianceStamped) -> tuple[float, ...]:
    p, q = message.pose.pose.position, message.pose.pose.orientation
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w)


def _check_poses(probe, accepted, poses, *, floor: float) -> None:
    """
    Each accepted match with a template pose has its pose message.

    Same stamp, the template's pose.
    """
    probe.spin_until(lambda: False, 0.5)  # the last match and pose come after the last candidate
    expected = [a for a in accepted if int(a.point.x) != NO_POSE]
    assert len(expected) >= 0.8 * (PLACES - 5), f'only {len(expected)} accepted matches'
    assert len(poses) == len(expected)
    by_stamp = {(m.header.stamp.sec, m.header.stamp.nanosec): m for m in poses}
    straight = 0
    for match in expected:
        pose = by_stamp[(match.header.stamp.sec, match.header.stamp.nanosec)]
        assert pose.header.frame_id == 'map'
        assert _pose_tuple(pose) == pytest.approx(_template_pose(int(match.point.x)))
        k = 1 + 1 / max(match.point.y, 0.01)
        diagonal = np.diag(np.reshape(pose.pose.covariance, (6, 6)))
        assert np.count_nonzero(np.reshape(pose.pose.covariance, (6, 6))) == 6
        assert diagonal[:3] == pytest.approx([diagonal[0]] * 3) and diagonal[3:] == pytest.approx(
            [(k * 0.1) ** 2] * 3
        )
        sigma = math.sqrt(diagonal[0]) / k
        assert sigma >= floor - 1e-9
        straight += sigma == pytest.approx(math.sqrt(10.0))  # one template step along the route
    assert straight >= 0.8 * len(expected)


def test_template_poses_give_match_poses_image_and_markers_and_survive_the_map(
    rclpy_context, ros_env, processes, tmp_path
):
    map_path = tmp_path / 'map.npz'
    first = start_seqslam(
        processes,
        ros_env,
        '-p',
        f'reference_frames:={PLACES}',
        '-p',
        'pose_topic:=ground_truth/pose',
        '-p',
        f'map_path:={map_path}',
    )
    assert 'template poses: /ground_truth/pose (pose)' in first.output
    probe = Probe(rclpy_context)
    frames = probe.node.create_publisher(Image, '/salience/frame', RELIABLE)
    poses = probe.node.create_publisher(PoseStamped, '/ground_truth/pose', RELIABLE)
    accepted = probe.record(PointStamped, '/place_match')
    candidates = probe.record(PointStamped, '/place_match/candidates')
    match_poses = probe.record(PoseWithCovarianceStamped, '/place_match/pose')
    images = probe.record(Image, '/place_match/image')
    markers: list[MarkerArray] = []
    probe.node.create_subscription(MarkerArray, '/place_match/markers', markers.append, LATCHED)
    probe.connected(frames, '/place_match/image')
    assert probe.spin_until(lambda: poses.get_subscription_count() >= 1, 10.0)
    templates, queries = route_pair(PLACES, seed=91)
    _send(
        probe,
        frames,
        poses,
        templates,
        first_sec=1000,
        pose_of=lambda k: None if k == NO_POSE else _template_pose(k),
        pose_first=lambda k: k < PLACES // 2,
    )
    _send(
        probe,
        frames,
        poses,
        queries,
        first_sec=2000,
        pose_of=_query_position,
        pose_first=lambda k: False,
    )
    assert probe.spin_until(lambda: len(candidates) == PLACES, 30.0), first.output

    _check_poses(probe, accepted, match_poses, floor=0.5)

    assert images, 'no place_match/image while subscribed'
    image = images[-1]
    assert (image.encoding, image.height, image.width, image.step) == ('rgb8', 128, 516, 516 * 3)
    assert 516 == 2 * 64 * 4 + GAP_PX
    assert (image.header.stamp.sec, image.header.frame_id) == (
        accepted[-1].header.stamp.sec,
        'cam',
    )

    with_pose = [a for a in accepted if int(a.point.x) != NO_POSE]

    def matches_marker(array):
        found = [m for m in array.markers if m.ns == 'matches']
        return found[0] if found else None

    expected = []
    for match in with_pose:
        query, template = int(match.point.z), int(match.point.x)
        expected += [_query_position(query), _template_pose(template)[:3]]

    def drawn(array):
        found = matches_marker(array)
        return [(p.x, p.y, p.z) for p in found.points] if found is not None else []

    # A query's pose comes after its frame here: its segment is a pin until the pose arrives,
    # and the markers are drawn again then.
    def settled():
        points = drawn(markers[-1]) if markers else []
        return len(points) == len(expected) and np.allclose(points, expected, atol=1e-6)

    assert probe.spin_until(settled, 5.0), (drawn(markers[-1]) if markers else None, expected)
    latest = {m.ns: m for m in markers[-1].markers}
    assert sorted(latest) == ['match', 'matches', 'trajectory']
    assert {(m.id, m.header.frame_id, m.action) for m in latest.values()} == {
        (0, 'map', Marker.ADD)
    }
    assert (latest['trajectory'].type, latest['matches'].type, latest['match'].type) == (
        Marker.LINE_STRIP,
        Marker.LINE_LIST,
        Marker.SPHERE,
    )
    trajectory = [(p.x, p.y, p.z) for p in latest['trajectory'].points]
    assert trajectory == [_template_pose(k)[:3] for k in range(PLACES) if k != NO_POSE]
    segments = latest['matches'].points
    for match, start, end in zip(with_pose, segments[0::2], segments[1::2]):
        query, template = int(match.point.z), int(match.point.x)
        assert (start.x, start.y, start.z) == pytest.approx(_query_position(query))
        assert (end.x, end.y, end.z) == pytest.approx(_template_pose(template)[:3])

    response = probe.call(Trigger, '/seqslam_node/save_map', Trigger.Request())
    assert response.success, response.message
    saved = load_map(map_path)
    assert saved.pose_frames == tuple('' if k == NO_POSE else 'map' for k in range(PLACES))
    assert np.isnan(saved.poses[NO_POSE]).all()
    assert np.delete(saved.poses, NO_POSE, axis=0) == pytest.approx(
        np.array([_template_pose(k) for k in range(PLACES) if k != NO_POSE])
    )

    assert first.stop() == 0
    start_seqslam(
        processes, ros_env, '-p', f'map_path:={map_path}'
    )  # no pose topic: the map's poses
    accepted.clear(), candidates.clear(), match_poses.clear()
    probe.connected(frames, '/place_match/pose')
    probe.publish_all(frames, [_frame(q, 3000 + k) for k, q in enumerate(queries)])
    assert probe.spin_until(lambda: len(candidates) == PLACES, 30.0)
    _check_poses(probe, accepted, match_poses, floor=0.5)
