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
learner_node over DDS.

Frames + ground truth in, replay and a validation window, the guard deciding every push to a real
seqslam_node, /diagnostics, parameters refused with a reason, population saved and resumed, stale
frames dropped.

Processes use conftest's ros_env: own ROS_DOMAIN_ID, the localhost Fast DDS profile
(FASTRTPS_DEFAULT_PROFILES_FILE, ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT).
"""

from __future__ import annotations

import re
import sys
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from salience_ros.io.image_messages import mono8_message
from sensor_msgs.msg import Image, NavSatFix
from std_msgs.msg import Float32MultiArray, Header
from support.images import place_images, processed, revisit, route_pair
from support.ros import Probe
from support.seqslam_route import start_seqslam

pytestmark = pytest.mark.ros
RELIABLE = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
PLACES = 30


def _start(processes, ros_env, *extra):
    return processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.learner_node',
            '--ros-args',
            '--params-file',
            'config/learner_node.yaml',
            '-p',
            f'reference_frames:={PLACES}',
            '-p',
            'match_tolerance_m:=1.5',
            *extra,
        ],
        env=ros_env,
        ready='ready:',
        timeout=60,
        name='learner',
    )


class Feeder:
    """Sends frames and ground truth to the learner node."""

    def __init__(self, context, ground_truth_type=PoseStamped):
        self.node = Node('feeder', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.frames = self.node.create_publisher(Image, '/salience/frame', RELIABLE)
        self.truth = self.node.create_publisher(ground_truth_type, '/ground_truth/pose', RELIABLE)

    def wait_connected(self, frame_readers: int = 1):
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and (
            self.frames.get_subscription_count() < frame_readers
            or self.truth.get_subscription_count() < 1
        ):
            self.executor.spin_once(timeout_sec=0.05)

    def send(self, frames, first: int, *, with_truth=True, fix=False):
        for k, frame in enumerate(frames):
            header = Header(frame_id='cam', stamp=Time(sec=first + k))
            self.frames.publish(mono8_message(Image, frame, header=header))
            if with_truth:
                place = (first + k) % PLACES
                if fix:
                    message = NavSatFix(
                        header=header, latitude=60.0 + place * 1e-5, longitude=10.0, altitude=0.0
                    )
                else:
                    message = PoseStamped(header=header)
                    message.pose.position.x = float(place)
                self.truth.publish(message)
            self.executor.spin_once(timeout_sec=0.002)


def _route():
    return route_pair(PLACES, seed=81)


def _aliased_route(passes: int = 3):
    """
    Return templates of 30 places and ``passes`` revisits where the top row tells the place.

    Place p shows the top region row of p and the lower two rows of place p + 15: the uniform mask
    matches the wrong place with confidence (validation R@100P 0), the top row alone the right one,
    so a learned mask that favours it is a clear winner.
    """
    views = place_images(PLACES, seed=81)
    visits = []
    for k in range(passes):
        seen = processed(revisit(views, seed=82 + k))
        seen[:, 11:] = np.roll(seen, -PLACES // 2, axis=0)[:, 11:]
        visits.append(seen)
    return processed(views), np.concatenate(visits)


def _final_line(output: str) -> re.Match:
    found = re.search(
        r'(\d+) frames taken \((\d+) templates, (\d+) validating, (\d+) in replay\), '
        r'trained (\d+) iterations .*?(\d+) without ground truth',
        output,
    )
    assert found, output
    return found


def test_population_is_saved_at_shutdown_and_resumed(rclpy_context, ros_env, processes, tmp_path):
    population = tmp_path / 'population.npz'
    learner = _start(
        processes,
        ros_env,
        '-p',
        f'population_path:={population}',
        '-p',
        'validation_frames:=20',
        '-p',
        'update_period:=0.2',
    )
    feeder = Feeder(rclpy_context)
    probe = Probe(rclpy_context)
    diagnostics = probe.record(DiagnosticArray, '/diagnostics')
    feeder.wait_connected()
    templates, queries = _route()
    feeder.send(templates, 0)
    feeder.send(np.concatenate([queries, queries]), PLACES)
    # replay trains on the 40 frames that left the validation window (no target: no guard, the
    # status says so)
    assert probe.spin_until(
        lambda: any(
            int((_status(a) or {}).get('trained_iterations', 0)) >= 20 for a in diagnostics
        ),
        30,
    )
    assert learner.stop(timeout=10) == 0
    assert 'saved the population' in learner.output, learner.output
    final = _final_line(learner.output)
    assert final.group(1, 2, 3, 4) == (
        '90',
        '30',
        '20',
        '40',
    )  # 60 after the templates: 20 validate, 40 replay
    iterations = int(final.group(5))
    assert iterations >= 20  # frames drawn again and again
    with np.load(population, allow_pickle=False) as saved:
        weights = saved['learned_mask']
    assert weights.shape == (18,) and weights.max() == 1.0
    resumed = _start(processes, ros_env, '-p', f'population_path:={population}')
    resumed.wait_for_line(rf'resumed a population of {iterations} iterations', timeout=10)


def test_frames_without_ground_truth_are_dropped_and_learning_goes_on(
    rclpy_context, ros_env, processes
):
    learner = _start(
        processes,
        ros_env,
        '-p',
        'ground_truth_wait:=0.5',
        '-p',
        'ground_truth_type:=navsatfix',
        '-p',
        'match_tolerance_m:=2.0',
        '-p',
        'validation_frames:=10',
    )
    feeder = Feeder(rclpy_context, NavSatFix)
    feeder.wait_connected()
    templates, queries = _route()
    feeder.send(templates, 0, fix=True)
    feeder.send(queries[:10], PLACES, with_truth=False)  # the ground-truth topic stops
    # counted once a second: the 10 may come in one line or several, the running total says all
    learner.wait_for_line(
        r'frames had no ground truth within 0\.5 s: not learned from \(10 so far\)', timeout=10
    )
    feeder.send(queries[10:], PLACES + 10, fix=True)  # and comes back
    time.sleep(1.0)
    assert learner.stop(timeout=10) == 0
    final = _final_line(learner.output)
    assert final.group(1, 2, 3, 4, 6) == (
        '50',
        '30',
        '10',
        '10',
        '10',
    )  # learning went on: 10 in replay


def test_a_frame_without_ground_truth_does_not_take_the_frames_behind_it_along(
    rclpy_context, ros_env, processes
):
    # Frames are paired in arrival order: the ten behind a frame whose ground truth never comes
    # wait for it, then are taken when it is given up (they were dropped with it).
    learner = _start(
        processes, ros_env, '-p', 'ground_truth_wait:=0.5', '-p', 'validation_frames:=5'
    )
    feeder = Feeder(rclpy_context)
    feeder.wait_connected()
    templates, queries = _route()
    feeder.send(templates, 0)
    feeder.send(queries[:1], PLACES, with_truth=False)
    feeder.send(queries[1:11], PLACES + 1)
    learner.wait_for_line(r'frames had no ground truth within 0\.5 s', timeout=10)
    time.sleep(1.5)
    assert learner.stop(timeout=10) == 0
    assert _final_line(learner.output).group(1, 6) == ('40', '1'), learner.output


def test_frames_before_the_first_clock_are_learned_from_under_sim_time(
    rclpy_context, ros_env, processes
):
    # Under use_sim_time the node clock reads 0 until /clock comes: frames taken then were measured
    # against 0 (40 years behind: training paused for the lateness memory's 30 s; waiting frames
    # expired at once). Now they are dated by their stamps.
    learner = _start(
        processes, ros_env, '-p', 'use_sim_time:=true', '-p', 'validation_frames:=5'
    )
    feeder = Feeder(rclpy_context)
    feeder.wait_connected()
    clock = feeder.node.create_publisher(Clock, '/clock', RELIABLE)
    templates, queries = _route()
    first = 1_000
    feeder.send(templates, first)
    feeder.send(queries[:15], first + PLACES)  # no /clock yet: the learner's clock reads 0
    for k in range(PLACES + 15, PLACES + 75):  # then bag time, frames flowing at 20 Hz for 3 s
        clock.publish(Clock(clock=Time(sec=first + k)))
        feeder.send([queries[k % PLACES]], first + k)
        time.sleep(0.05)
    assert learner.stop(timeout=10) == 0
    final = _final_line(learner.output)
    assert final.group(1, 2, 3, 4, 6) == ('105', '30', '5', '70', '0'), learner.output
    assert int(final.group(5)) >= 100, learner.output  # 100 iterations/s while they flowed
    assert 'no ground truth' not in learner.output


def test_bad_ground_truth_type_is_refused(ros_env, processes):
    node = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.learner_node',
            '--ros-args',
            '-p',
            'ground_truth_type:=gps',
        ],
        env=ros_env,
        name='learner',
    )
    assert node.wait(timeout=60) == 2
    assert 'ground_truth_type must be one of pose, odometry, navsatfix' in node.output


@pytest.mark.parametrize(
    'value, says',
    [
        ('validation_frames:=1', r'parameter validation_frames: .*out of range'),
        ('guard_margin:=1.0', r'parameter guard_margin: .*out of range'),
    ],
)
def test_a_start_up_value_out_of_range_is_refused_with_its_reason(ros_env, processes, value, says):
    node = processes.start(
        [sys.executable, '-m', 'salience_ros.nodes.learner_node', '--ros-args', '-p', value],
        env=ros_env,
        name='learner',
    )
    assert node.wait(timeout=60) == 2
    assert re.search(says, node.output), node.output


# -- the guard live, against a real seqslam_node --------------------------------------------------


def _set(probe: Probe, name: str, value, kind) -> object:
    request = SetParameters.Request(parameters=[Parameter(name, kind, value).to_parameter_msg()])
    return probe.call(SetParameters, '/learner_node/set_parameters', request).results[0]


def _status(array: DiagnosticArray) -> dict | None:
    for status in array.status:
        if status.name == '/learner_node':
            return {'message': status.message, **{kv.key: kv.value for kv in status.values}}
    return None


def test_the_guard_decides_every_push_and_reports_on_diagnostics(
    rclpy_context, ros_env, processes
):
    seqslam = start_seqslam(
        processes, ros_env, '-p', f'reference_frames:={PLACES}', '-p', 'exclusion_radius:=3'
    )
    learner = _start(
        processes,
        ros_env,
        '-p',
        'match_tolerance_m:=0.5',
        '-p',
        'validation_frames:=40',
        '-p',
        'min_training_frames:=100',
        '-p',
        'training_rate:=400.0',
        '-p',
        'update_period:=0.4',
        '-p',
        'guard_margin:=0.99',
    )  # nothing can win by 0.99: every evaluation keeps the mask
    feeder = Feeder(rclpy_context)
    probe = Probe(rclpy_context)
    diagnostics = probe.record(DiagnosticArray, '/diagnostics')
    masks: list[list[float]] = []
    probe.node.create_subscription(
        Float32MultiArray, '/salience/mask', lambda m: masks.append(list(m.data)), LATCHED
    )
    feeder.wait_connected(frame_readers=2)
    templates, queries = _aliased_route()
    feeder.send(templates, 0)
    feeder.send(queries, PLACES)
    learner.wait_for_line(
        r"validation matches with /seqslam_node's SeqSLAM parameters: ds 5, vmin 0.8, vmax 1.25, "
        r'contrast_window 10, contrast_std_floor 0.1, exclusion_radius 3',
        timeout=10,
    )

    # The learned mask beats uniform on the window, but not by the margin: kept, never pushed.
    kept = (
        r'mask push guard on 40 validation frames: in force R@100P 0.000 .* -> kept the mask '
        r'in force'
    )
    first = learner.wait_for_line(kept, timeout=20)
    learner.wait_for_line(kept, timeout=20, start=learner.output.splitlines().index(first) + 1)
    assert probe.spin_until(
        lambda: any((_status(a) or {}).get('decision') == 'kept' for a in diagnostics), 10
    )
    status = next(_status(a) for a in diagnostics if (_status(a) or {}).get('decision') == 'kept')
    assert status['in_force_recall_at_100p'] == '0.0000' and status['alpha'] == '0'
    assert float(status['candidate_auc']) > float(status['in_force_auc'])  # better, not by 0.99
    assert status['validation_frames'] == '40' and status['replay_size'] == '50'
    assert (
        int(status['trained_iterations']) >= 100 and float(status['training_ms_per_iteration']) > 0
    )
    assert float(status['guard_ms']) > 0 and status['pushes'] == '0'
    assert 'mask pushed' not in learner.output and 'mask updated' not in seqslam.output
    assert masks == [[1.0] * 18]

    # Out of range, read-only: refused with the reason, the old values stay.
    refused = _set(probe, 'training_rate', -1.0, Parameter.Type.DOUBLE)
    assert not refused.successful and 'out of range' in refused.reason.lower(), refused.reason
    refused = _set(probe, 'validation_frames', 100, Parameter.Type.INTEGER)
    assert not refused.successful and 'read-only' in refused.reason.lower(), refused.reason

    # With the shipped margin the learned blend is a clear winner: the guard pushes it, seqslam
    # takes it.
    assert _set(probe, 'guard_margin', 0.005, Parameter.Type.DOUBLE).successful
    pushed = learner.wait_for_line(r'mask pushed to /seqslam_node \(accepted\)', timeout=20)
    lines = learner.output.splitlines()
    guard_lines = [line for line in lines[: lines.index(pushed)] if 'mask push guard' in line]
    assert '-> pushing blend' in guard_lines[-1], (
        guard_lines
    )  # the push the guard's last evaluation decided
    seqslam.wait_for_line(r'mask updated from mask', timeout=10)
    weights = [float(v) for v in pushed.split(': [')[1].rstrip(']').split(', ')]
    assert probe.spin_until(
        lambda: len(masks) >= 2 and np.allclose(masks[-1], weights, atol=1e-3), 10
    ), masks
    assert np.mean(weights[:6]) > np.mean(
        weights[6:]
    )  # the top row, the one that tells places apart
    assert probe.spin_until(  # at least 1: pushes every 0.4 s may outpace the 1 Hz status
        lambda: any(int((_status(a) or {}).get('pushes', 0)) >= 1 for a in diagnostics), 10
    )
    pushes = [line for line in learner.output.splitlines() if 'mask pushed' in line]
    decided = [line for line in learner.output.splitlines() if '-> pushing blend' in line]
    assert len(pushes) <= len(decided)  # every push is one the guard decided
    assert learner.stop(timeout=10) == 0
    assert _final_line(learner.output).group(1, 2, 3, 4) == ('120', '30', '40', '50')


# -- the ground-truth topic stops mid-run (was in test_broken_input.py) ---------------------------


def test_learner_expires_frames_when_ground_truth_stops_and_learns_again(
    rclpy_context, ros_env, processes
):
    learner = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.learner_node',
            '--ros-args',
            '--params-file',
            'config/learner_node.yaml',
            '-p',
            'reference_frames:=5',
            '-p',
            'ground_truth_wait:=0.5',
            '-p',
            'update_period:=0.0',
        ],
        env=ros_env,
        ready='ready:',
        timeout=60,
        name='learner',
    )
    probe = Probe(rclpy_context)
    frames = probe.node.create_publisher(Image, '/salience/frame', RELIABLE)
    truth = probe.node.create_publisher(PoseStamped, '/ground_truth/pose', RELIABLE)
    assert probe.spin_until(
        lambda: frames.get_subscription_count() >= 1 and truth.get_subscription_count() >= 1
    )
    templates, queries = _route()

    def send(k, image, with_truth):
        header = Header(frame_id='map', stamp=Time(sec=700 + k))
        if with_truth:
            pose = PoseStamped(header=header)
            pose.pose.position.x = float(k % PLACES) * 3.0
            truth.publish(pose)
        frames.publish(mono8_message(Image, image, header=header))
        probe.executor.spin_once(timeout_sec=0.005)

    for k in range(10):  # 5 reference frames + 5 trained, all with ground truth
        send(k, templates[k], True)
    for k in range(10, 18):  # ground truth stops: 8 frames wait 0.5 s, then are dropped
        send(k, queries[k], False)
    learner.wait_for_line(
        r'frames had no ground truth within 0.5 s: not learned from \(8 so far\)', timeout=10
    )
    for k in range(18, 24):  # ground truth is back
        send(k, queries[k], True)
    time.sleep(1.0)
    assert learner.returncode is None  # kept running throughout
    assert learner.stop() == 0
    # 5 frames validating, then 8 without ground truth: a gap, so the 5 move to replay and 6
    # validate after it
    assert _final_line(learner.output).group(1, 2, 3, 4, 6) == ('16', '5', '6', '5', '8'), (
        learner.output
    )
    assert '1 gap in the validation sequence' in learner.output


# -- supervision: loop_closure (no ground truth) ------------------------------------------------


def test_loop_closure_supervision_learns_from_the_matchers_confident_matches(
    rclpy_context, ros_env, processes
):
    seqslam = start_seqslam(
        processes, ros_env, '-p', f'reference_frames:={PLACES}', '-p', 'exclusion_radius:=3'
    )
    learner = _start(
        processes,
        ros_env,
        '-p',
        'supervision:=loop_closure',
        '-p',
        'confident_neighbours:=3',
        '-p',
        'validation_frames:=10',
        '-p',
        'update_period:=0.0',
    )
    assert '/place_match/candidates (confident loop closures)' in learner.output
    feeder = Feeder(rclpy_context)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and feeder.frames.get_subscription_count() < 2:
        feeder.executor.spin_once(timeout_sec=0.05)
    templates, queries = _route()
    feeder.send(templates, 0, with_truth=False)
    learner.wait_for_line(
        r'loop closures: accepted at [\d.]+, confident with 3 accepted neighbours', timeout=10
    )
    passes = 3
    for k in range(passes):
        feeder.send(queries, PLACES * (1 + k), with_truth=False)
    time.sleep(2.0)
    assert feeder.truth.get_subscription_count() == 0  # no ground truth asked for
    assert learner.stop(timeout=10) == 0 and seqslam.stop(timeout=10) == 0
    final = re.search(
        r'(\d+) frames taken \((\d+) templates, (\d+) validating, (\d+) in replay\), '
        r'trained (\d+) iterations .*; loop closures: (\d+) confident, (\d+) not',
        learner.output,
    )
    assert final, learner.output
    placed, kept, validating, replayed, trained, confident, not_confident = (
        int(v) for v in final.groups()
    )
    # every query but the last 3 (still waiting for their later neighbours) is decided
    assert confident + not_confident == passes * PLACES - 3, learner.output
    assert confident >= PLACES, learner.output  # most revisits are confident loop closures
    # every decided frame is taken: the confident ones train, the others only validate
    assert (placed, kept, validating) == (PLACES + confident + not_confident, PLACES, 10)
    assert confident - 10 <= replayed <= confident and trained > 0
    assert 'no ground truth' not in learner.output and 'Traceback' not in learner.output
    assert re.search(r'\d+ without a loop-closure decision', learner.output), learner.output
