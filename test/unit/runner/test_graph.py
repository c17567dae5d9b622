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
``runner/graph.py``, the one description of the node graph.

It agrees with the nodes and their parameter files, the runner's command lines come from it, and
the launch file is a loop over it.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest
from salience_ros.runner import graph
from support.paths import REPO_ROOT as ROOT
import yaml

LAUNCH = ROOT / 'launch' / 'salience_graph.launch.py'


def _section(node: graph.GraphNode) -> dict:
    return yaml.safe_load((ROOT / 'config' / node.params_file).read_text())[node.name][
        'ros__parameters'
    ]


@pytest.mark.parametrize('node', graph.NODES, ids=lambda n: n.name)
def test_each_node_matches_its_module_and_parameter_file(node):
    module = importlib.import_module(node.module)
    assert getattr(module, 'NAME', getattr(module, 'NODE_NAME', None)) == node.name
    assert node.executable == node.name and node.module.endswith('.' + node.name)
    parameters = _section(node)
    for name in [*node.per_run, *node.fixed, *node.launch_arguments]:
        assert name == 'use_sim_time' or name.startswith('qos_overrides.') or name in parameters, (
            node.name,
            name,
        )
    assert set(node.launch_arguments.values()) <= set(graph.LAUNCH_ARGUMENTS)


def test_topics_are_the_parameter_files_topics_and_connect():
    camera, seqslam, learner = (_section(n) for n in (graph.CAMERA, graph.SEQSLAM, graph.LEARNER))
    # the nodes' names are relative; the graph's are resolved in / (where run starts it)
    assert camera['input_topic'] == 'image_raw'  # the conventional input, remapped by the graph
    camera_input = '/' + graph.CAMERA.fixed['input_topic']
    assert graph.CAMERA.subscribes == (camera_input,) == (graph.IMAGE_TOPIC,)
    assert graph.CAMERA.publishes == ('/' + camera['output_topic'], graph.DIAGNOSTICS_TOPIC)
    assert graph.CAMERA.publishes[0] == graph.FRAME_TOPIC
    pose_topic = '/' + graph.SEQSLAM.fixed['pose_topic']
    assert graph.SEQSLAM.subscribes == ('/' + seqslam['frame_topic'], pose_topic)
    assert pose_topic == graph.GROUND_TRUTH_TOPIC  # template poses in a run
    truth = '/' + learner['ground_truth_topic']
    assert graph.LEARNER.subscribes == ('/' + learner['frame_topic'], truth)
    for section in (camera, seqslam, learner):
        names = [v for k, v in section.items() if k.endswith(('_topic', '_node'))]
        assert not any(str(v).startswith('/') for v in names)
    assert set(graph.RECORDED) <= set(graph.SEQSLAM.publishes)
    published = {topic for node in graph.NODES for topic in node.publishes}
    for node in graph.NODES:
        assert set(node.subscribes) <= published, node.name


def test_the_pipeline_of_a_run():
    assert graph.pipeline(learn=False) == (graph.SEQSLAM, graph.CAMERA)
    assert graph.pipeline(learn=True) == (graph.SEQSLAM, graph.CAMERA, graph.LEARNER)
    assert all(not n.replay for n in graph.pipeline(learn=True)) and graph.REPLAY.replay


def test_ros_arguments_follow_the_description(tmp_path):
    config = tmp_path / 'config'
    extra = tmp_path / 'mine.yaml'
    assert graph.ros_arguments(
        graph.SEQSLAM,
        config=config,
        values={'reference_frames': 300},
        params_files=[extra],
        overrides=['ds:=10'],
    ) == [
        '--ros-args',
        '--params-file',
        str(config / 'seqslam_node.yaml'),
        '--params-file',
        str(extra),
        '-p',
        'reference_frames:=300',
        '-p',
        'pose_topic:=ground_truth/pose',
        '-p',
        'ds:=10',
    ]
    assert graph.ros_arguments(
        graph.REPLAY,
        config=config,
        values={'bag_path': Path('/b'), 'rate': 5.0, 'topics': [graph.IMAGE_TOPIC]},
    ) == [
        '--ros-args',
        '--params-file',
        str(config / 'replay_node.yaml'),
        '-p',
        'bag_path:=/b',
        '-p',
        'rate:=5.0',
        '-p',
        "topics:=['/camera/image_raw']",
        '-p',
        'wait_for_subscribers:=30.0',
        '-p',
        'publish_clock:=true',
    ]
    with pytest.raises(ValueError, match='ds not among its per-run parameters'):
        graph.ros_arguments(graph.SEQSLAM, config=config, values={'ds': 10})


def test_launch_file_is_a_loop_over_the_description():
    tree = ast.parse(LAUNCH.read_text())
    imports = [
        (n.module, [a.name for a in n.names])
        for n in ast.walk(tree)
        if isinstance(n, ast.ImportFrom)
    ]
    assert ('salience_ros.runner', ['graph']) in imports
    loops = [
        n
        for n in ast.walk(tree)
        if isinstance(n, ast.For) and ast.unparse(n.iter) == 'graph.NODES'
    ]
    assert len(loops) == 1
    calls = [
        n for n in ast.walk(loops[0]) if isinstance(n, ast.Call) and ast.unparse(n.func) == 'Node'
    ]
    assert len(calls) == 1
    keywords = {k.arg: ast.unparse(k.value) for k in calls[0].keywords}
    assert keywords['name'] == 'node.name' and keywords['executable'] == 'node.executable'
    declared = [
        n
        for n in ast.walk(tree)
        if isinstance(n, ast.Call) and ast.unparse(n.func) == 'DeclareLaunchArgument'
    ]
    assert len(declared) == 1 and 'graph.LAUNCH_ARGUMENTS' in ast.unparse(tree)
    # no node, executable or parameter file of its own
    literals = {
        n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
    }
    own = {
        value for node in graph.NODES for value in (node.name, node.executable, node.params_file)
    }
    assert not literals & own and not any(text.endswith('.yaml') for text in literals)


def test_graph_and_supervisor_import_neither_rclpy_nor_launch():
    for name in ('graph', 'supervisor'):
        tree = ast.parse((ROOT / 'salience_ros' / 'runner' / f'{name}.py').read_text())
        modules = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        modules |= {n.module or '' for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert not {m for m in modules if m.split('.')[0] in ('rclpy', 'launch', 'launch_ros')}, (
            name
        )
