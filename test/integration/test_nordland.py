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

"""The foundation's acceptance figures on real data (skips without ../shared)."""

import json
import subprocess
import sys

import pytest
from support.paths import needs_shared_data, REPO_ROOT as ROOT, shared_data

NORDLAND = shared_data('nordland')

pytestmark = [needs_shared_data('nordland/summer', 'nordland/winter'), pytest.mark.slow]


def test_summer_to_winter_recall_at_full_precision_beats_the_floor(tmp_path):
    figures = tmp_path / 'figures.json'
    result = subprocess.run(
        [
            sys.executable,
            '-m',
            'salience_ros.cli',
            'evaluate',
            '--reference',
            str(NORDLAND / 'summer'),
            '--query',
            str(NORDLAND / 'winter'),
            '--tolerance',
            '2',
            '--quiet',
            '--out',
            str(tmp_path / 'out'),
            '--json',
            str(figures),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr
    document = json.loads(figures.read_text())
    assert document['frames'] == 2400 and document['tolerance'] == 2
    # Issue floor 0.55; the 2013 OpenSeqSLAM defaults reach 0.477 on these frames.
    assert document['recall_at_100p'] >= 0.55
    assert document['auc'] > 0.572 and document['recall_at_1'] > 0.583
    for name in ('pr_curve.png', 'matches.csv', 'difference_matrix.png'):
        assert (tmp_path / 'out' / name).stat().st_size > 1000
    assert 'recall@100%P' in result.stdout
