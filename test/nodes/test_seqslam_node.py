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
seqslam_node over DDS: real node processes, this test process as camera and observer.

Frames in and candidates out, masks over set_parameters, sim time, map mode, maps saved, loaded
and refused; then broken input while frames flow and SIGKILL mid-run (a 30-place route from
``support.seqslam_route``).

Every process runs with its own ROS_DOMAIN_ID and the project's localhost Fast DDS profile
(FASTRTPS_DEFAULT_PROFILES_FILE, ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT) from conftest.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import SeqSLAMMatcher, SeqSLAMOptions
from salience_ros.io.image_messages import mono8_message
from sensor_msgs.msg import Image
from std_msgs.msg import Float32MultiArray, Header
from std_srvs.srv import Trigger
from support.images import place_images, processed, revisit, route_pair
from support.ros import Probe
from support.seqslam_route import start_seqslam

pytestmark = pytest.mark.ros
RELIABLE = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
PLACES = 40
DS = 5


class GraphProbe(Probe):
    """Publishes frames on ``frame_topic``; records candidates and the published mask."""

    def __init__(self, context, frame_topic: str):
        super().__init__(context)
        self.frames = self.node.create_publisher(Image, frame_topic, RELIABLE)
        self.candidates = self.record(PointStamped, '/place_match/candidates')
        self.masks: list[list[float]] = []
        self.node.create_subscription(
            Float32MultiArray, '/salience/mask', lambda m: self.masks.append(list(m.data)), LATCHED
        )

    def wait_connected(self) -> None:
        self.connected(self.frames, '/place_match/candidates')

    def send(self, images, *, first_stamp: int) -> list[Header]:
        headers = [
            Header(frame_id='cam_test', stamp=Time(sec=1000 + first_stamp + k, nanosec=12345))
            for k in range(len(images))
        ]
        self.publish_all(
            self.frames,
            [mono8_message(Image, image, header=h) for image, h in zip(images, headers)],
        )
        return headers

    def set_parameter(self, node_name: str, parameter: Parameter):
        request = SetParameters.Request(parameters=[parameter.to_parameter_msg()])
        return self.call(SetParameters, f'/{node_name}/set_parameters', request).results[0]


def _seqslam(processes, ros_env, *extra):
    return start_seqslam(processes, ros_env, '-p', f'reference_frames:={PLACES}', *extra)


def _route():
    return route_pair(PLACES, seed=61)


def test_frames_in_matches_out_with_the_query_stamps(rclpy_context, ros_env, processes):
    camera = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.camera_node',
            '--ros-args',
            '--params-file',
            'config/camera_node.yaml',
            '-p',
            'input_depth:=200',
        ],
        env=ros_env,
        ready='ready:',
        timeout=60,
        name='camera',
    )
    _seqslam(processes, ros_env)
    probe = GraphProbe(rclpy_context, '/image_raw')
    probe.wait_connected()
    places = place_images(PLACES, seed=63, height=128, width=256)
    probe.send(places, first_stamp=0)
    query_headers = probe.send(revisit(places, seed=64), first_stamp=PLACES)
    assert probe.spin_until(lambda: len(probe.candidates) == PLACES, 30.0), camera.output
    stamps = [(c.header.stamp.sec, c.header.stamp.nanosec) for c in probe.candidates]
    assert stamps == [(h.stamp.sec, h.stamp.nanosec) for h in query_headers]
    assert {c.header.frame_id for c in probe.candidates} == {'cam_test'}
    assert [int(c.point.z) for c in probe.candidates] == list(range(PLACES))
    found = np.array([int(c.point.x) for c in probe.candidates])
    assert np.mean(found == np.arange(PLACES)) > 0.9


def _expected_after_mask_change(templates, queries, before, after, change_at):
    matcher = SeqSLAMMatcher(RegionGrid(32, 64), options=SeqSLAMOptions(ds=DS), mask=before)
    matcher.load_templates(templates)
    results = []
    for k, q in enumerate(queries):
        if k == change_at:
            matcher.set_mask(after)
        results.append(matcher.match(q))
    return results


