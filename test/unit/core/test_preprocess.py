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

import numpy as np
import pytest
from salience_ros.core.preprocess import (
    crop,
    patch_normalise,
    preprocess,
    PreprocessOptions,
    quantise,
    resize_area,
    to_greyscale,
)


def test_greyscale_accepts_grey_and_colour_uint8_uint16():
    grey8 = np.full((4, 6), 255, np.uint8)
    rgb8 = np.zeros((4, 6, 3), np.uint8)
    rgb8[..., 1] = 255
    rgba16 = np.zeros((4, 6, 4), np.uint16)
    rgba16[..., 0] = 65535
    assert np.allclose(to_greyscale(grey8), 1.0)
    assert np.allclose(to_greyscale(rgb8), 0.587, atol=1 / 255)
    assert np.allclose(to_greyscale(rgba16), 0.299, atol=1 / 65535)
    equal = np.repeat(np.arange(256, dtype=np.uint8).reshape(16, 16)[..., None], 3, axis=2)
    assert np.array_equal(to_greyscale(equal), to_greyscale(equal[..., 0]))
    assert to_greyscale(grey8[..., None]).shape == (4, 6)


@pytest.mark.parametrize(
    'bad, reason',
    [
        (np.zeros((4, 4), np.float32), 'dtype'),
        (np.zeros((4, 4, 2), np.uint8), 'shape'),
        (np.zeros((0, 4), np.uint8), 'empty'),
    ],
)
def test_greyscale_rejects_bad_input(bad, reason):
    with pytest.raises(ValueError, match=reason):
        to_greyscale(bad)


def test_crop_and_its_bounds():
    image = np.arange(20).reshape(4, 5)
    assert crop(image, (1, 2, 3, 2)).tolist() == [[11, 12, 13], [16, 17, 18]]
    assert crop(image, None) is image
    with pytest.raises(ValueError, match='not inside'):
        crop(image, (3, 0, 3, 1))


def test_area_resize_averages_blocks():
    image = np.kron(np.array([[0.0, 1.0], [0.5, 0.25]], np.float32), np.ones((4, 4), np.float32))
    small = resize_area(image, width=2, height=2)
    assert np.allclose(small, [[0.0, 1.0], [0.5, 0.25]])


def test_patch_normalisation_zero_mean_unit_std_per_patch():
    rng = np.random.default_rng(0)
    image = rng.random((16, 24)).astype(np.float32) * 3 + 7
    z = patch_normalise(image, patch_side=8)
    for y in range(0, 16, 8):
        for x in range(0, 24, 8):
            patch = z[y:y + 8, x:x + 8]
            assert abs(patch.mean()) < 1e-5 and abs(patch.std() - 1) < 1e-4


def test_patch_normalisation_flat_patches_and_ragged_edges_have_no_nan():
    image = np.zeros((10, 13), np.float32)
    image[:, 8:] = np.arange(50).reshape(10, 5)
    z = patch_normalise(image, patch_side=8)
    assert z.shape == (10, 13)
    assert np.all(np.isfinite(z))
    assert np.all(z[:8, :8] == 0)
    assert abs(z[:8, 8:].mean()) < 1e-5


def test_patch_normalisation_rejects_nan_and_bad_side():
    with pytest.raises(ValueError, match='NaN'):
        patch_normalise(np.full((8, 8), np.nan, np.float32), patch_side=4)
    with pytest.raises(ValueError, match='patch_side'):
        patch_normalise(np.zeros((8, 8), np.float32), patch_side=0)


def test_quantise_maps_z_to_uint8_around_128():
    assert quantise(np.array([0.0, 1.0, -1.0, 100.0, -100.0])).tolist() == [128, 160, 96, 255, 0]


def test_preprocess_pipeline_is_invariant_to_global_brightness():
    rng = np.random.default_rng(1)
    image = (rng.random((160, 320, 3)) * 100 + 20).astype(np.uint8)
    options = PreprocessOptions(width=64, height=32, patch_side=8)
    a = preprocess(image, options=options)
    b = preprocess(image * np.uint8(2), options=options)  # no overflow: max 240
    assert a.shape == (32, 64) and a.dtype == np.uint8
    assert np.abs(a.astype(int) - b.astype(int)).max() <= 2


def test_preprocess_options_validate():
    with pytest.raises(ValueError):
        PreprocessOptions(width=0)
    with pytest.raises(ValueError):
        PreprocessOptions(patch_side=-1)
    cropped = preprocess(
        np.zeros((100, 200), np.uint8), options=PreprocessOptions(roi=(10, 10, 100, 50))
    )
    assert cropped.shape == (32, 64)
