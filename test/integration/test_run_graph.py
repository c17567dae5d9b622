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
`salience-ros run`: the whole graph on real bags, as separate processes over DDS.

Child processes get the project's localhost Fast DDS profile (FASTRTPS_DEFAULT_PROFILES_FILE,
ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT) and a domain id of their own via ``ros_env``.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from salience_ros.io.bags import jazzy_typestore, open_bag
from support.paths import needs_shared_data, REPO_ROOT as ROOT, shared_data
from support.procs import children, running

pytestmark = [pytest.mark.ros, pytest.mark.slow]
NORDLAND = shared_data('nordland')


def _run(arguments, env, timeout=600):
    return subprocess.run(
        [sys.executable, '-m', 'salience_ros.cli', *arguments],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _strict_json(path):
    def refuse(constant):
        raise ValueError(f'{path}: not strict JSON: {constant}')

    return json.loads(path.read_text(), parse_constant=refuse)


def _node_of(runner: subprocess.Popen, node: str, timeout: float) -> int:
    """Wait for the runner's child running ``node``; return its pid."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and runner.poll() is None:
        for pid in children(runner.pid):
            try:
                if node in Path(f'/proc/{pid}/cmdline').read_text():
                    return pid
            except OSError:
                continue
        time.sleep(0.05)
    raise AssertionError(f'no {node} started by the runner within {timeout} s')


def test_bundled_bag_through_the_graph(tmp_path, ros_env):
    runner = subprocess.Popen(
        [
            sys.executable,
            '-m',
            'salience_ros.cli',
            'run',
            '--out',
            str(tmp_path / 'out'),
            '--rate',
            '10',
            '--quiet',
            '--json',
            str(tmp_path / 'figures' / 'run.json'),
        ],
        cwd=ROOT,
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # a busy machine stalls a node for seconds: the camera frozen for 3 s of the 6 s replay
    # (about 300 frames at 10x) loses none of them
    camera = _node_of(runner, 'camera_node', 120)
    _node_of(runner, 'replay_node', 120)
    time.sleep(1.5)
    os.kill(camera, signal.SIGSTOP)
    time.sleep(3.0)
    os.kill(camera, signal.SIGCONT)
    stdout, stderr = runner.communicate(timeout=600)
    result = subprocess.CompletedProcess(runner.args, runner.returncode, stdout, stderr)
    assert result.returncode == 0, result.stdout + result.stderr
    assert '300/300 query frames answered over DDS (0 lost)' in result.stdout
    document = _strict_json(tmp_path / 'figures' / 'run.json')
    printed = [float(v) for v in result.stdout.split('demo_route')[1].split()[:4]]
    assert [
        round(document[k], 3) for k in ('recall_at_100p', 'auc', 'recall_at_1', 'tolerance_m')
    ] == printed
    assert (document['queries'], document['answered'], document['frames_lost']) == (300, 300, 0)
    assert (
        document['exit_status'] == 0
        and document['interrupted'] is None
        and document['learn'] == 0.0
    )
    assert (
        document['mask'] == [1.0] * 18 and document['masks_recorded'] == 1
    )  # no learner: the start-up mask
    assert 'recall@100%P' in result.stdout
    wrong = document['highest_wrong_match']  # recall@100%P 0.197: some match is wrong
    assert wrong['own_frame'] == -1 and 0 <= wrong['reference_frame'] < 300  # localise mode
    assert (
        f"query {wrong['query']} -> template {wrong['template']} (reference frame "
        f"{wrong['reference_frame']}), score {wrong['score']:.3f}" in result.stdout
    )
    store = jazzy_typestore()
    with open_bag(tmp_path / 'out' / 'place_match') as bag:
        assert bag.topics['/place_match/candidates'].count == 300
        candidates = [
            store.deserialize_cdr(raw, t)
            for _, t, _, raw in bag.messages(['/place_match/candidates'])
        ]
        accepted = bag.topics['/place_match'].count if '/place_match' in bag.topics else 0
        poses = [
            store.deserialize_cdr(raw, t) for _, t, _, raw in bag.messages(['/place_match/pose'])
        ]
        markers = [
            store.deserialize_cdr(raw, t)
            for _, t, _, raw in bag.messages(['/place_match/markers'])
        ]
        health = [store.deserialize_cdr(raw, t) for _, t, _, raw in bag.messages(['/diagnostics'])]
    # every node's health recorded (once a second: the last second of frames may come after it)
    names = {status.name for array in health for status in array.status}
    assert {'/camera_node', '/seqslam_node', '/replay_node'} <= names, names
    camera = [
        int({kv.key: kv.value for kv in s.values}['frames_out'])
        for array in health
        for s in array.status
        if s.name == '/camera_node'
    ]
    assert camera == sorted(camera) and 0 < camera[-1] <= 600
    assert len(poses) == accepted and {p.header.frame_id for p in poses} == {
        'map'
    }  # the bag's poses' frame
    assert markers and {m.ns for m in markers[-1].markers} >= {'trajectory', 'matches'}
    assert [int(c.point.z) for c in candidates] == list(range(300))
    # ds 20: the first 19 candidates are partial sequences (score NaN, never accepted), the rest
    # scored
    assert all(np.isnan(c.point.y) for c in candidates[:19]) and all(
        c.point.y >= 0 for c in candidates[19:]
    )
    assert 0 < accepted < 300
    assert (tmp_path / 'out' / 'pr_curve.png').stat().st_size > 1000
    recall_at_1 = float(result.stdout.split('demo_route')[1].split()[2])
    assert recall_at_1 > 0.5


@needs_shared_data('nordland/summer', 'nordland/winter')
def test_nordland_bags_at_10x_equal_the_offline_evaluation(tmp_path, ros_env):
    for season in ('summer', 'winter'):
        made = _run(
            ['bag-from-images', str(NORDLAND / season), '--out', str(tmp_path / season)], ros_env
        )
        assert made.returncode == 0, made.stderr
    offline = _run(
        [
            'evaluate',
            '--reference',
            str(NORDLAND / 'summer'),
            '--query',
            str(NORDLAND / 'winter'),
            '--quiet',
            '--out',
            str(tmp_path / 'offline'),
        ],
        ros_env,
    )
    assert offline.returncode == 0, offline.stderr
    graph = _run(
        [
            'run',
            '--reference-bag',
            str(tmp_path / 'summer'),
            '--bag',
            str(tmp_path / 'winter'),
            '--rate',
            '10',
            '--tolerance-m',
            '2',
            '--quiet',
            '--out',
            str(tmp_path / 'graph'),
        ],
        ros_env,
    )
    assert graph.returncode == 0, graph.stdout + graph.stderr
    assert '2400/2400 query frames answered over DDS (0 lost)' in graph.stdout
    store = jazzy_typestore()
    with open_bag(tmp_path / 'graph' / 'place_match') as bag:
        live = [
            store.deserialize_cdr(raw, t)
            for _, t, _, raw in bag.messages(['/place_match/candidates'])
        ]
    rows = list(csv.DictReader(open(tmp_path / 'offline' / 'matches.csv')))
    assert [int(c.point.z) for c in live] == list(range(2400))
    assert [int(c.point.x) for c in live] == [int(r['template']) for r in rows]
    live_scores = np.array([c.point.y for c in live])
    offline_scores = np.array([float(r['score']) for r in rows])
    differ = np.flatnonzero(
        ~np.isclose(live_scores, offline_scores, rtol=1e-4, atol=1e-5, equal_nan=True)
    )
    assert differ.size == 0, (differ[:10], live_scores[differ[:10]], offline_scores[differ[:10]])


# The learner in the graph: test_learner_graph.py (its guard deciding every push) and test_demo.py.


def test_sigterm_to_the_runner_stops_its_nodes_first(tmp_path, ros_env, processes):
    runner = processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.cli',
            'run',
            '--out',
            str(tmp_path / 'out'),
            '--rate',
            '1',
        ],
        env=ros_env,
        ready=r'demo_route: (starting|bag time)',
        timeout=120,
        name='runner',
    )
    nodes = children(runner.pid)
    assert len(nodes) == 3, (
        runner.output
    )  # seqslam, camera, replay: each in a process group of its own
    assert all(os.getpgid(pid) == pid for pid in nodes)
    os.kill(runner.pid, signal.SIGTERM)  # the runner alone, not its group
    assert runner.wait(60) == 128 + signal.SIGTERM  # 143, the shell's convention (README)
    deadline = time.monotonic() + 10
    while any(running(pid) for pid in nodes) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(running(pid) for pid in nodes), runner.output


def test_a_parameter_out_of_range_is_one_error_and_exit_2_before_any_node_starts(
    tmp_path, ros_env
):
    result = subprocess.run(
        [
            sys.executable,
            '-m',
            'salience_ros.cli',
            'run',
            '--out',
            str(tmp_path / 'out'),
            '-p',
            'ds:=0',
            '--quiet',
        ],
        cwd=ROOT,
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2, result.stdout + result.stderr
    assert (
        result.stderr
        == 'salience-ros run: error: -p ds:=0: seqslam_node parameter ds = 0 is outside 1..1000\n'
    )
    assert 'graph on ROS domain' not in result.stdout and not (tmp_path / 'out').exists()
