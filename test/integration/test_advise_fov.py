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
``salience-ros advise-fov`` on a synthetic route where one band holds all the place information.

The top third of every image is the place's own pattern (the same in both traverses but for
noise); the rest is fresh noise in every image. The recommended window must lie in that band.
"""

import json
from pathlib import Path
import subprocess
import sys

import cv2
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
PLACES = 110
WIDTH, HEIGHT = 192, 96


def _route(folder: Path, *, traverse: int) -> None:
    folder.mkdir()
    noise = np.random.default_rng(100 + traverse)
    for place in range(PLACES):
        pattern = np.random.default_rng(place).random((4, 24))
        band = cv2.resize(pattern, (WIDTH, HEIGHT // 3), interpolation=cv2.INTER_NEAREST)
        image = noise.random((HEIGHT, WIDTH))
        image[: HEIGHT // 3] = 0.8 * band + 0.2 * noise.random(band.shape)
        assert cv2.imwrite(str(folder / f'{place:04d}.png'), (255 * image).astype(np.uint8))


def _cli(arguments):
    return subprocess.run(
        [sys.executable, '-m', 'salience_ros.cli', *arguments],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.slow
@pytest.mark.parametrize('supervision', ['ground-truth', 'loop-closure'])
def test_the_band_holding_the_place_information_is_recommended(tmp_path, supervision):
    _route(tmp_path / 'summer', traverse=0)
    _route(tmp_path / 'winter', traverse=1)
    out, document_path = tmp_path / 'fov', tmp_path / 'fov.json'
    result = _cli(
        [
            'advise-fov', '--reference', str(tmp_path / 'summer'), '--query',
            str(tmp_path / 'winter'), '--max-regions', '6', '--out', str(out), '--json',
            str(document_path), '--quiet', '--supervision', supervision,
        ]
    )
    assert result.returncode == 0, result.stdout + result.stderr
    document = json.loads(document_path.read_text())
    assert document['supervision'] == supervision
    # without ground truth only the learning frames with a confident loop closure are trained on
    trained = document['learning_frames_trained']
    assert (trained == 55) if supervision == 'ground-truth' else (10 < trained < 55)
    assert document == json.loads((out / 'advise_fov.json').read_text())
    assert (out / 'windows.png').stat().st_size > 10_000
    recommended = document['recommended']
    assert set(recommended['regions']) <= set(range(6)), recommended  # the top row of 3 x 6
    x, y, w, h = recommended['roi']
    assert y == 0 and y + h <= HEIGHT // 3 + 3 and 0 <= x and x + w <= WIDTH
    # as good as the whole view held out (whose first ds - 1 frames are never accepted)
    whole = document['whole_view']['held_out']
    assert recommended['auc'] >= whole['auc'] - 0.01 and recommended['auc'] > 0.6
    assert recommended['recall_at_100p'] >= whole['recall_at_100p'] - 0.01
    assert document['worst']['auc'] < 0.3
    assert set(document['worst']['regions']).isdisjoint(range(6))
    windows = document['windows']
    assert len(windows) == len({tuple(w['regions']) for w in windows})
    assert all(len(w['regions']) <= 6 for w in windows)
    ranks = [(w['recall_at_100p'], w['auc']) for w in windows]
    assert ranks == sorted(ranks, reverse=True)
    assert 'recommended: camera_node roi [' in result.stdout


def test_a_bad_argument_is_one_line_before_any_work(tmp_path):
    result = _cli(
        ['advise-fov', '--reference', str(tmp_path), '--query', str(tmp_path),
         '--max-regions', '0', '--out', str(tmp_path / 'o')]
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        'salience-ros advise-fov: error: --max-regions must be an integer >= 1, got 0'
    ]
    assert not (tmp_path / 'o').exists()
