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
io.images.

A file cut short is refused naming it (OpenCV decodes a partial JPEG with grey rows and only a
warning); a missing folder says so.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from salience_ros.io.images import ImageFolderError, incomplete_reason, list_images, read_image

RNG = np.random.default_rng(4)
IMAGE = (RNG.random((48, 96, 3)) * 255).astype(np.uint8)


def _encoded(suffix: str, image=IMAGE) -> bytes:
    ok, buffer = cv2.imencode(suffix, image)
    assert ok
    return buffer.tobytes()


def test_opencv_takes_a_truncated_jpeg_as_a_frame_so_the_end_is_checked(tmp_path):
    data = _encoded('.jpg')
    cut = tmp_path / 'cut.jpg'
    cut.write_bytes(data[: int(len(data) * 0.95)])
    assert cv2.imread(str(cut)) is not None  # what the old reader did: a partial image
    with pytest.raises(ImageFolderError, match=r'cut.jpg: JPEG cut short'):
        read_image(cut)


@pytest.mark.parametrize('suffix', ['.jpg', '.png'])
@pytest.mark.parametrize('fraction', [0.3, 0.7, 0.99])
def test_cut_jpeg_and_png_files_are_refused_naming_them(tmp_path, suffix, fraction):
    data = _encoded(suffix)
    path = tmp_path / f'frame{suffix}'
    path.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(ImageFolderError, match=rf'frame\{suffix}: (JPEG|PNG) cut short'):
        read_image(path)


@pytest.mark.parametrize('suffix', ['.jpg', '.png', '.bmp', '.tif', '.ppm'])
def test_whole_files_read_as_before(tmp_path, suffix):
    path = tmp_path / f'frame{suffix}'
    path.write_bytes(_encoded(suffix))
    image = read_image(path)
    assert image.shape == IMAGE.shape
    assert np.array_equal(
        image, cv2.cvtColor(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGR2RGB)
    )


def test_a_jpeg_with_bytes_after_its_end_marker_is_whole():
    data = _encoded('.jpg')
    assert (
        incomplete_reason(data) is None
        and incomplete_reason(data + b'\0' * 100 + b'trailer') is None
    )
    assert incomplete_reason(data[:-2]) is not None


@pytest.mark.parametrize('suffix', ['.bmp', '.ppm', '.tif'])
def test_other_formats_cut_short_are_refused_too(tmp_path, suffix):
    data = _encoded(suffix)
    path = tmp_path / f'frame{suffix}'
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ImageFolderError, match=rf'frame\{suffix}: not a readable image'):
        read_image(path)


def test_a_missing_folder_and_a_file_given_as_folder_say_which(tmp_path):
    with pytest.raises(ImageFolderError, match='nope: no such folder'):
        list_images(tmp_path / 'nope')
    (tmp_path / 'file.png').write_bytes(_encoded('.png'))
    with pytest.raises(ImageFolderError, match=r'file.png: not a folder \(a file\)'):
        list_images(tmp_path / 'file.png')
    with pytest.raises(ImageFolderError, match='empty.png: not a readable image'):
        (tmp_path / 'empty.png').write_bytes(b'')
        read_image(tmp_path / 'empty.png')
