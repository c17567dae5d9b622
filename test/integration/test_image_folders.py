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
A folder of unpadded names pairs the same frames whichever path it takes.

Names such as img1, img10, img2, img3.bmp, ...

``salience-ros evaluate`` reads the folders directly; ``salience-ros bag-from-images`` +
``salience-ros run`` replay them as bags through the nodes over DDS (``ros_env``: the localhost
Fast DDS profile, a domain of the test's own). The reference folder has unpadded names, the query
folder zero-padded ones (their order is the same either way), so a path that took the reference
frames in plain string order, or dropped the .bmp, would give other template indices. Both must
take them in natural order, so every query gets the same template index and score.
"""

from __future__ import annotations

import csv
from pathlib import Path
import subprocess
import sys

import cv2
import numpy as np
import pytest
from salience_ros.io.bags import jazzy_typestore, open_bag
from salience_ros.io.images import list_images
from support.images import place_images, revisit
from support.paths import REPO_ROOT as ROOT

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PLACES = 12
DS = 3


def _name(k: int) -> str:
    return f'img{k}' + ('.bmp' if k == 3 else '.png')


def _padded(k: int) -> str:
    return f'img{k:02d}.png'


def _folders(tmp_path: Path) -> tuple[Path, Path]:
    images = place_images(PLACES, seed=61, height=64, width=128)
    again = revisit(images, seed=62)
    folders = []
    for name, stack, file_name in (('reference', images, _name), ('query', again, _padded)):
        folder = tmp_path / name
        folder.mkdir()
        for k, image in enumerate(stack, start=1):  # img1 .. img12 / img01 .. img12
            assert cv2.imwrite(str(folder / file_name(k)), image)
        folders.append(folder)
    return folders[0], folders[1]


def _cli(arguments, env, timeout=300):
    result = subprocess.run(
        [sys.executable, '-m', 'salience_ros.cli', *arguments],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result


def test_unpadded_names_are_listed_in_natural_order(tmp_path):
    reference, _ = _folders(tmp_path)
    assert [p.name for p in list_images(reference)] == [_name(k) for k in range(1, PLACES + 1)]


def test_evaluate_and_bag_from_images_then_run_pair_the_same_frames(tmp_path, ros_env):
    reference, query = _folders(tmp_path)
    _cli(
        [
            'evaluate',
            '--reference',
            str(reference),
            '--query',
            str(query),
            '--ds',
            str(DS),
            '--quiet',
            '--out',
            str(tmp_path / 'offline'),
        ],
        ros_env,
    )
    rows = list(csv.DictReader(open(tmp_path / 'offline' / 'matches.csv')))
    offline = [int(row['template']) for row in rows]
    assert len(offline) == PLACES
    assert (
        sum(t == k for k, t in enumerate(offline)) >= PLACES - DS
    )  # query k is place k: natural order

    for folder in (reference, query):
        _cli(
            ['bag-from-images', str(folder), '--out', str(tmp_path / f'{folder.name}_bag')],
            ros_env,
        )
    with open_bag(tmp_path / 'reference_bag') as bag:
        assert bag.topics['/camera/image_raw'].count == PLACES  # the .bmp is a frame too
    graph = _cli(
        [
            'run',
            '--reference-bag',
            str(tmp_path / 'reference_bag'),
            '--bag',
            str(tmp_path / 'query_bag'),
            '-p',
            f'ds:={DS}',
            '--rate',
            '5',
            '--quiet',
            '--out',
            str(tmp_path / 'graph'),
        ],
        ros_env,
    )
    assert f'{PLACES}/{PLACES} query frames answered over DDS (0 lost)' in graph.stdout
    store = jazzy_typestore()
    with open_bag(tmp_path / 'graph' / 'place_match') as bag:
        live = [
            store.deserialize_cdr(raw, t)
            for _, t, _, raw in bag.messages(['/place_match/candidates'])
        ]
    assert [int(c.point.z) for c in live] == list(range(PLACES))
    assert [int(c.point.x) for c in live] == offline
    live_scores, offline_scores = (
        np.array([c.point.y for c in live]),
        np.array([float(r['score']) for r in rows]),
    )
    assert np.allclose(live_scores, offline_scores, rtol=1e-4, atol=1e-5, equal_nan=True), (
        live_scores,
        offline_scores,
    )
