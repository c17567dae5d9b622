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
A 40-second version of ``bench/soak.py`` for CI.

Publisher -> camera_node -> seqslam_node at 30 Hz with 640 x 480 rgb8 frames, localise mode on a
fixed map.

The soak runs as a child process on this test's ``ros_domain_id`` (``ros_env``: the localhost
Fast DDS profile); it samples each node's VmRSS every 5 s.  Asserted: no query frame lost (one
candidate each), no duplicate, and each node's resident memory within 5 % of its value after a
15 s warm-up (the full 30-minute run uses the same 5 % bound after a 60 s warm-up), latency p95
bounded (a generous 250 ms: the point is that frames are not queueing up).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from support.paths import REPO_ROOT as REPO

pytestmark = [pytest.mark.ros, pytest.mark.slow]
SECONDS = 40  #: the soak's length (the suite's time)


def test_soak_40_s_no_frame_lost_and_memory_flat(ros_env, ros_domain_id, tmp_path):
    out = tmp_path / 'soak.json'
    done = subprocess.run(
        [
            sys.executable,
            str(REPO / 'bench' / 'soak.py'),
            '--minutes',
            str(SECONDS / 60),
            '--sample-period',
            '5',
            '--warmup',
            '15',
            '--domain-id',
            str(ros_domain_id),
            '--log-dir',
            str(tmp_path / 'logs'),
            '--json',
            str(out),
        ],
        env=ros_env,
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=150,
    )
    assert out.is_file(), done.stdout + done.stderr
    result = json.loads(out.read_text())
    assert result['published'] >= 0.95 * SECONDS * 30, done.stdout
    assert result['lost'] == 0 and result['duplicates'] == 0, done.stdout
    assert result['answered'] == result['queries'] == result['published'] - result['places']
    for name, memory in result['memory'].items():
        assert memory['growth'] < 0.05 and memory['peak_growth'] < 0.05, (
            name,
            memory,
            done.stdout,
        )
    assert result['latency_ms']['p95'] < 250, done.stdout
    assert done.returncode == 0, done.stdout + done.stderr
