"""Broken input into real node processes: each bad message is logged with its reason, counted and
skipped, the node keeps running and every good message still comes out.

All nodes are child processes with ``ros_env`` (own ROS_DOMAIN_ID, the localhost Fast DDS
profile); this process publishes and observes on ``rclpy_context``.

Defined behaviours checked here:

* camera node: short data, unsupported encodings (yuv422, 32FC1, bayer), zero size, more than
  ``max_pixels``, a step shorter than a row, undecodable compressed data -> skipped with the
  reason (logged at most every 5 s per kind), counted (``skipped N bad images`` at shutdown);
* the malformed bags of ../shared (Image claiming 640x480 rgb8 with 30 bytes, CompressedImage of
  10 bytes), interleaved with good images in a bag written by ``write_bag`` and replayed (remapped)
  by the replay node into two camera nodes (raw and compressed): every good image comes out;
* SeqSLAM node: a frame that is not mono8 is skipped with the reason; a ``32FC1`` frame (the only
  kind that can carry NaN) is reported with its count of NaN/inf values; a frame of another size
  is skipped; a duplicate or older stamp is matched in arrival order like any frame (one candidate
  per query, nothing lost) and logged as a warning;
* SeqSLAM ``mask`` over ``set_parameters`` while frames flow: every invalid mask (wrong length,
  NaN, inf, negative, all zero, wrong type) is rejected with its reason and matching goes on under
  the old mask, frame for frame equal to the core matcher;
* learner node: when the ground-truth topic stops, frames wait ``ground_truth_wait`` s and are
  then dropped from learning with a warning; the node keeps running and learns again when ground
  truth comes back.
"""
from __future__ import annotations

import math
import random
import sys
import time
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, PoseStamped
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import Header

from support.images import place_images, processed, revisit
from support.paths import needs_shared_data, shared_data
from support.ros import Probe
from salience_ros.core.preprocess import PreprocessOptions, preprocess
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import SeqSLAMMatcher, SeqSLAMOptions
from salience_ros.io.bags import open_bag, write_bag
from salience_ros.io.image_messages import image_to_array, mono8_message

pytestmark = pytest.mark.ros
MALFORMED = shared_data("malformed_bags")
RELIABLE = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
PLACES = 30
DS = 5
T0 = 1_700_000_000_000_000_000


def _stamp(k: int) -> Time:
    return Time(sec=2000 + k, nanosec=500)


def _raw(image: np.ndarray, encoding: str, k: int) -> Image:
    message = Image(header=Header(frame_id="cam", stamp=_stamp(k)), height=image.shape[0], width=image.shape[1],
                    encoding=encoding, is_bigendian=0)
    rows = image.reshape(image.shape[0], -1).view(np.uint8)
    message.step, message.data = rows.shape[1], rows.tobytes()
    return message


def _camera(processes, ros_env, *extra, name="camera_node"):
    return processes.start([sys.executable, "-m", "salience_ros.nodes.camera_node", "--ros-args",
                            "--params-file", "config/camera_node.yaml", "-r", f"__node:={name}",
                            "-p", "input_depth:=500", *extra],
                           env=ros_env, ready="ready:", timeout=60, name=name)


# -- camera node ----------------------------------------------------------------------------------