def test_mask_change_over_set_parameters_takes_effect_on_the_next_frame(
    rclpy_context, ros_env, processes
):
    _seqslam(processes, ros_env)
    probe = GraphProbe(rclpy_context, '/salience/frame')
    probe.wait_connected()
    templates, queries = _route()
    assert probe.spin_until(lambda: probe.masks and probe.masks[-1] == [1.0] * 18)
    probe.send(templates, first_stamp=0)
    probe.send(queries[:10], first_stamp=100)
    assert probe.spin_until(lambda: len(probe.candidates) == 10)

    top_row = [1.0] * 6 + [0.0] * 12
    result = probe.set_parameter(
        'seqslam_node', Parameter('mask', Parameter.Type.DOUBLE_ARRAY, top_row)
    )
    assert result.successful, result.reason
    assert probe.spin_until(lambda: probe.masks[-1] == top_row)
    probe.send(queries[10:], first_stamp=110)
    assert probe.spin_until(lambda: len(probe.candidates) == PLACES)

    expected = _expected_after_mask_change(templates, queries, np.ones(18), np.array(top_row), 10)
    got = [(int(c.point.x), c.point.y) for c in probe.candidates]
    assert [g[0] for g in got] == [e.template_index for e in expected]
    assert np.allclose([g[1] for g in got], [e.score for e in expected], rtol=1e-4, equal_nan=True)
    # the informative-row mask matters: it finds more places than uniform did on these frames
    assert sum(g[0] == k for k, g in enumerate(got[10:], 10)) > sum(
        g[0] == k for k, g in enumerate(got[:10])
    )


def test_the_first_ds_minus_1_frames_get_nan_candidates_and_nothing_on_place_match(
    rclpy_context, ros_env, processes
):
    # Issue 12, item 11: a match from fewer than ds frames is never accepted. With match_threshold
    # 0 every full-sequence candidate is accepted, so the first ds - 1 (partial, point.y NaN) are
    # the only ones missing from /place_match; they were accepted like the rest before.
    from support.seqslam_route import _core, _frame, _seqslam, DS, PLACES

    seqslam = _seqslam(processes, ros_env, '-p', 'match_threshold:=0.0')
    probe = Probe(rclpy_context)
    candidates = probe.record(PointStamped, '/place_match/candidates')
    accepted = probe.record(PointStamped, '/place_match')
    publisher = probe.node.create_publisher(Image, '/salience/frame', RELIABLE)
    assert probe.spin_until(lambda: probe.node.count_publishers('/place_match') >= 1, 30.0)
    probe.connected(publisher, '/place_match/candidates')
    templates, queries = route_pair(PLACES, seed=81)
    probe.publish_all(publisher, [_frame(t, 100 + k) for k, t in enumerate(templates)])
    probe.publish_all(publisher, [_frame(q, 500 + k) for k, q in enumerate(queries)])
    assert probe.spin_until(
        lambda: len(candidates) == PLACES and len(accepted) >= PLACES - DS + 1, 30.0
    ), seqslam.output
    probe.spin_until(lambda: False, 0.3)  # anything else on its way arrives
    scores = [c.point.y for c in candidates]
    assert all(math.isnan(y) for y in scores[: DS - 1]) and all(y >= 0 for y in scores[DS - 1:])
    assert [int(m.point.z) for m in accepted] == list(range(DS - 1, PLACES))
    assert not any(math.isnan(m.point.y) for m in accepted)
    expected = _core(templates, queries)  # the partial ones keep their best-guess template
    assert [int(c.point.x) for c in candidates] == [e.template_index for e in expected]
    assert np.allclose(scores, [e.score for e in expected], rtol=1e-4, equal_nan=True)
    assert seqslam.stop() == 0
    assert f'{PLACES} queries, {PLACES - DS + 1} accepted' in seqslam.output


