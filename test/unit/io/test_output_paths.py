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
Outputs checked before any work, and written without losing the old ones.

Io.files.check_writable, io.image_bags.bag_output / bag_from_images / bag_images,
reporting.outputs.write_json (strict JSON).
"""

from __future__ import annotations

import json
import os
import subprocess

import cv2
import numpy as np
import pytest
from salience_ros.io.bags import BagError
from salience_ros.io.files import check_writable, OutputError
from salience_ros.io.ground_truth import GroundTruthError
from salience_ros.io.image_bags import bag_from_images, bag_images, bag_output, check_bag_output
from salience_ros.io.images import ImageFolderError
from salience_ros.reporting.outputs import write_json


@pytest.fixture
def unwritable(tmp_path):
    """Yield a folder nobody may write in: immutable for root (chattr +i), read-only otherwise."""
    folder = tmp_path / 'locked'
    folder.mkdir()
    if os.geteuid() == 0:
        if subprocess.run(['chattr', '+i', str(folder)], capture_output=True).returncode != 0:
            pytest.skip('root without chattr +i: no folder root cannot write in')
    else:
        folder.chmod(0o555)
    yield folder
    if os.geteuid() == 0:
        subprocess.run(['chattr', '-i', str(folder)], check=True)
    folder.chmod(0o755)


def test_writable_outputs_pass_and_leave_nothing_behind(tmp_path):
    assert (
        check_writable(tmp_path / 'new' / 'deeper', what='--out', folder=True)
        == tmp_path / 'new' / 'deeper'
    )
    assert check_writable(tmp_path / 'f.json', what='--json') == tmp_path / 'f.json'
    assert list(tmp_path.iterdir()) == []


def test_an_unwritable_folder_is_refused_naming_the_argument(unwritable):
    with pytest.raises(
        OutputError, match=rf'--out {unwritable}/out: cannot write in {unwritable} \('
    ):
        check_writable(unwritable / 'out', what='--out', folder=True)
    with pytest.raises(OutputError, match='--json'):
        check_writable(unwritable / 'deep' / 'f.json', what='--json')


def test_a_path_through_a_file_or_onto_a_folder_is_refused(tmp_path):
    (tmp_path / 'file').write_text('x')
    with pytest.raises(OutputError, match=r'--out .*file/out: .*file is a file, not a folder'):
        check_writable(tmp_path / 'file' / 'out', what='--out', folder=True)
    with pytest.raises(OutputError, match=r'--out .*file: exists and is not a folder'):
        check_writable(tmp_path / 'file', what='--out', folder=True)
    with pytest.raises(OutputError, match=r'--json .*: exists and is a folder'):
        check_writable(tmp_path, what='--json')


def test_existing_bags_need_overwrite_and_other_folders_are_never_replaced(tmp_path):
    (tmp_path / 'bag').mkdir()
    (tmp_path / 'bag' / 'metadata.yaml').write_text('x')
    with pytest.raises(
        FileExistsError, match=r'--out .*bag exists \(pass --overwrite to replace it\)'
    ):
        check_bag_output(tmp_path / 'bag', overwrite=False)
    assert check_bag_output(tmp_path / 'bag', overwrite=True) == tmp_path / 'bag'
    (tmp_path / 'photos').mkdir()
    (tmp_path / 'photos' / 'me.jpg').write_text('x')
    with pytest.raises(FileExistsError, match='does not look like a rosbag2 bag'):
        check_bag_output(tmp_path / 'photos', overwrite=True)


def test_a_failed_write_removes_the_new_bag_and_puts_the_old_one_back(tmp_path):
    old = tmp_path / 'bag'
    old.mkdir()
    (old / 'metadata.yaml').write_text('the old bag')
    with pytest.raises(KeyboardInterrupt):
        with bag_output(old, overwrite=True) as out:
            out.mkdir()
            (out / 'metadata.yaml').write_text('half a new bag')
            raise KeyboardInterrupt
    assert (old / 'metadata.yaml').read_text() == 'the old bag'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['bag']


def _folder(tmp_path, count=6):
    folder = tmp_path / 'images'
    folder.mkdir()
    for k in range(count):
        cv2.imwrite(str(folder / f'f{k}.png'), np.full((16, 32), 10 * k, np.uint8))
    return folder


def test_bag_images_reads_back_the_images_bag_from_images_wrote(tmp_path):
    bag = bag_from_images(_folder(tmp_path), tmp_path / 'bag')
    images = list(bag_images(bag))
    assert [image.shape for image in images] == [(16, 32)] * 6
    assert [int(image[0, 0]) for image in images] == [0, 10, 20, 30, 40, 50]
    with pytest.raises(BagError, match='topic'):
        list(bag_images(bag, topic='/nowhere'))


def test_bag_from_images_refuses_a_cut_image_and_keeps_the_bag_it_would_replace(tmp_path):
    folder = _folder(tmp_path)
    bag = bag_from_images(folder, tmp_path / 'bag')
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    data = (folder / 'f4.png').read_bytes()
    (folder / 'f4.png').write_bytes(data[: len(data) - 20])
    with pytest.raises(ImageFolderError, match=r'f4.png: PNG cut short'):
        bag_from_images(folder, bag, overwrite=True)
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before
    with pytest.raises(ImageFolderError, match=r'f4.png'):
        bag_from_images(folder, tmp_path / 'new')
    assert not (tmp_path / 'new').exists()


@pytest.mark.parametrize(
    'rows, message',
    [
        ('', r'poses.csv: no positions'),
        ('0,0,0\n1,nan,0\n', r'poses.csv:3: x is nan'),
        (
            '0,0,0\n1,1,0\n3,3,0\n',
            r'no position for 3 of the 6 frames \(index 2, 4, 5\); every frame needs one',
        ),
        (''.join(f'{k},{k},0\n' for k in range(7)), r'index 6 but the folder has 6 images'),
    ],
)
def test_bag_from_images_refuses_positions_that_do_not_cover_every_frame(tmp_path, rows, message):
    folder = _folder(tmp_path)
    (tmp_path / 'poses.csv').write_text('index,x,y\n' + rows)
    with pytest.raises(GroundTruthError, match=message):
        bag_from_images(folder, tmp_path / 'bag', ground_truth=tmp_path / 'poses.csv')
    assert not (tmp_path / 'bag').exists()


@pytest.mark.parametrize('rate', [0.0, -1.0, float('inf'), float('nan')])
def test_bag_from_images_refuses_a_rate_that_is_no_frame_rate(tmp_path, rate):
    with pytest.raises(ValueError, match='rate must be'):
        bag_from_images(_folder(tmp_path), tmp_path / 'bag', rate_hz=rate)


def test_json_is_strict_no_infinity_or_nan(tmp_path):
    document = {
        'ratio': float('inf'),
        'nan': np.float32('nan'),
        'list': [np.int64(3), np.array([1.0, -np.inf])],
        'ok': 0.5,
    }
    path = write_json(document, tmp_path / 'deeper' / 'f.json')

    def refuse(constant):
        raise ValueError(f'not JSON: {constant}')

    assert json.loads(path.read_text(), parse_constant=refuse) == {
        'ratio': None,
        'nan': None,
        'list': [3, [1.0, None]],
        'ok': 0.5,
    }
