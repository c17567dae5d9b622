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
Two graphs on one domain, one in /robot1, over DDS: relative names, sensor QoS, /diagnostics.

One set of processes for every assertion (cheap): in ``/`` a camera (frames from this test), a
seqslam node and a learner (ground truth from a best-effort publisher); in ``/robot1`` a camera,
a seqslam node and a replay of a six-frame bag. Each seqslam answers only its own graph's frames;
every node's status on /diagnostics carries the documented keys; the camera's status turns ERROR
when its images stop.
"""

from __future__ import annotations

import sys

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PoseStamped
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from salience_ros.io.bags import open_bag
from salience_ros.io.image_messages import mono8_message
from sensor_msgs.msg import Image
from std_msgs.msg import Header
from support.ros import Probe
from support.run_bags import demo_slice

pytestmark = pytest.mark.ros
BEST_EFFORT = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
SEQSLAM = ('-p', 'ds:=2', '-p', 'reference_frames:=3', '-p', 'input_timeout:=0.0')
#: The keys every node's status has (NodeDiagnostics), and each node's own.
COMMON = {
    'frames_in',
    'frames_out',
    'skipped',
    'skipped_last_period',
    'latency_ms',
    'seconds_since_input',
}
OWN = {
    'camera_node': {'frame_size', 'input', 'output'},
    'seqslam_node': {'templates', 'queries', 'accepted', 'mask', 'mask_source', 'ms_per_query'},
    'learner_node': {'state', 'ground_truth_in', 'frames_without_ground_truth', 'pushes'},
    'replay_node': {
        'state',
        'messages_published',
        'messages_total',
        'progress_percent',
        'bag_time_s',
    },
}


def _node(processes, ros_env, module, *extra, name, ready='ready:'):
    return processes.start(
        [
            sys.executable,
            '-m',
            f'salience_ros.nodes.{module}',
            '--ros-args',
            '--params-file',
            f'config/{module}.yaml',
            *extra,
        ],
        env=ros_env,
        ready=ready,
        timeout=60,
        name=name,
    )


def _latest(statuses: list[DiagnosticArray], name: str) -> dict | None:
    found = None
    for array in statuses:
        for status in array.status:
            if status.name == name:
                found = {
                    'level': status.level,
                    'message': status.message,
                    'hardware_id': status.hardware_id,
                    **{kv.key: kv.value for kv in status.values},
                }
    return found


def test_two_graphs_in_namespaces_qos_and_diagnostics(rclpy_context, ros_env, processes, tmp_path):
    bag = demo_slice(tmp_path / 'six', 0, 6, poses=False)
    ns = ('-r', '__ns:=/robot1')
    camera = _node(processes, ros_env, 'camera_node', '-p', 'input_timeout:=1.0', name='camera')
    robot_camera = _node(
        processes,
        ros_env,
        'camera_node',
        *ns,
        '-p',
        'input_topic:=camera/image_raw',
        name='robot1_camera',
    )
    seqslam = _node(processes, ros_env, 'seqslam_node', *SEQSLAM, name='seqslam')
    robot_seqslam = _node(processes, ros_env, 'seqslam_node', *ns, *SEQSLAM, name='robot1_seqslam')
    learner = _node(
        processes,
        ros_env,
        'learner_node',
        '-p',
        'update_period:=0.0',
        '-p',
        'training_rate:=0.0',
        name='learner',
    )
    # the logs name what the nodes resolved
    assert 'ready: /image_raw (Image, best effort, depth 100) -> /salience/frame' in camera.output
    assert (
        'ready: /robot1/camera/image_raw (Image, best effort, depth 100) -> '
        '/robot1/salience/frame' in robot_camera.output
    )
    assert 'ready: /salience/frame -> /place_match, /place_match/candidates' in seqslam.output
    assert (
        'ready: /robot1/salience/frame -> /robot1/place_match, '
        '/robot1/place_match/candidates' in robot_seqslam.output
    )
    assert (
        '/salience/frame + /ground_truth/pose (pose, best effort, depth 1000) -> '
        'guarded mask of /seqslam_node' in learner.output
    )

    probe = Probe(rclpy_context)
    candidates = probe.record(PointStamped, '/place_match/candidates')
    robot_candidates = probe.record(PointStamped, '/robot1/place_match/candidates')
    statuses = probe.record(DiagnosticArray, '/diagnostics')
    images = probe.node.create_publisher(Image, '/image_raw', RELIABLE)
    truth = probe.node.create_publisher(PoseStamped, '/ground_truth/pose', BEST_EFFORT)
    probe.connected(images, '/salience/frame')
    assert probe.spin_until(lambda: truth.get_subscription_count() >= 1, 10)  # the learner's
    rng = np.random.default_rng(15)
    headers = [Header(frame_id='cam', stamp=Time(sec=50 + k)) for k in range(5)]
    for header in headers:
        image = rng.integers(0, 255, (32, 64), dtype=np.uint8)
        probe.publish_all(truth, [PoseStamped(header=header)])
        probe.publish_all(images, [mono8_message(Image, image, header=header)])

    replay = _node(
        processes,
        ros_env,
        'replay_node',
        *ns,
        '-p',
        f'bag_path:={bag}',
        '-p',
        'publish_clock:=false',
        '-p',
        'wait_for_subscribers:=20.0',
        name='replay',
        ready='opened bag',
    )
    assert replay.wait(timeout=30) == 0, replay.output
    assert 'publishing /camera/image_raw -> /robot1/camera/image_raw' in replay.output

    with open_bag(bag) as reader:
        bag_stamps = sorted({stamp for _, _, stamp, _ in reader.messages(['/camera/image_raw'])})
    assert probe.spin_until(lambda: len(candidates) >= 2 and len(robot_candidates) >= 3, 20)
    probe.spin_until(lambda: False, 0.5)  # nothing else comes

    def stamps(messages):
        return [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in messages]

    # each graph answers its own queries only (after 3 reference frames)
    assert stamps(candidates) == [h.stamp.sec * 10**9 for h in headers[3:]]
    assert stamps(robot_candidates) == bag_stamps[3:]

    names = [
        '/camera_node',
        '/seqslam_node',
        '/learner_node',
        '/robot1/camera_node',
        '/robot1/seqslam_node',
    ]
    # the six-frame replay may end before its /diagnostics publisher is discovered: its status is
    # checked when it came (the run test records every node's /diagnostics over a whole bag)
    if _latest(statuses, '/robot1/replay_node'):
        names.append('/robot1/replay_node')
    assert probe.spin_until(lambda: all(_latest(statuses, n) for n in names), 10), [
        n for n in names if not _latest(statuses, n)
    ]
    for name in names:
        status = _latest(statuses, name)
        assert status['hardware_id'] == '', name
        keys = COMMON | OWN[name.rsplit('/', 1)[1]]
        assert keys <= set(status), (name, keys - set(status))
    replayed = _latest(statuses, '/robot1/replay_node')
    if replayed:
        assert replayed['state'] == 'done' and replayed['messages_published'] == '6'
        assert replayed['messages_total'] == '6' and replayed['progress_percent'] == '100.0'
    # all six frames were matched (the candidates came): the 1 Hz status says so within a period
    assert probe.spin_until(
        lambda: _latest(statuses, '/robot1/seqslam_node')['frames_in'] == '6', 5
    ), _latest(statuses, '/robot1/seqslam_node')
    robot = _latest(statuses, '/robot1/seqslam_node')
    assert robot['queries'] == '3' and robot['templates'] == '3'
    assert robot['mask_source'] == 'mask' and robot['level'] == DiagnosticStatus.OK
    # the learner heard every pose of the best-effort publisher
    assert probe.spin_until(
        lambda: _latest(statuses, '/learner_node')['ground_truth_in'] == '5', 5
    )
    assert _latest(statuses, '/learner_node')['frames_in'] == '5'

    # the plain camera's images stopped more than input_timeout (1 s) ago: ERROR
    assert probe.spin_until(
        lambda: _latest(statuses, '/camera_node')['level'] == DiagnosticStatus.ERROR, 5
    )
    stopped = _latest(statuses, '/camera_node')
    assert stopped['message'].startswith('no images for') and stopped['frames_in'] == '5'
    # seconds since input are shown to 0.1 s: just past the timeout reads 1.0
    assert stopped['frames_out'] == '5' and float(stopped['seconds_since_input']) >= 1.0
    # with input_timeout 0 a stopped input is no error
    assert _latest(statuses, '/seqslam_node')['level'] != DiagnosticStatus.ERROR

    # the frame size is fixed while running (the maps hold frames of one size): refused, kept
    request = SetParameters.Request(
        parameters=[Parameter('frame_width', Parameter.Type.INTEGER, 48).to_parameter_msg()]
    )
    result = probe.call(SetParameters, '/robot1/camera_node/set_parameters', request).results[0]
    assert not result.successful and 'read-only' in result.reason.lower(), result.reason
    assert probe.spin_until(
        lambda: _latest(statuses, '/robot1/camera_node')['frame_size'] == '64x32', 3
    )
