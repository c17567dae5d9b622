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
The refactors keep the figures.

`evaluate` on Nordland both ways and `run` on the bundled bag (the demo's uniform row) give the
values the code gave before them (recorded in test/data/golden_figures.json), to the last digit:
every figure exactly, the matches file byte for byte, every demo candidate ([template, score
rounded to 6 digits or None for NaN, query index]).

Regenerate the record only for a change that is meant to move the figures, and say so. Recorded
from commit 695524b; regenerated for issue 12's start-up rule (item 11: a match from fewer than
ds frames is partial, score NaN, never accepted; the first ds - 1 candidates of each run are
NaN, and AUC and recall@1 no longer count them): only the first 19 scores of each run changed.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import subprocess
import sys

import pytest
from support.paths import needs_shared_data, REPO_ROOT, shared_data

NORDLAND = shared_data('nordland')
GOLDEN = json.loads((REPO_ROOT / 'test' / 'data' / 'golden_figures.json').read_text())
FIGURES = ('tolerance', 'recall_at_100p', 'auc', 'recall_at_1', 'frames')


def _salience_ros(
    *arguments: str, env=None, timeout: float = 600.0
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, '-m', 'salience_ros.cli', *arguments],
        capture_output=True,
        text=True,
        cwd=REPO_ROOT,
        env=env,
        timeout=timeout,
    )


@pytest.mark.slow
@needs_shared_data('nordland/summer', 'nordland/winter')
@pytest.mark.parametrize('reference,query', [('summer', 'winter'), ('winter', 'summer')])
def test_evaluate_on_nordland_gives_the_recorded_figures(tmp_path, reference, query):
    out, figures = tmp_path / 'out', tmp_path / 'figures.json'
    done = _salience_ros(
        'evaluate',
        '--reference',
        str(NORDLAND / reference),
        '--query',
        str(NORDLAND / query),
        '--tolerance',
        '2',
        '0',
        '5',
        '10',
        '--out',
        str(out),
        '--json',
        str(figures),
        '--quiet',
    )
    assert done.returncode == 0, done.stderr
    golden = GOLDEN['nordland'][f'{reference}_to_{query}']
    measured = [
        {k: row[k] for k in FIGURES} for row in json.loads(figures.read_text())['by_tolerance']
    ]
    assert measured == golden['by_tolerance']
    assert (
        hashlib.sha256((out / 'matches.csv').read_bytes()).hexdigest()
        == golden['matches_csv_sha256']
    )


@pytest.mark.ros
@pytest.mark.slow
def test_demo_gives_the_recorded_figures_and_candidates(ros_env, tmp_path):
    from geometry_msgs.msg import PointStamped
    from rclpy.serialization import deserialize_message
    from salience_ros.io.bags import open_bag

    done = _salience_ros(
        'run', '--out', str(tmp_path / 'demo'), env=ros_env
    )  # the demo's uniform row
    assert done.returncode == 0, done.stdout + done.stderr
    row = next(line for line in done.stdout.splitlines() if line.startswith('demo_route '))
    printed = re.findall(r'\d+\.\d+', row)[:3]
    golden = GOLDEN['demo']
    assert printed == [golden['printed'][k] for k in ('recall_at_100p', 'auc', 'recall_at_1')]
    with open_bag(tmp_path / 'demo' / 'place_match') as reader:
        candidates = [
            deserialize_message(message[3], PointStamped)
            for message in reader.messages(['/place_match/candidates'])
        ]
    assert [
        [
            int(c.point.x),
            None if math.isnan(c.point.y) else round(float(c.point.y), 6),
            int(c.point.z),
        ]
        for c in candidates
    ] == golden['candidates']