@pytest.mark.parametrize(
    'bad, reason',
    [
        (Parameter('mask', Parameter.Type.DOUBLE_ARRAY, [1.0] * 17), '17 weights, expected 18'),
        (Parameter('mask', Parameter.Type.DOUBLE_ARRAY, [1.0] * 17 + [float('nan')]), 'NaN'),
        (Parameter('mask', Parameter.Type.DOUBLE_ARRAY, [0.0] * 18), 'all zero'),
        (Parameter('mask', Parameter.Type.DOUBLE_ARRAY, [1.0] * 17 + [-1.0]), '>= 0'),
        (Parameter('mask', Parameter.Type.INTEGER_ARRAY, [1] * 18), 'type'),
    ],
)
def test_bad_mask_is_rejected_with_its_reason_and_the_old_mask_stays(
    rclpy_context, ros_env, processes, bad, reason
):
    _seqslam(processes, ros_env)
    probe = GraphProbe(rclpy_context, '/salience/frame')
    probe.wait_connected()
    templates, queries = _route()
    probe.send(templates, first_stamp=0)
    probe.send(queries[:10], first_stamp=100)
    assert probe.spin_until(lambda: len(probe.candidates) == 10)
    result = probe.set_parameter('seqslam_node', bad)
    assert not result.successful
    assert reason in result.reason
    probe.send(queries[10:20], first_stamp=110)
    assert probe.spin_until(lambda: len(probe.candidates) == 20)
    expected = _expected_after_mask_change(templates, queries[:20], np.ones(18), np.ones(18), 10)
    assert [int(c.point.x) for c in probe.candidates] == [e.template_index for e in expected]
    assert probe.masks[-1] == [1.0] * 18 and len(probe.masks) == 1


def test_bad_start_up_mask_is_refused_with_the_reason(ros_env, processes):
    node = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.seqslam_node',
            '--ros-args',
            '-p',
            'mask:=[1.0, 2.0]',
        ],
        env=ros_env,
        name='seqslam',
    )
    assert node.wait(timeout=60) == 2
    assert 'mask has 2 weights, expected 18' in node.output


def test_use_sim_time_follows_clock(rclpy_context, ros_env, processes):
    seqslam = _seqslam(processes, ros_env, '-p', 'use_sim_time:=true')
    probe = GraphProbe(rclpy_context, '/salience/frame')
    clock = probe.node.create_publisher(Clock, '/clock', 10)
    assert probe.spin_until(lambda: clock.get_subscription_count() >= 1)
    time.sleep(1.0)
    assert (
        'statistics at t=' not in seqslam.output
    )  # wall time would not matter; sim time is 0 and still
    for tenth in range(1, 260):  # 25.9 s of simulated time in about 1.3 s of wall time
        clock.publish(
            Clock(clock=Time(sec=5000 + tenth // 10, nanosec=(tenth % 10) * 100_000_000))
        )
        probe.executor.spin_once(timeout_sec=0.005)
    # the 10 s statistics timer runs on /clock: it fires as simulated time passes 5010 s and 5020 s
    seqslam.wait_for_line(r'statistics at t=501[0-9]\.', timeout=10)
    seqslam.wait_for_line(r'statistics at t=502[0-9]\.', timeout=10)


def test_map_mode_closes_the_loop(rclpy_context, ros_env, processes):
    processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.seqslam_node',
            '--ros-args',
            '--params-file',
            'config/seqslam_node.yaml',
            '-p',
            'mode:=map',
            '-p',
            'exclude_recent:=10',
            '-p',
            f'ds:={DS}',
        ],
        env=ros_env,
        ready='ready:',
        timeout=60,
        name='seqslam',
    )
    probe = GraphProbe(rclpy_context, '/salience/frame')
    probe.wait_connected()
    templates, _ = _route()
    second_loop = processed(revisit(place_images(PLACES, seed=61), seed=65))
    probe.send(templates, first_stamp=0)
    probe.send(second_loop, first_stamp=PLACES)
    # the first frames have no template older than exclude_recent: no candidate for them
    assert probe.spin_until(lambda: len(probe.candidates) == 2 * PLACES - 11)
    revisits = [c for c in probe.candidates if int(c.point.z) >= PLACES]
    found = np.array([int(c.point.x) for c in revisits])
    assert np.mean(found[DS:] == np.arange(DS, PLACES)) > 0.9
    assert all(int(c.point.x) <= int(c.point.z) - 10 for c in probe.candidates)


