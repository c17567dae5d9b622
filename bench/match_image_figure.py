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
Write docs/match_image.png: seqslam_node's place_match/image for one match on the bundled bag.

The bag's first traverse becomes the templates, as ``salience-ros run`` makes them (camera_node's
and seqslam_node's shipped defaults), then the second traverse is matched under a mask that
weights the lower region row less; the image is that of the strongest accepted match, drawn by
:func:`salience_ros.core.match_image.match_image`, exactly as the node draws it.

    scripts/venv-run python bench/match_image_figure.py [--out docs/match_image.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

import cv2
import numpy as np

sys.path.insert(
    0, str(Path(__file__).resolve().parents[1])
)  # this checkout, not an installed copy
from salience_ros.core.match_image import match_image  # noqa: E402
from salience_ros.core.preprocess import preprocess, PreprocessOptions  # noqa: E402
from salience_ros.core.regions import RegionGrid  # noqa: E402
from salience_ros.core.seqslam import SeqSLAMMatcher  # noqa: E402
from salience_ros.io.image_bags import bag_images, second_traverse_start  # noqa: E402
from salience_ros.io.parameters import default_parameters, seqslam_options  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / 'bags' / 'demo_route'
MASK = [1.0] * 12 + [0.3] * 6


def processed_frames(bag: Path) -> np.ndarray:
    """Return the bag's camera images as camera_node's default processing makes them."""
    camera = default_parameters('camera_node')
    options = PreprocessOptions(
        width=camera['frame_width'], height=camera['frame_height'], patch_side=camera['patch_side']
    )
    return np.stack([preprocess(image, options=options) for image in bag_images(bag)])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--out', type=Path, default=ROOT / 'docs' / 'match_image.png')
    out = parser.parse_args().out
    frames = processed_frames(BAG)
    reference = second_traverse_start(BAG)
    settings = default_parameters('seqslam_node')
    grid = RegionGrid(*frames.shape[1:], rows=settings['mask_rows'], cols=settings['mask_cols'])
    matcher = SeqSLAMMatcher(grid, options=seqslam_options(settings, width=grid.width), mask=MASK)
    matcher.load_templates(frames[:reference])
    best = None
    for query in frames[reference:]:
        match = matcher.match(query)
        if not match.partial and match.score >= settings['match_threshold']:
            if best is None or match.score > best[0].score:
                best = (match, query)
    match, query = best
    image = match_image(
        query, matcher.template(match.template_index), grid=grid, mask=matcher.mask
    )
    cv2.imwrite(str(out), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    print(
        f'{out}: query {match.query_index} -> template {match.template_index}, score '
        f'{match.score:.2f}, '
        f'{image.shape[1]}x{image.shape[0]} rgb8'
    )
    return 0


if __name__ == '__main__':
    sys.exit(main())
