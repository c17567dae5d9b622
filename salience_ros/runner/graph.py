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
The node graph, described once.

``salience-ros run`` and ``launch/salience_graph.launch.py`` follow it.

Each :class:`GraphNode` names a node, how it is started (``python -m`` module, ``ros2 run``
executable), its parameter file in ``config/``, the parameters set on top of that file, the
topics it publishes and subscribes (resolved in the root namespace, where ``run`` starts the
graph: the nodes' names are relative, a namespace moves them all), and whether it runs only with
the learner. Plain data: no rclpy, no launch package (the launch file imports this module).

replay -> ``/camera/image_raw`` -> camera_node -> ``/salience/frame`` -> seqslam_node ->
``/place_match``, ``/place_match/candidates``, ``/salience/mask``, ``/place_match/pose``,
``/place_match/image``, ``/place_match/markers``; ``/ground_truth/pose`` -> seqslam_node (template
poses); with the learner also ``/ground_truth/pose`` -> learner_node -> seqslam_node's ``mask``
parameter.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..io.share import PACKAGE_NAME as PACKAGE  # noqa: F401 - the launch file reads it here

#: The bags' topics (recorded absolute; the replay lands them in its namespace).
IMAGE_TOPIC = '/camera/image_raw'
GROUND_TRUTH_TOPIC = '/ground_truth/pose'
CLOCK_TOPIC = '/clock'
FRAME_TOPIC = '/salience/frame'
MATCH_TOPIC = '/place_match'
CANDIDATES_TOPIC = '/place_match/candidates'
MASK_TOPIC = '/salience/mask'
LEARNED_MASK_TOPIC = '/salience/learned_mask'
MATCH_POSE_TOPIC = '/place_match/pose'
MATCH_IMAGE_TOPIC = '/place_match/image'
MATCH_MARKERS_TOPIC = '/place_match/markers'
#: Every node's health (absolute: the status names tell the nodes apart).
DIAGNOSTICS_TOPIC = '/diagnostics'

#: What the runner records to ``OUT/place_match``: topic -> message type.
RECORDED = {
    MATCH_TOPIC: 'geometry_msgs/msg/PointStamped',
    CANDIDATES_TOPIC: 'geometry_msgs/msg/PointStamped',
    MASK_TOPIC: 'std_msgs/msg/Float32MultiArray',
    MATCH_POSE_TOPIC: 'geometry_msgs/msg/PoseWithCovarianceStamped',
    MATCH_MARKERS_TOPIC: 'visualization_msgs/msg/MarkerArray',
    DIAGNOSTICS_TOPIC: 'diagnostic_msgs/msg/DiagnosticArray',
}


@dataclass(frozen=True)
class GraphNode:
    """
    One node of the graph.

    ``fixed``: parameters set to these values wherever the graph is started (runner and launch
    file). ``per_run``: parameters the runner sets from its options, in this order.
    ``launch_arguments``: parameter -> the launch argument that sets it in the launch file.
    ``replay``: plays one bag and exits (started once per bag, after the others are up).
    """

    name: str
    module: str
    executable: str
    params_file: str
    publishes: tuple[str, ...]
    subscribes: tuple[str, ...]
    fixed: Mapping[str, object] = field(default_factory=dict)
    per_run: tuple[str, ...] = ()
    launch_arguments: Mapping[str, str] = field(default_factory=dict)
    learner_only: bool = False
    replay: bool = False

    @property
    def label(self) -> str:
        """Short name for log prefixes and messages (``seqslam`` for ``seqslam_node``)."""
        return self.name.removesuffix('_node')


def relative(topic: str) -> str:
    """Return ``topic`` as a node parameter names it: ``/a/b`` -> ``a/b``."""
    return topic.lstrip('/')


def reliable_input(topic: str) -> str:
    """
    Return the parameter that makes a sensor input on ``topic`` (resolved) reliable.

    ``run`` sets it, so that the replay loses no frame (the nodes' default is best effort).
    """
    return f'qos_overrides.{topic}.subscription.reliability'


SIM_TIME = {'use_sim_time': 'use_sim_time'}  #: parameter -> launch argument

CAMERA = GraphNode(
    name='camera_node',
    module='salience_ros.nodes.camera_node',
    executable='camera_node',
    params_file='camera_node.yaml',
    publishes=(FRAME_TOPIC, DIAGNOSTICS_TOPIC),
    subscribes=(IMAGE_TOPIC,),
    fixed={'input_topic': relative(IMAGE_TOPIC)},
    per_run=('input_depth', 'use_sim_time', reliable_input(IMAGE_TOPIC)),
    launch_arguments=SIM_TIME,
)
SEQSLAM = GraphNode(
    name='seqslam_node',
    module='salience_ros.nodes.seqslam_node',
    executable='seqslam_node',
    params_file='seqslam_node.yaml',
    publishes=(
        MATCH_TOPIC,
        CANDIDATES_TOPIC,
        MASK_TOPIC,
        MATCH_POSE_TOPIC,
        MATCH_IMAGE_TOPIC,
        MATCH_MARKERS_TOPIC,
        DIAGNOSTICS_TOPIC,
    ),
    subscribes=(FRAME_TOPIC, GROUND_TRUTH_TOPIC),
    fixed={'pose_topic': relative(GROUND_TRUTH_TOPIC)},
    per_run=('reference_frames', 'map_path', 'use_sim_time', reliable_input(GROUND_TRUTH_TOPIC)),
    launch_arguments={'reference_frames': 'reference_frames', **SIM_TIME},
)
LEARNER = GraphNode(
    name='learner_node',
    module='salience_ros.nodes.learner_node',
    executable='learner_node',
    params_file='learner_node.yaml',
    publishes=(LEARNED_MASK_TOPIC, DIAGNOSTICS_TOPIC),
    subscribes=(FRAME_TOPIC, GROUND_TRUTH_TOPIC),
    per_run=(
        'reference_frames',
        'match_tolerance_m',
        'update_period',
        'supervision',
        'use_sim_time',
        reliable_input(GROUND_TRUTH_TOPIC),
    ),
    launch_arguments={'reference_frames': 'reference_frames', **SIM_TIME},
    learner_only=True,
)
REPLAY = GraphNode(
    name='replay_node',
    module='salience_ros.nodes.replay_node',
    executable='replay_node',
    params_file='replay_node.yaml',
    publishes=(IMAGE_TOPIC, GROUND_TRUTH_TOPIC, CLOCK_TOPIC, DIAGNOSTICS_TOPIC),
    subscribes=(),
    fixed={'wait_for_subscribers': 30.0, 'publish_clock': True},
    per_run=('bag_path', 'rate', 'qos_depth', 'topics'),
    launch_arguments={'bag_path': 'bag', 'rate': 'rate'},
    replay=True,
)

#: What ``run`` sets on each node that has it: bag time, and the replayed sensor inputs reliable
#: (the nodes' default is best effort), so that no frame is lost.
RUN_VALUES = {
    'use_sim_time': True,
    reliable_input(IMAGE_TOPIC): 'reliable',
    reliable_input(GROUND_TRUTH_TOPIC): 'reliable',
}


def run_values(node: GraphNode) -> dict:
    """Return the :data:`RUN_VALUES` of ``node``'s per-run parameters."""
    return {name: value for name, value in RUN_VALUES.items() if name in node.per_run}


#: Every node, in start order.
NODES = (CAMERA, SEQSLAM, LEARNER, REPLAY)

#: Launch file arguments: name -> (default, description). ``bag`` empty: no replay;
#: ``learn`` true: the learner runs too.
LAUNCH_ARGUMENTS = {
    'bag': ('', 'rosbag2 bag to replay (empty: none)'),
    'reference_frames': ('0', 'the first N frames become the map (localise mode)'),
    'rate': ('1.0', 'replay speed factor'),
    'learn': ('false', 'also run the UCS learner node'),
    'use_sim_time': (
        'false',
        'the nodes follow /clock: set true with bag:=PATH (the replay publishes /clock); '
        'without a /clock publisher their timers never fire',
    ),
}


#: The learner under loop-closure supervision: seqslam_node's candidates instead of ground truth.
LOOP_CLOSURE_LEARNER = replace(LEARNER, subscribes=(FRAME_TOPIC, CANDIDATES_TOPIC))


def pipeline(*, learn: bool, supervision: str = 'ground_truth') -> tuple[GraphNode, ...]:
    """Return the nodes that run for the whole graph run (not the replay), seqslam first."""
    learner = LOOP_CLOSURE_LEARNER if supervision == 'loop_closure' else LEARNER
    return tuple(n for n in (SEQSLAM, CAMERA, learner) if learn or not n.learner_only)


def parameter_text(value) -> str:
    """
    Return a parameter value as written after ``-p name:=``.

    YAML: ``true``, ``5.0``, ``['/a']``.
    """
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return (
            '['
            + ', '.join(f"'{v}'" if isinstance(v, str) else parameter_text(v) for v in value)
            + ']'
        )
    return str(value)


def ros_arguments(
    node: GraphNode,
    *,
    config: Path,
    values: Mapping[str, object] | None = None,
    params_files: Iterable[Path] = (),
    overrides: Sequence[str] = (),
) -> list[str]:
    """
    ``--ros-args`` of ``node``.

    Its parameter file, ``params_files``, ``values``, ``fixed``, ``overrides``.

    ``values``: per-run parameters (a subset of ``node.per_run``; others stay as in the files).
    ``overrides``: ``name:=value`` texts, last so they win.
    Raises ValueError naming a value the description does not list for the node.
    """
    values = dict(values or {})
    unknown = sorted(set(values) - set(node.per_run))
    if unknown:
        raise ValueError(
            f'{node.name}: {", ".join(unknown)} not among its per-run parameters '
            f'({", ".join(node.per_run) or "none"})'
        )
    arguments = ['--ros-args', '--params-file', str(Path(config) / node.params_file)]
    for path in params_files:
        arguments += ['--params-file', str(path)]
    for name in node.per_run:
        if name in values:
            arguments += ['-p', f'{name}:={parameter_text(values[name])}']
    for name, value in node.fixed.items():
        arguments += ['-p', f'{name}:={parameter_text(value)}']
    for override in overrides:
        arguments += ['-p', override]
    return arguments