def test_camera_node_skips_every_kind_of_bad_image_and_keeps_the_good(rclpy_context, ros_env, processes):
    camera = _camera(processes, ros_env, "-p", "max_pixels:=100000")
    probe = Probe(rclpy_context)
    frames = probe.record(Image, "/salience/frame")
    publisher = probe.node.create_publisher(Image, "/camera/image_raw", RELIABLE)
    probe.connected(publisher, "/salience/frame")
    rng = np.random.default_rng(5)
    messages, good = [], []
    bad_kinds = {}

    def add_bad(message, reason):
        messages.append(message)
        bad_kinds[reason] = bad_kinds.get(reason, 0) + 1

    for k in range(40):
        if k % 3 == 0:  # a good rgb8 image
            image = rng.integers(0, 256, (120, 160, 3), dtype=np.uint8)
            messages.append(_raw(image, "rgb8", k))
            good.append((k, image))
            continue
        variant = k % 8
        if variant == 1:
            short = _raw(rng.integers(0, 256, (120, 160, 3), dtype=np.uint8), "rgb8", k)
            short.data = short.data[:30]
            add_bad(short, "data has 30 bytes")
        elif variant == 2:
            add_bad(_raw(rng.integers(0, 256, (120, 160, 2), dtype=np.uint8), "yuv422", k), "unsupported encoding 'yuv422'")
        elif variant == 3:
            add_bad(_raw(np.full((120, 160), np.nan, np.float32), "32FC1", k), "unsupported encoding '32FC1'")
        elif variant == 4:
            add_bad(Image(header=Header(stamp=_stamp(k)), encoding="mono8", height=0, width=160, step=160),
                    "zero size")
        elif variant == 5:  # 400 x 300 = 120 000 pixels > max_pixels 100 000 (data never looked at)
            add_bad(Image(header=Header(stamp=_stamp(k)), encoding="mono8", height=300, width=400, step=400,
                          data=b"\0" * 16), "exceeds the limit of 100000 pixels")
        elif variant == 6:
            add_bad(Image(header=Header(stamp=_stamp(k)), encoding="rgb8", height=2, width=100, step=10,
                          data=b"\0" * 20), "step 10 is shorter")
        else:
            add_bad(_raw(rng.integers(0, 256, (120, 160), dtype=np.uint8), "bayer_rggb8", k),
                    "unsupported encoding 'bayer_rggb8'")
    probe.publish_all(publisher, messages)
    assert probe.spin_until(lambda: len(frames) == len(good), 30), camera.output
    assert [f.header.stamp.sec for f in frames] == [2000 + k for k, _ in good]
    for frame, (_, image) in zip(frames, good):
        assert np.array_equal(image_to_array(frame), preprocess(image, options=PreprocessOptions()))
    # one log line per kind within 5 s (the first of its kind, with its full reason); the camera
    # node's kind is the reason's first words, so all unsupported encodings are one kind
    warnings = [line for line in camera.output.splitlines() if "skipped image" in line]
    kinds = ["): data has", "): unsupported encoding", "): image has zero size", "exceeds the limit", "): step"]
    assert len(warnings) == len(kinds), warnings
    for kind in kinds:
        assert sum(kind in line for line in warnings) == 1, (kind, warnings)
    first_encoding = next(r for r in bad_kinds if r.startswith("unsupported encoding"))
    for reason in bad_kinds:
        if not reason.startswith("unsupported encoding") or reason == first_encoding:
            assert any(reason in line for line in warnings), (reason, warnings)
    assert camera.returncode is None  # still running
    assert camera.stop() == 0
    assert f"published {len(good)} frames, skipped {sum(bad_kinds.values())} bad images" in camera.output


def _malformed_mixed_bag(source: Path, target: Path) -> tuple[Path, list[int], list[int], list]:
    """The malformed bag's Image and CompressedImage messages interleaved with good ones."""
    with open_bag(source) as bag:
        bad = {m.msgtype: [] for m in bag.messages()}
        for m in bag.messages():
            bad[m.msgtype].append(m.rawdata)
    bad_images, bad_compressed = bad["sensor_msgs/msg/Image"], bad["sensor_msgs/msg/CompressedImage"]
    assert len(bad_images) == len(bad_compressed) == 2
    rng = np.random.default_rng(9)
    records, good_raw, good_compressed, images = [], [], [], []
    for k in range(12):
        t = T0 + k * 40_000_000
        image = rng.integers(0, 256, (96, 128, 3), dtype=np.uint8)
        images.append(image)
        header = Header(frame_id="good", stamp=Time(sec=3000 + k, nanosec=0))
        message = _raw(image, "rgb8", 0)
        message.header = header
        records.append(("/test/sensor_msgs/image", "sensor_msgs/msg/Image", t, bytes(serialize_message(message))))
        good_raw.append(3000 + k)
        png = CompressedImage(header=header, format="png", data=cv2.imencode(".png", image[..., ::-1])[1].tobytes())
        records.append(("/test/sensor_msgs/compressed_image", "sensor_msgs/msg/CompressedImage", t + 1_000_000,
                        bytes(serialize_message(png))))
        good_compressed.append(3000 + k)
        if k in (2, 7):  # the malformed messages, as recorded, between good ones
            j = 0 if k == 2 else 1
            records.append(("/test/sensor_msgs/image", "sensor_msgs/msg/Image", t + 2_000_000, bad_images[j]))
            records.append(("/test/sensor_msgs/compressed_image", "sensor_msgs/msg/CompressedImage", t + 3_000_000,
                            bad_compressed[j]))
    return write_bag(target, records), good_raw, good_compressed, images


