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

import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from salience_ros.io.positions import LocalProjection, position_of, PositionBuffer
from sensor_msgs.msg import NavSatFix


def test_buffer_pairs_the_nearest_stamp_within_tolerance_out_of_order():
    buffer = PositionBuffer(tolerance_ns=50, capacity=3)
    for stamp, x in ((300, 3.0), (100, 1.0), (200, 2.0)):
        buffer.add(stamp, (x, 0.0, 0.0))
    assert buffer.lookup(190)[0] == 2.0 and buffer.lookup(260)[0] == 3.0
    assert buffer.lookup(420) is None and buffer.newest == 300
    buffer.add(400, (4.0, 0.0, 0.0))  # capacity 3: the oldest stamp (100) goes
    assert buffer.lookup(100) is None and buffer.lookup(399)[0] == 4.0


def test_positions_of_each_ground_truth_type_in_metres():
    projection = LocalProjection()
    pose = PoseStamped()
    pose.pose.position.x, pose.pose.position.y = 1.5, -2.0
    odometry = Odometry()
    odometry.pose.pose.position.x = 7.0
    assert position_of(pose, projection)[:2] == (1.5, -2.0)
    assert position_of(odometry, projection)[0] == 7.0
    origin = NavSatFix(latitude=60.0, longitude=10.0, altitude=5.0)
    north = NavSatFix(latitude=60.001, longitude=10.0, altitude=5.0)
    east = NavSatFix(latitude=60.0, longitude=10.002, altitude=5.0)
    assert position_of(origin, projection)[:2] == (0.0, 0.0)
    assert position_of(north, projection)[1] == pytest.approx(111.19, abs=0.05)
    assert position_of(east, projection)[0] == pytest.approx(
        2 * 111.19 * math.cos(math.radians(60)), abs=0.05
    )
    with pytest.raises(ValueError, match='not finite'):
        position_of(NavSatFix(latitude=float('nan'), longitude=0.0), projection)
    assert np.isfinite(
        position_of(NavSatFix(latitude=60.0, longitude=10.0, altitude=float('nan')), projection)[2]
    )


def test_pose_buffer_keeps_each_pose_with_its_frame():
    from salience_ros.io.positions import PoseBuffer

    buffer = PoseBuffer(tolerance_ns=10, capacity=3)
    for k in range(5):
        buffer.add_pose(100 * k, [k, 0, 0, 0, 0, 0, 1], f'frame{k}')
    assert buffer.lookup_pose(105) is None  # evicted: the capacity keeps the newest 3
    pose, frame = buffer.lookup_pose(298)
    assert pose[0] == 3 and frame == 'frame3'
    assert buffer.lookup_pose(350) is None  # beyond the tolerance


def test_saved_map_keeps_poses_and_an_old_map_without_them_loads(tmp_path):
    import numpy as np
    from salience_ros.io.maps import load_map, save_map, TemplateMap

    templates = np.zeros((2, 4, 6), dtype=np.uint8)
    poses = np.array([[1, 2, 3, 0, 0, 0, 1], [np.nan] * 7])
    save_map(
        tmp_path / 'new.npz',
        TemplateMap(
            templates,
            1,
            2,
            np.array([5, 6]),
            poses=poses,
            pose_frames=('map', ''),
            geo_origin=(52.0, 4.5),
        ),
    )
    loaded = load_map(tmp_path / 'new.npz')
    assert np.array_equal(loaded.poses, poses, equal_nan=True)
    assert loaded.pose_frames == ('map', '') and loaded.geo_origin == (52.0, 4.5)
    np.savez(
        tmp_path / 'old.npz',
        version=np.int64(1),
        templates=templates,
        grid=np.array([1, 2]),
        stamps_ns=np.array([5, 6]),
    )
    old = load_map(tmp_path / 'old.npz')
    assert old.poses is None and old.templates.shape == (2, 4, 6)
