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

"""Synthetic greyscale views shared by the tests (pure numpy, seeded)."""

from __future__ import annotations

import numpy as np
from salience_ros.core.preprocess import preprocess, PreprocessOptions


def place_images(places: int, *, seed: int, height: int = 32, width: int = 64) -> np.ndarray:
    """Smooth random greyscale views of ``places`` distinct places, uint8 (places, h, w)."""
    rng = np.random.default_rng(seed)
    coarse = rng.random((places, height // 4, width // 4))
    fine = np.repeat(np.repeat(coarse, 4, axis=1), 4, axis=2)
    return (fine * 200 + 20).astype(np.uint8)


def revisit(
    images: np.ndarray,
    *,
    seed: int,
    noise: float = 20.0,
    gain: float = 0.8,
    noisy_rows: slice | None = None,
) -> np.ndarray:
    """
    Return the same places seen again: darker, noisier.

    ``noisy_rows`` replaced by unrelated texture.
    """
    rng = np.random.default_rng(seed)
    seen = images.astype(np.float64) * gain + rng.normal(0.0, noise, images.shape)
    if noisy_rows is not None:
        seen[:, noisy_rows, :] = rng.random(seen[:, noisy_rows, :].shape) * 220
    return np.clip(seen, 0, 255).astype(np.uint8)


def processed(images: np.ndarray, *, patch_side: int = 8) -> np.ndarray:
    options = PreprocessOptions(
        width=images.shape[2], height=images.shape[1], patch_side=patch_side
    )
    return np.stack([preprocess(image, options=options) for image in images])


def route_pair(places: int, *, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """
    Return preprocessed views of ``places`` places and a revisit with unrelated lower rows.

    The places (``seed``) and a revisit (``seed + 1``) whose lower two region rows (image rows
    11..31) show unrelated texture: uint8 (places, 32, 64) each.
    """
    views = place_images(places, seed=seed)
    return processed(views), processed(revisit(views, seed=seed + 1, noisy_rows=slice(11, 32)))