@needs_shared_data("malformed_bags")
@pytest.mark.parametrize("name", ["test_bag_mcap", "test_bag_sqlite3"])
def test_malformed_bag_replayed_into_camera_nodes(name, tmp_path, rclpy_context, ros_env, processes):
    bag, good_raw, good_compressed, images = _malformed_mixed_bag(MALFORMED / name, tmp_path / "mixed")
    raw_camera = _camera(processes, ros_env, "-p", "input_topic:=/camera/image_raw")
    compressed_camera = _camera(processes, ros_env, "-p", "input_topic:=/camera/compressed", "-p",
                                "input_type:=compressed", "-p", "output_topic:=/salience/frame_compressed",
                                name="camera_compressed")
    probe = Probe(rclpy_context)
    raw_frames = probe.record(Image, "/salience/frame")
    compressed_frames = probe.record(Image, "/salience/frame_compressed")
    # the replay waits for the cameras' subscriptions, not for ours to the cameras: match those first
    assert probe.spin_until(lambda: probe.node.count_publishers("/salience/frame") >= 1
                            and probe.node.count_publishers("/salience/frame_compressed") >= 1, 20)
    probe.spin_until(lambda: False, 0.5)  # let the cameras' side of the match settle too
    replay = processes.start(
        [sys.executable, "-m", "salience_ros.nodes.replay_node", str(bag), "--no-clock", "--wait-for-subscribers",
         "20", "--remap", "/test/sensor_msgs/image:=/camera/image_raw",
         "/test/sensor_msgs/compressed_image:=/camera/compressed"], env=ros_env, name="replay")
    assert probe.spin_until(lambda: replay.returncode is not None and len(raw_frames) == len(good_raw)
                            and len(compressed_frames) == len(good_compressed), 40), \
        raw_camera.output + compressed_camera.output + replay.output
    assert replay.wait(10) == 0
    assert [f.header.stamp.sec for f in raw_frames] == good_raw
    assert [f.header.stamp.sec for f in compressed_frames] == good_compressed
    for frame, image in zip(raw_frames, images):
        assert np.array_equal(image_to_array(frame), preprocess(image, options=PreprocessOptions()))
    raw_camera.wait_for_line(r"data has 30 bytes, rgb8 640x480", timeout=5)
    compressed_camera.wait_for_line(r"compressed data \(10 bytes, format 'jpeg'\) is not a decodable", timeout=5)
    assert raw_camera.returncode is None and compressed_camera.returncode is None
    assert raw_camera.stop() == 0 and compressed_camera.stop() == 0
    assert f"published {len(good_raw)} frames, skipped 2 bad images" in raw_camera.output
    assert f"published {len(good_compressed)} frames, skipped 2 bad images" in compressed_camera.output


# -- seqslam node ---------------------------------------------------------------------------------

def _seqslam(processes, ros_env, *extra):
    return processes.start(
        [sys.executable, "-m", "salience_ros.nodes.seqslam_node", "--ros-args", "--params-file",
         "config/seqslam_node.yaml", "-p", f"reference_frames:={PLACES}", "-p", f"ds:={DS}", *extra],
        env=ros_env, ready="ready:", timeout=60, name="seqslam")


def _route():
    places = place_images(PLACES, seed=81)
    return processed(places), processed(revisit(places, seed=82, noisy_rows=slice(11, 32)))


def _core(templates, queries, mask=None):
    matcher = SeqSLAMMatcher(RegionGrid(32, 64), options=SeqSLAMOptions(ds=DS),
                             mask=np.ones(18) if mask is None else mask)
    matcher.load_templates(templates)
    return [matcher.match(q) for q in queries]


def _frame(image, sec: int, nanosec: int = 0) -> Image:
    return mono8_message(Image, image, header=Header(frame_id="cam", stamp=Time(sec=sec, nanosec=nanosec)))


class MappedProbe(NamedTuple):
    probe: Probe
    candidates: list            # PointStamped from /place_match/candidates, as they arrive
    publisher: object           # Image publisher on /salience/frame
    templates: np.ndarray
    queries: np.ndarray


def _send_route_map(rclpy_context, qos: QoSProfile = RELIABLE) -> MappedProbe:
    """A probe connected to a SeqSLAM node (frames in, candidates out) that has sent it the route's
    templates (stamps 100 on); the queries are the caller's to send."""
    probe = Probe(rclpy_context)
    candidates = probe.record(PointStamped, "/place_match/candidates")
    publisher = probe.node.create_publisher(Image, "/salience/frame", qos)
    probe.connected(publisher, "/place_match/candidates")
    templates, queries = _route()
    probe.publish_all(publisher, [_frame(t, 100 + k) for k, t in enumerate(templates)])
    return MappedProbe(probe, candidates, publisher, templates, queries)


