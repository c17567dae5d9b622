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
`salience-ros run --learn`.

The learner node in the whole graph, its guard deciding every push to seqslam_node.

Child processes get the project's localhost Fast DDS profile (FASTRTPS_DEFAULT_PROFILES_FILE,
ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT) and a domain id of their own via ``ros_env``.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest
from salience_ros.io.bags import jazzy_typestore, open_bag
from support.paths import REPO_ROOT as ROOT

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _run(arguments, env, timeout=600):
    return subprocess.run(
        [sys.executable, '-m', 'salience_ros.cli', *arguments],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _weights(line: str) -> list[float]:
    return [float(v) for v in line.split(': [')[1].rstrip(']').split(', ')]


def test_guarded_pushes_reach_seqslam_while_frames_flow(tmp_path, ros_env):
    # The bundled bag has 300 query frames: a 60-frame validation window leaves 240 to replay. With
    # guard_margin 0 a blend no worse on both figures is pushed, so pushes are likely; whether any
    # happens is the guard's call, and each must be one it decided.
    params = tmp_path / 'learner.yaml'
    params.write_text(
        'learner_node:\n  ros__parameters:\n    validation_frames: 60\n    min_training_frames: '
        '50\n'
        '    guard_margin: 0.0\n'
        '    settle_change: 1.0\n'  # no warm-up: the guard runs within the short bag
    )
    result = _run(
        [
            'run',
            '--out',
            str(tmp_path / 'out'),
            '--rate',
            '5',
            '--learn',
            '2',
            '--params-file',
            str(params),
            '--quiet',
        ],
        ros_env,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert '300/300 query frames answered over DDS (0 lost)' in result.stdout
    learner = [
        line for line in result.stderr.splitlines() if line.lstrip().startswith('[learner]')
    ]
    guards = [
        k for k, line in enumerate(learner) if 'mask push guard on 60 validation frames' in line
    ]
    pushes = [
        k for k, line in enumerate(learner) if 'mask pushed to /seqslam_node (accepted)' in line
    ]
    assert guards, result.stderr
    for k in pushes:  # every push is the one the guard's evaluation before it decided
        decided = max(g for g in guards if g < k)
        assert '-> pushing blend' in learner[decided], learner[decided]
    store = jazzy_typestore()
    with open_bag(tmp_path / 'out' / 'place_match') as bag:
        masks = [
            list(store.deserialize_cdr(raw, t).data)
            for _, t, _, raw in bag.messages(['/salience/mask'])
        ]
        assert bag.topics['/place_match/candidates'].count == 300
    assert masks[0] == [1.0] * 18  # the start-up mask, then one per accepted push
    assert len(masks) == 1 + len(pushes), (masks, pushes)
    if pushes:
        assert np.allclose(masks[-1], _weights(learner[pushes[-1]]), atol=1e-3)


def test_loop_closure_supervision_runs_without_ground_truth_for_the_learner(tmp_path, ros_env):
    # The learner is given no ground truth: its positions are seqslam_node's confident loop
    # closures. The run still scores with the bag's ground truth.
    params = tmp_path / 'learner.yaml'
    params.write_text(
        'learner_node:\n  ros__parameters:\n    validation_frames: 60\n'
        '    min_training_frames: 50\n    settle_change: 1.0\n'
    )
    result = _run(
        [
            'run',
            '--out',
            str(tmp_path / 'out'),
            '--rate',
            '5',
            '--learn',
            '2',
            '--supervision',
            'loop-closure',
            '--params-file',
            str(params),
            '--quiet',
            '--json',
            str(tmp_path / 'run.json'),
        ],
        ros_env | {'SALIENCE_ROS_DEBUG_ECHO': '1'},
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert '300/300 query frames answered over DDS (0 lost)' in result.stdout
    assert '/place_match/candidates (confident loop closures)' in result.stderr
    final = [line for line in result.stderr.splitlines() if '; loop closures: ' in line]
    assert final, result.stderr
    counts = re.search(r'loop closures: (\d+) confident, (\d+) not, (\d+) lost', final[-1])
    confident, not_confident, lost = (int(v) for v in counts.groups())
    # every query but the last 5 decided (the demo's accepted matches come in short runs: about
    # 20 are confident), none lost
    assert confident >= 5 and (confident + not_confident, lost) == (295, 0), result.stderr
    assert 'no ground truth' not in result.stderr and 'Traceback' not in result.stderr
    assert 0.0 <= json.loads((tmp_path / 'run.json').read_text())['recall_at_100p'] <= 1.0


def test_in_map_mode_every_frame_is_a_template_and_loop_closures_supervise(tmp_path, ros_env):
    # seqslam_node in map mode: the bundled route driven twice is one growing map, its second
    # pass closes loops onto the first; the learner mirrors the map (a template a frame), with the
    # shipped map-mode settings (3 neighbours a side, salience from the frames' order)
    result = _run(
        [
            'run',
            '--out',
            str(tmp_path / 'out'),
            '--rate',
            '10',
            '-p',
            'mode:=map',
            '--learn',
            '2',
            '--supervision',
            'loop-closure',
            '--params-file',
            str(ROOT / 'config' / 'demo_map_learner.yaml'),
            '--quiet',
        ],
        ros_env | {'SALIENCE_ROS_DEBUG_ECHO': '1'},
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert '300/300 query frames answered over DDS (0 lost)' in result.stdout
    # exclude_recent 50: frames 51.. are matched, the first pass's 249 counted apart
    assert 'map mode: 249 reference frames matched against the map as it grew' in result.stdout
    assert 'map mode: every frame a template, the 50 most recent never met' in result.stderr
    final = [line for line in result.stderr.splitlines() if '; loop closures: ' in line][-1]
    taken = re.search(r'(\d+) frames taken \((\d+) templates', final)
    counts = re.search(r'loop closures: (\d+) confident, (\d+) not, (\d+) lost', final)
    # all but the last 3 frames (waiting for their later neighbours) taken, each a template;
    # decided: every matched frame but those 3
    assert taken and int(taken[1]) == int(taken[2]) == 597, final
    confident, not_confident, lost = (int(v) for v in counts.groups())
    assert (confident + not_confident, lost) == (600 - 51 - 3, 0), final
    # every taken frame that met a template beyond the two before it learned the adjacency salience
    assert 'salience from 546 frames in order' in final, final
    assert 'Traceback' not in result.stderr


def test_loop_closure_supervision_without_the_learner_is_refused_before_any_node(
    tmp_path, ros_env
):
    result = _run(
        ['run', '--out', str(tmp_path / 'out'), '--supervision', 'loop-closure'], ros_env
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        'salience-ros run: error: --supervision loop-closure: supervises the learner; give '
        '--learn SECONDS too'
    ]
    assert not (tmp_path / 'out').exists()
