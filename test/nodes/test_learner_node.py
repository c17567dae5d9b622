"""learner_node over DDS: frames + ground truth in, population saved and resumed, stale frames dropped.

Processes use conftest's ros_env: own ROS_DOMAIN_ID, the localhost Fast DDS profile
(FASTRTPS_DEFAULT_PROFILES_FILE, ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT).
"""
from __future__ import annotations

import sys
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image, NavSatFix
from std_msgs.msg import Header

from support.images import route_pair
from support.ros import Probe
from salience_ros.io.image_messages import mono8_message

pytestmark = pytest.mark.ros
RELIABLE = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
PLACES = 30


def _start(processes, ros_env, *extra):
    return processes.start([sys.executable, "-m", "salience_ros.nodes.learner_node", "--ros-args", "--params-file",
                            "config/learner_node.yaml", "-p", f"reference_frames:={PLACES}",
                            "-p", "match_tolerance_m:=1.5", *extra], env=ros_env, ready="ready:", timeout=60,
                           name="learner")


class Feeder:
    def __init__(self, context, ground_truth_type=PoseStamped):
        self.node = Node("feeder", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.frames = self.node.create_publisher(Image, "/salience/frame", RELIABLE)
        self.truth = self.node.create_publisher(ground_truth_type, "/ground_truth/pose", RELIABLE)

    def wait_connected(self):
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and (self.frames.get_subscription_count() < 1
                                               or self.truth.get_subscription_count() < 1):
            self.executor.spin_once(timeout_sec=0.05)

    def send(self, frames, first: int, *, with_truth=True, fix=False):
        for k, frame in enumerate(frames):
            header = Header(frame_id="cam", stamp=Time(sec=first + k))
            self.frames.publish(mono8_message(Image, frame, header=header))
            if with_truth:
                place = (first + k) % PLACES
                if fix:
                    message = NavSatFix(header=header, latitude=60.0 + place * 1e-5, longitude=10.0, altitude=0.0)
                else:
                    message = PoseStamped(header=header)
                    message.pose.position.x = float(place)
                self.truth.publish(message)
            self.executor.spin_once(timeout_sec=0.002)


def _route():
    return route_pair(PLACES, seed=81)


def test_population_is_saved_at_shutdown_and_resumed(rclpy_context, ros_env, processes, tmp_path):
    population = tmp_path / "population.npz"
    learner = _start(processes, ros_env, "-p", f"population_path:={population}")
    feeder = Feeder(rclpy_context)
    feeder.wait_connected()
    templates, queries = _route()
    feeder.send(templates, 0)
    feeder.send(np.concatenate([queries, queries]), PLACES)
    time.sleep(1.5)  # the learner drains its queue
    assert learner.stop(timeout=10) == 0
    assert "saved the population" in learner.output, learner.output
    assert "90 frames with ground truth, 60 trained" in learner.output
    with np.load(population, allow_pickle=False) as saved:
        weights = saved["learned_mask"]
    assert weights.shape == (18,) and weights.max() == 1.0
    resumed = _start(processes, ros_env, "-p", f"population_path:={population}")
    resumed.wait_for_line(r"resumed a population of 60 iterations", timeout=10)


def test_frames_without_ground_truth_are_dropped_and_learning_goes_on(rclpy_context, ros_env, processes):
    learner = _start(processes, ros_env, "-p", "ground_truth_wait:=0.5", "-p", "ground_truth_type:=navsatfix",
                     "-p", "match_tolerance_m:=2.0")
    feeder = Feeder(rclpy_context, NavSatFix)
    feeder.wait_connected()
    templates, queries = _route()
    feeder.send(templates, 0, fix=True)
    feeder.send(queries[:10], PLACES, with_truth=False)  # the ground-truth topic stops
    learner.wait_for_line(r"10 frames had no ground truth within 0.5 s", timeout=10)
    feeder.send(queries[10:], PLACES + 10, fix=True)  # and comes back
    time.sleep(1.0)
    assert learner.stop(timeout=10) == 0
    assert "30 frames with ground truth" not in learner.output
    assert "50 frames with ground truth, 20 trained, 10 without ground truth" in learner.output


def test_bad_ground_truth_type_is_refused(ros_env, processes):
    node = processes.start([sys.executable, "-m", "salience_ros.nodes.learner_node", "--ros-args",
                            "-p", "ground_truth_type:=gps"], env=ros_env, name="learner")
    assert node.wait(timeout=60) == 2
    assert "ground_truth_type must be one of pose, odometry, navsatfix" in node.output


# -- the ground-truth topic stops mid-run (was in test_broken_input.py) ---------------------------

def test_learner_expires_frames_when_ground_truth_stops_and_learns_again(rclpy_context, ros_env, processes):
    learner = processes.start(
        [sys.executable, "-m", "salience_ros.nodes.learner_node", "--ros-args", "--params-file",
         "config/learner_node.yaml", "-p", "reference_frames:=5", "-p", "ground_truth_wait:=0.5",
         "-p", "update_period:=0.0"], env=ros_env, ready="ready:", timeout=60, name="learner")
    probe = Probe(rclpy_context)
    frames = probe.node.create_publisher(Image, "/salience/frame", RELIABLE)
    truth = probe.node.create_publisher(PoseStamped, "/ground_truth/pose", RELIABLE)
    assert probe.spin_until(lambda: frames.get_subscription_count() >= 1 and truth.get_subscription_count() >= 1)
    templates, queries = _route()

    def send(k, image, with_truth):
        header = Header(frame_id="map", stamp=Time(sec=700 + k))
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
    learner.wait_for_line(r"frames had no ground truth within 0.5 s: not learned from \(8 so far\)", timeout=10)
    for k in range(18, 24):  # ground truth is back
        send(k, queries[k], True)
    time.sleep(1.0)
    assert learner.returncode is None  # kept running throughout
    assert learner.stop() == 0
    assert "16 frames with ground truth, 11 trained, 8 without ground truth" in learner.output, learner.output