def test_seqslam_skips_nan_and_bad_frames_and_matches_odd_stamps_in_arrival_order(rclpy_context, ros_env,
                                                                                 processes):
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
            messages.append(Image(header=Header(stamp=_stamp(k)), height=32, width=64, encoding="32FC1",
                                  is_bigendian=0, step=256, data=nan.tobytes()))
        if k % 6 == 4:
            messages.append(_frame(np.zeros((16, 32), np.uint8), 900 + k))  # not the map's size
    probe.publish_all(publisher, messages)
    assert probe.spin_until(lambda: len(candidates) == PLACES, 30), seqslam.output
    expected = _core(templates, queries)
    assert [int(c.point.x) for c in candidates] == [e.template_index for e in expected]
    assert np.allclose([c.point.y for c in candidates], [e.score for e in expected], rtol=1e-4)
    assert [c.header.stamp.sec for c in candidates] == stamps  # headers as published, in arrival order
    assert [int(c.point.z) for c in candidates] == list(range(PLACES))
    bad_nan = int(np.count_nonzero(~np.isfinite(nan)))
    seqslam.wait_for_line(rf"32FC1 frame with {bad_nan} NaN/inf of 2048 values: expected a mono8", timeout=5)
    seqslam.wait_for_line(r"frame is 32x16, the map's are 64x32", timeout=5)
    seqslam.wait_for_line(r"\(duplicate, 1 so far\): matched in arrival order", timeout=5)
    seqslam.wait_for_line(r"is older than the previous .* \(out of order, 1 so far\)", timeout=5)
    assert seqslam.returncode is None
    assert seqslam.stop() == 0
    skipped = sum(1 for k in range(PLACES) if k % 6 in (3, 4))
    assert f"{skipped} skipped, 1 duplicate and 1 out-of-order stamps" in seqslam.output  # 501 again; 499 < 504


def _invalid_masks(seed: int) -> list[tuple[Parameter, str]]:
    rng = random.Random(seed)
    masks = []
    for _ in range(4):
        length = rng.choice([n for n in range(0, 40) if n != 18])
        masks.append((Parameter("mask", Parameter.Type.DOUBLE_ARRAY, [rng.uniform(0.1, 2)] * length),
                      f"mask has {length} weights, expected 18" if length else "mask"))
    for bad, word in [(float("nan"), "NaN"), (float("inf"), "inf"), (-float("inf"), "inf"), (-0.5, ">= 0")]:
        for _ in range(2):
            weights = [rng.uniform(0.1, 2) for _ in range(18)]
            weights[rng.randrange(18)] = bad
            masks.append((Parameter("mask", Parameter.Type.DOUBLE_ARRAY, weights), word))
    masks.append((Parameter("mask", Parameter.Type.DOUBLE_ARRAY, [0.0] * 18), "all zero"))
    masks.append((Parameter("mask", Parameter.Type.INTEGER_ARRAY, [1] * 18), "type"))
    masks.append((Parameter("mask", Parameter.Type.STRING, "1,1,1"), "type"))
    masks.append((Parameter("mask", Parameter.Type.DOUBLE, 1.0), "type"))
    masks.append((Parameter("mask", Parameter.Type.BOOL_ARRAY, [True] * 18), "type"))
    masks.append((Parameter("mask_file", Parameter.Type.STRING, "/nonexistent/mask.npy"), "mask"))
    rng.shuffle(masks)
    return masks


def test_invalid_masks_while_frames_flow_are_rejected_and_matching_goes_on(rclpy_context, ros_env, processes):
    seqslam = _seqslam(processes, ros_env)
    probe, candidates, publisher, templates, queries = _send_route_map(rclpy_context)
    client = probe.node.create_client(SetParameters, "/seqslam_node/set_parameters")
    assert client.wait_for_service(timeout_sec=10.0)
    masks = _invalid_masks(seed=2024)
    pending = []
    for k, query in enumerate(queries):  # a request between every frame, answered while frames flow
        probe.publish_all(publisher, [_frame(query, 500 + k)])
        if k < len(masks):
            request = SetParameters.Request(parameters=[masks[k][0].to_parameter_msg()])
            pending.append((masks[k], client.call_async(request)))
    assert probe.spin_until(lambda: all(f.done() for _, f in pending) and len(candidates) == PLACES, 30), \
        seqslam.output
    for (parameter, word), future in pending:
        result = future.result().results[0]
        assert not result.successful, f"{parameter.name}={parameter.value!r} was accepted"
        assert word in result.reason, (parameter.value, result.reason)
    expected = _core(templates, queries)  # the old (uniform) mask throughout
    assert [int(c.point.x) for c in candidates] == [e.template_index for e in expected]
    assert np.allclose([c.point.y for c in candidates], [e.score for e in expected], rtol=1e-4)
    assert [int(c.point.z) for c in candidates] == list(range(PLACES))  # no frame lost
    assert "mask updated" not in seqslam.output
    assert seqslam.returncode is None


# -- learner node ---------------------------------------------------------------------------------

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
