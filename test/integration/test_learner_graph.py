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