def test_map_is_saved_and_a_restarted_node_resumes_on_it(
    rclpy_context, ros_env, processes, tmp_path
):
    map_path = tmp_path / 'map.npz'
    first = _seqslam(processes, ros_env, '-p', f'map_path:={map_path}')
    probe = GraphProbe(rclpy_context, '/salience/frame')
    probe.wait_connected()
    templates, queries = _route()
    probe.send(templates, first_stamp=0)
    deadline = time.monotonic() + 10
    while True:  # until the node has stored all 40 frames
        response = probe.call(Trigger, '/seqslam_node/save_map', Trigger.Request())
        if 'saved 40 templates' in response.message or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert response.success and 'saved 40 templates' in response.message, response.message
    assert first.stop() == 0
    assert 'saved 40 templates' in first.output  # and again at shutdown
    second = _seqslam(
        processes, ros_env, '-p', f'map_path:={map_path}', '-p', 'reference_frames:=0'
    )
    assert 'loaded 40 templates' in second.output
    probe.candidates.clear()
    probe.wait_connected()
    probe.send(queries, first_stamp=100)
    assert probe.spin_until(lambda: len(probe.candidates) == PLACES)
    expected = _expected_after_mask_change(templates, queries, np.ones(18), np.ones(18), 0)
    assert [int(c.point.x) for c in probe.candidates] == [e.template_index for e in expected]


def test_corrupt_map_is_refused_with_the_reason_or_replaced_on_request(
    ros_env, processes, tmp_path
):
    map_path = tmp_path / 'map.npz'
    map_path.write_bytes(b'PK\x03\x04 this is not a map')
    refused = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.seqslam_node',
            '--ros-args',
            '-p',
            f'map_path:={map_path}',
        ],
        env=ros_env,
        name='refuse',
    )
    assert refused.wait(timeout=60) == 2
    assert (
        'not a readable map file' in refused.output and 'map_load_failure:=empty' in refused.output
    )
    started = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.seqslam_node',
            '--ros-args',
            '-p',
            f'map_path:={map_path}',
            '-p',
            'map_load_failure:=empty',
        ],
        env=ros_env,
        ready='ready:',
        timeout=60,
        name='empty',
    )
    assert 'starting a new map' in started.output


# -- broken input while frames flow (was in test_broken_input.py) ---------------------------------
# A frame that is not mono8 is skipped with the reason; a 32FC1 frame (the only kind that can carry
# NaN) is reported with its count of NaN/inf values; a frame of another size is skipped; a
# duplicate or older stamp is matched in arrival order like any frame (one candidate per query,
# nothing lost) and logged as a warning.  Every invalid mask over set_parameters while frames flow
# (wrong length, NaN, inf, negative, all zero, wrong type) is rejected with its reason and matching
# goes on under the old mask, frame for frame equal to the core matcher.
# A 30-place route: each test imports its names locally (PLACES and _seqslam above are the
# 40-place route's).


