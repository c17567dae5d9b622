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

import csv
import json
import subprocess
import sys

import cv2
import numpy as np
from salience_ros.cli import main
from salience_ros.core.preprocess import PreprocessOptions
from salience_ros.core.seqslam import SeqSLAMOptions
from salience_ros.io import parameters as settings
from support.images import place_images, revisit
from support.paths import REPO_ROOT as ROOT


def _folders(tmp_path, places=60):
    images = place_images(places, seed=51, height=64, width=128)
    again = revisit(images, seed=52)
    for name, stack in (('ref', images), ('qry', again)):
        (tmp_path / name).mkdir()
        for k, image in enumerate(stack):
            cv2.imwrite(str(tmp_path / name / f'img-{k:04d}.png'), image)
    return tmp_path / 'ref', tmp_path / 'qry'


def test_help_lists_commands():
    result = subprocess.run(
        [sys.executable, '-m', 'salience_ros.cli', '--help'],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 0 and 'evaluate' in result.stdout


def test_evaluate_writes_table_figures_csv_and_json(tmp_path, capsys):
    reference, query = _folders(tmp_path)
    out, figures = tmp_path / 'out', tmp_path / 'f.json'
    assert (
        main(
            [
                'evaluate',
                '--reference',
                str(reference),
                '--query',
                str(query),
                '--quiet',
                '--ds',
                '5',
                '--tolerance',
                '1',
                '0',
                '--out',
                str(out),
                '--json',
                str(figures),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert 'tolerance 1' in printed and 'tolerance 0' in printed
    document = json.loads(figures.read_text())
    assert set(document) >= {
        'recall_at_100p',
        'auc',
        'recall_at_1',
        'tolerance',
        'frames',
        'ms_per_frame',
    }
    assert document['frames'] == 60 and document['recall_at_1'] > 0.9
    rows = list(csv.DictReader(open(out / 'matches.csv')))
    assert len(rows) == 60 and rows[30]['true_template'] == '30'
    assert (out / 'pr_curve.png').stat().st_size > 1000 and (
        out / 'difference_matrix.png'
    ).exists()


def test_evaluate_with_ground_truth_file_and_mask(tmp_path, capsys):
    reference, query = _folders(tmp_path, places=40)
    truth = tmp_path / 'truth.csv'
    truth.write_text('query,reference\n' + ''.join(f'{k},{k}\n' for k in range(0, 40, 2)))
    mask = ','.join(['1'] * 6 + ['0'] * 12)
    figures = tmp_path / 'f.json'
    assert (
        main(
            [
                'evaluate',
                '--reference',
                str(reference),
                '--query',
                str(query),
                '--quiet',
                '--ds',
                '3',
                '--ground-truth',
                str(truth),
                '--mask',
                mask,
                '--json',
                str(figures),
            ]
        )
        == 0
    )
    assert json.loads(figures.read_text())['recall_at_1'] > 0.8


def test_bad_mask_is_a_clear_error(tmp_path, capsys):
    reference, query = _folders(tmp_path, places=5)
    code = main(
        ['evaluate', '--reference', str(reference), '--query', str(query), '--mask', '1,2']
    )
    assert code == 2
    assert 'mask has 2 weights, expected 18' in capsys.readouterr().err


def test_missing_folder_is_a_clear_error(tmp_path, capsys):
    assert main(['evaluate', '--reference', str(tmp_path / 'nope'), '--query', str(tmp_path)]) == 2
    assert 'nope: no such folder' in capsys.readouterr().err


def test_shipped_config_equals_core_defaults():
    camera = settings.preprocess_options(settings.default_parameters('camera_node'))
    assert camera == PreprocessOptions()
    seqslam = settings.seqslam_options(
        settings.default_parameters('seqslam_node'), width=camera.width
    )
    assert seqslam == SeqSLAMOptions()
    assert np.allclose(settings.default_parameters('seqslam_node')['mask'], 1.0)


def test_bag_info_prints_topics_counts_and_storage(capsys):
    assert main(['bag', 'info', str(ROOT / 'bags' / 'demo_route')]) == 0
    printed = capsys.readouterr().out
    assert 'mcap' in printed and '/camera/image_raw' in printed and '600' in printed
    assert main(['bag', 'info', str(ROOT / 'no_such_bag')]) == 2


def test_every_command_is_a_module_with_the_contract():
    from salience_ros.cli import build_parser, command_module, COMMANDS

    for name in COMMANDS:
        module = command_module(name)
        assert (
            isinstance(module.HELP, str)
            and '\n' not in module.HELP
            and isinstance(module.DESCRIPTION, str)
        )
        assert callable(module.add_arguments) and callable(module.main), name
    choices = next(a for a in build_parser()._actions if a.dest == 'command').choices
    assert list(choices) == list(COMMANDS)


def test_a_trailing_ros_args_is_split_off(capsys):
    from salience_ros.cli import split_ros_args

    assert split_ros_args(['run', '--rate', '2', '--ros-args', '-p', 'x:=1']) == (
        ['run', '--rate', '2'],
        ['-p', 'x:=1'],
    )
    assert split_ros_args(['run']) == (['run'], [])
    assert (
        main(['bag', 'info', str(ROOT / 'bags' / 'demo_route'), '--ros-args', '-p', 'x:=1']) == 0
    )
    assert '/camera/image_raw' in capsys.readouterr().out
