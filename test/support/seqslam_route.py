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
A SeqSLAM node process mapped with a 30-place synthetic route (the node's robustness tests).

``start_seqslam`` starts a node on ``config/seqslam_node.yaml`` (ds 5) and is the one command line
of the SeqSLAM node tests.  The other names keep the names the tests had when these helpers
lived in ``test_broken_input.py``: the tests bind them with a local import, because the graph tests
of the same file use a 40-place route under the same names (``PLACES``, ``_seqslam``).
"""

from __future__ import annotations

import random
import sys
from typing import NamedTuple

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
import numpy as np
from rclpy.parameter import Parameter
from salience_ros.core.regions import RegionGrid
from salience_ros.core.seqslam import SeqSLAMMatcher, SeqSLAMOptions
from salience_ros.io.image_messages import mono8_message
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from .images import route_pair
from .ros import Probe, RELIABLE

PLACES = 30
DS = 5


def start_seqslam(processes, ros_env, *extra, ready='ready:'):
    """
    Return a seqslam_node child process, once it printed ``ready``.

    ``config/seqslam_node.yaml``, ds 5, then ``extra`` ROS arguments.
    """
    return processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.seqslam_node',
            '--ros-args',
            '--params-file',
            'config/seqslam_node.yaml',
            '-p',
            f'ds:={DS}',
            *extra,
        ],
        env=ros_env,
        ready=ready,
        timeout=60,
        name='seqslam',
    )


def _seqslam(processes, ros_env, *extra):
    """Return a SeqSLAM node that takes the first ``PLACES`` frames it receives as its map."""
    return start_seqslam(processes, ros_env, '-p', f'reference_frames:={PLACES}', *extra)


def _core(templates, queries, mask=None):
    matcher = SeqSLAMMatcher(
        RegionGrid(32, 64),
        options=SeqSLAMOptions(ds=DS),
        mask=np.ones(18) if mask is None else mask,
    )
    matcher.load_templates(templates)
    return [matcher.match(q) for q in queries]


def _frame(image, sec: int, nanosec: int = 0) -> Image:
    return mono8_message(
        Image, image, header=Header(frame_id='cam', stamp=Time(sec=sec, nanosec=nanosec))
    )


class MappedProbe(NamedTuple):
    probe: Probe
    candidates: list  # PointStamped from /place_match/candidates, as they arrive
    publisher: object  # Image publisher on /salience/frame
    templates: np.ndarray
    queries: np.ndarray


def _send_route_map(rclpy_context, qos=RELIABLE) -> MappedProbe:
    """
    Return a probe connected to a SeqSLAM node that has sent it the route's templates.

    Frames in, candidates out; the templates with stamps 100 on; the queries are the caller's to
    send.
    """
    probe = Probe(rclpy_context)
    candidates = probe.record(PointStamped, '/place_match/candidates')
    publisher = probe.node.create_publisher(Image, '/salience/frame', qos)
    probe.connected(publisher, '/place_match/candidates')
    templates, queries = route_pair(PLACES, seed=81)
    probe.publish_all(publisher, [_frame(t, 100 + k) for k, t in enumerate(templates)])
    return MappedProbe(probe, candidates, publisher, templates, queries)


def _invalid_masks(seed: int) -> list[tuple[Parameter, str]]:
    rng = random.Random(seed)
    masks = []
    for _ in range(4):
        length = rng.choice([n for n in range(0, 40) if n != 18])
        masks.append(
            (
                Parameter('mask', Parameter.Type.DOUBLE_ARRAY, [rng.uniform(0.1, 2)] * length),
                f'mask has {length} weights, expected 18' if length else 'mask',
            )
        )
    for bad, word in [
        (float('nan'), 'NaN'),
        (float('inf'), 'inf'),
        (-float('inf'), 'inf'),
        (-0.5, '>= 0'),
    ]:
        for _ in range(2):
            weights = [rng.uniform(0.1, 2) for _ in range(18)]
            weights[rng.randrange(18)] = bad
            masks.append((Parameter('mask', Parameter.Type.DOUBLE_ARRAY, weights), word))
    masks.append((Parameter('mask', Parameter.Type.DOUBLE_ARRAY, [0.0] * 18), 'all zero'))
    masks.append((Parameter('mask', Parameter.Type.INTEGER_ARRAY, [1] * 18), 'type'))
    masks.append((Parameter('mask', Parameter.Type.STRING, '1,1,1'), 'type'))
    masks.append((Parameter('mask', Parameter.Type.DOUBLE, 1.0), 'type'))
    masks.append((Parameter('mask', Parameter.Type.BOOL_ARRAY, [True] * 18), 'type'))
    masks.append((Parameter('mask_file', Parameter.Type.STRING, '/nonexistent/mask.npy'), 'mask'))
    rng.shuffle(masks)
    return masks