def test_seqslam_skips_nan_and_bad_frames_and_matches_odd_stamps_in_arrival_order(
    rclpy_context, ros_env, processes
):
    from support.ros import stamp as _stamp
    from support.seqslam_route import _core, _frame, _send_route_map, _seqslam, PLACES

    seqslam = _seqslam(processes, ros_env)
    probe, candidates, publisher, templates, queries = _send_route_map(rclpy_context)
    # query stamps: 500, 501, 501 (duplicate), 502, 499 (older), 503, ... ; bad frames in between
    stamps = []
    messages = []
    for k, query in enumerate(queries):
        sec = 500 + k
        if k == 2:
            sec = stamps[-1]  # duplicate
        elif k == 5:
            sec = 499  # out of order
        stamps.append(sec)
        messages.append(_frame(query, sec, 7))
        if k % 6 == 3:
            nan = np.full((32, 64), 0.5, np.float32)
            nan[::3, ::5] = np.nan
            nan[1, 1] = np.inf
            messages.append(
                Image(
                    header=Header(stamp=_stamp(k)),
                    height=32,
                    width=64,
                    encoding='32FC1',
                    is_bigendian=0,
                    step=256,
                    data=nan.tobytes(),
                )
            )
        if k % 6 == 4:
            messages.append(_frame(np.zeros((16, 32), np.uint8), 900 + k))  # not the map's size
    probe.publish_all(publisher, messages)
    assert probe.spin_until(lambda: len(candidates) == PLACES, 30), seqslam.output
    expected = _core(templates, queries)
    assert [int(c.point.x) for c in candidates] == [e.template_index for e in expected]
    assert np.allclose(
        [c.point.y for c in candidates], [e.score for e in expected], rtol=1e-4, equal_nan=True
    )
    assert [
        c.header.stamp.sec for c in candidates
    ] == stamps  # headers as published, in arrival order
    assert [int(c.point.z) for c in candidates] == list(range(PLACES))
    bad_nan = int(np.count_nonzero(~np.isfinite(nan)))
    seqslam.wait_for_line(
        rf'32FC1 frame with {bad_nan} NaN/inf of 2048 values: expected a mono8', timeout=5
    )
    seqslam.wait_for_line(r"frame is 32x16, the map's are 64x32", timeout=5)
    seqslam.wait_for_line(r'\(duplicate, 1 so far\): matched in arrival order', timeout=5)
    seqslam.wait_for_line(r'is older than the previous .* \(out of order, 1 so far\)', timeout=5)
    assert seqslam.returncode is None
    assert seqslam.stop() == 0
    skipped = sum(1 for k in range(PLACES) if k % 6 in (3, 4))
    assert (
        f'{skipped} skipped, 1 duplicate and 1 out-of-order stamps' in seqslam.output
    )  # 501 again; 499 < 504


def test_invalid_masks_while_frames_flow_are_rejected_and_matching_goes_on(
    rclpy_context, ros_env, processes
):
    from support.seqslam_route import (
        _core,
        _frame,
        _invalid_masks,
        _send_route_map,
        _seqslam,
        PLACES,
    )

    seqslam = _seqslam(processes, ros_env)
    probe, candidates, publisher, templates, queries = _send_route_map(rclpy_context)
    client = probe.node.create_client(SetParameters, '/seqslam_node/set_parameters')
    assert client.wait_for_service(timeout_sec=10.0)
    masks = _invalid_masks(seed=2024)
    pending = []
    for k, query in enumerate(
        queries
    ):  # a request between every frame, answered while frames flow
        probe.publish_all(publisher, [_frame(query, 500 + k)])
        if k < len(masks):
            request = SetParameters.Request(parameters=[masks[k][0].to_parameter_msg()])
            pending.append((masks[k], client.call_async(request)))
    assert probe.spin_until(
        lambda: all(f.done() for _, f in pending) and len(candidates) == PLACES, 30
    ), seqslam.output
    for (parameter, word), future in pending:
        result = future.result().results[0]
        assert not result.successful, f'{parameter.name}={parameter.value!r} was accepted'
        assert word in result.reason, (parameter.value, result.reason)
    expected = _core(templates, queries)  # the old (uniform) mask throughout
    assert [int(c.point.x) for c in candidates] == [e.template_index for e in expected]
    assert np.allclose(
        [c.point.y for c in candidates], [e.score for e in expected], rtol=1e-4, equal_nan=True
    )
    assert [int(c.point.z) for c in candidates] == list(range(PLACES))  # no frame lost
    assert 'mask updated' not in seqslam.output
    assert seqslam.returncode is None


