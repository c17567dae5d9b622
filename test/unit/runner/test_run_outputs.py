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
What ``run --json`` and ``demo`` write, without ROS.

The ``--json`` path checked before anything starts, the run document and the demo's summary as
strict JSON (NaN, infinities and missing figures as null), the demo's table and figure.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from salience_ros.commands.demo import _check_folder, _row, format_demo_table, OUTPUTS
from salience_ros.commands.run import run_document, write_run_json
from salience_ros.core.evaluation import PrecisionRecall, Summary
from salience_ros.core.regions import RegionGrid
from salience_ros.reporting.figures import plot_demo
from salience_ros.reporting.outputs import write_json
from salience_ros.runner.checks import check_output_file, RunArgumentError
from salience_ros.runner.run import GraphResult
from salience_ros.runner.scoring import RunScore


def _strict(text: str):
    def refuse(constant):
        raise ValueError(f'not strict JSON: {constant}')

    return json.loads(text, parse_constant=refuse)


def _scored(recall_at_100p=0.25, auc=float('nan'), recall_at_1=0.5) -> GraphResult:
    curve = PrecisionRecall(np.array([1.0, 0.5]), np.array([1.0, 0.5]), np.array([0.25, 0.5]))
    run = RunScore(
        queries=4,
        answered=3,
        accepted=1,
        unreached=1,
        scored_queries=3,
        reference_lost=0,
        summary=Summary(recall_at_100p, auc, recall_at_1, 4),
        curve=curve,
    )
    return GraphResult(
        run, None, 5.0, masks=[[1.0] * 18, [0.5] * 17 + [1.0]], interrupted='SIGINT'
    )


def test_the_json_path_is_refused_when_it_cannot_be_written(tmp_path):
    check_output_file(tmp_path / 'new' / 'run.json', what='--json')  # a folder to create: fine
    (tmp_path / 'file').write_text('')
    check_output_file(tmp_path / 'file', what='--json')  # replaced
    for path, reason in [
        (tmp_path, 'exists and is a folder'),
        (tmp_path / 'file' / 'run.json', 'is a file'),
        (tmp_path / 'out' / 'pr_curve.png', "one of the run's own outputs"),
    ]:
        with pytest.raises(RunArgumentError, match=f'^--json {path}: .*{reason}'):
            check_output_file(path, what='--json', out=tmp_path / 'out')


def test_a_run_document_is_strict_json_with_the_figures_and_counts(tmp_path):
    path = write_run_json(
        _scored(), tmp_path / 'run.json', bag='b', rate=5.0, learn=2.0, exit_status=130
    )
    document = _strict(path.read_text())
    assert (
        document['recall_at_100p'] == 0.25
        and document['auc'] is None
        and document['recall_at_1'] == 0.5
    )
    assert (
        document['queries'],
        document['answered'],
        document['frames_lost'],
        document['frames_not_reached'],
        document['tolerance_m'],
    ) == (4, 3, 0, 1, 5.0)
    assert (
        document['interrupted'] == 'SIGINT'
        and document['exit_status'] == 130
        and document['learn'] == 2.0
    )
    assert document['mask'] == [0.5] * 17 + [1.0] and document['masks_recorded'] == 2


def test_a_run_without_ground_truth_has_null_figures():
    unscored = GraphResult(
        RunScore(queries=4, answered=4, accepted=0, why_unscored='no ground truth'), None, 5.0
    )
    document = _strict(
        json.dumps(run_document(unscored, bag='b', rate=1.0, learn=0.0, exit_status=0))
    )
    assert [document[k] for k in ('recall_at_100p', 'auc', 'recall_at_1')] == [None, None, None]
    assert document['unscored'] == 'no ground truth' and document['mask'] is None


def test_the_demo_summary_rows_and_table(tmp_path):
    document = {
        'uniform': _row(_scored(0.125, 0.5, 0.75), 'uniform'),
        'learned': _row(None, 'learned'),
    }
    written = _strict(write_json(document, tmp_path / 'summary.json').read_text())
    assert written['uniform'] | {'interrupted': None} == {
        'recall_at_100p': 0.125,
        'auc': 0.5,
        'recall_at_1': 0.75,
        'queries': 4,
        'answered': 3,
        'scored_queries': 3,
        'interrupted': None,
        'folder': 'uniform',
        'run_json': 'uniform/run.json',
    }
    assert written['learned']['recall_at_100p'] is None and written['learned']['folder'] is None
    rows = format_demo_table(written).splitlines()[2:]
    assert rows[0].split() == ['uniform', '(--rate', '5)', '0.125', '0.500', '0.750', '3/4']
    assert rows[1].split() == ['learned', '(--learn', '2', '--rate', '2)', '-', '-', '-', '-']


def test_a_folder_holding_a_previous_demo_is_refused(tmp_path):
    _check_folder(tmp_path / 'new')
    for name in OUTPUTS:
        folder = tmp_path / name.replace('.', '_')
        (folder / name).mkdir(parents=True)
        with pytest.raises(
            RunArgumentError, match=f'--out {folder}: holds a previous demo \\({name}\\)'
        ):
            _check_folder(folder)


@pytest.mark.parametrize('weights', [np.linspace(0.1, 1.0, 18), None], ids=['mask', 'no-mask'])
def test_the_demo_figure(tmp_path, weights):
    curve = PrecisionRecall(np.array([2.0, 1.0]), np.array([1.0, 0.8]), np.array([0.3, 0.6]))
    frame = np.random.default_rng(0).random((128, 256)).astype(np.float32)
    path = plot_demo(
        {'uniform': curve, 'learned': curve},
        weights,
        RegionGrid(32, 64, 3, 6),
        frame,
        tmp_path / 'demo.png',
        title='t',
        mask_title='m',
    )
    assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and path.stat().st_size > 10_000