# -- SIGKILL mid-run (was in test_kill_during_save.py) -------------------------------------------
# A node with map_path and map_save_period is killed with SIGKILL after its periodic save;
# restarted on the same map_path it resumes matching against the same templates (frame for frame
# equal to the core matcher).  Without map_save_period a SIGKILL before any save leaves no map:
# only what was saved survives.


def _kill(node) -> None:
    os.killpg(node.proc.pid, signal.SIGKILL)
    node.proc.wait(10)


@pytest.mark.slow
def test_seqslam_node_killed_mid_run_resumes_on_its_periodically_saved_map(
    rclpy_context, ros_env, processes, tmp_path
):
    from support.ros import DEEP, endpoint_gids, wait_for_restarted_node
    from support.seqslam_route import _core, _frame, _send_route_map, PLACES

    map_path = tmp_path / 'map.npz'
    first = start_seqslam(
        processes,
        ros_env,
        '-p',
        f'reference_frames:={PLACES}',
        '-p',
        f'map_path:={map_path}',
        '-p',
        'map_save_period:=0.3',
    )
    probe, candidates, publisher, templates, queries = _send_route_map(rclpy_context, DEEP)
    first.wait_for_line(rf'saved {PLACES} templates to .* \(periodic\)', timeout=10)
    probe.publish_all(publisher, [_frame(q, 500 + k) for k, q in enumerate(queries[:10])])
    assert probe.spin_until(lambda: len(candidates) == 10, 20)
    old = endpoint_gids(
        probe.node, subscriptions_on='/salience/frame', publishers_on='/place_match/candidates'
    )
    _kill(first)  # mid-run: no shutdown save

    second = start_seqslam(
        processes, ros_env, '-p', 'reference_frames:=0', '-p', f'map_path:={map_path}'
    )
    assert f'loaded {PLACES} templates from {map_path}' in second.output
    candidates.clear()
    wait_for_restarted_node(
        probe.spin_until,
        probe.node,
        old,
        subscriptions_on='/salience/frame',
        publishers_on='/place_match/candidates',
    )
    probe.publish_all(publisher, [_frame(q, 600 + k) for k, q in enumerate(queries)])
    assert probe.spin_until(lambda: len(candidates) == PLACES, 20), second.output
    expected = _core(templates, queries)
    assert [int(c.point.x) for c in candidates] == [e.template_index for e in expected]
    assert np.allclose(
        [c.point.y for c in candidates], [e.score for e in expected], rtol=1e-4, equal_nan=True
    )


def test_without_periodic_saves_a_sigkill_before_any_save_leaves_no_map(
    rclpy_context, ros_env, processes, tmp_path
):
    from support.ros import DEEP
    from support.seqslam_route import _frame, _send_route_map, PLACES

    refused = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.seqslam_node',
            '--ros-args',
            '-p',
            'map_save_period:=1.0',
        ],
        env=ros_env,
        name='refused',
    )
    assert refused.wait(60) == 2 and 'map_save_period > 0 needs a map_path' in refused.output
    map_path = tmp_path / 'map.npz'
    node = start_seqslam(
        processes, ros_env, '-p', f'reference_frames:={PLACES}', '-p', f'map_path:={map_path}'
    )
    probe, candidates, publisher, _, queries = _send_route_map(rclpy_context, DEEP)
    probe.publish_all(publisher, [_frame(queries[0], 500)])
    assert probe.spin_until(lambda: len(candidates) == 1, 20)
    _kill(node)
    assert not map_path.exists()
    again = start_seqslam(processes, ros_env, '-p', f'map_path:={map_path}')
    assert f'no map at {map_path} yet' in again.output
