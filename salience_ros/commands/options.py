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
What several commands share.

Argument types, the matcher options over the shipped parameter files, reading an image folder with
a progress line. Not a command itself.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..core.preprocess import PreprocessOptions
    from ..core.regions import RegionGrid
    from ..core.seqslam import SeqSLAMOptions


def floats(text: str) -> list[float]:
    """Argument type: numbers separated by commas or spaces (at least one)."""
    try:
        values = [float(v) for v in text.replace(',', ' ').split()]
    except ValueError as error:
        raise argparse.ArgumentTypeError(
            f'expected numbers separated by commas, got {text!r}'
        ) from error
    if not values:
        raise argparse.ArgumentTypeError(f'expected numbers separated by commas, got {text!r}')
    return values


def size(text: str) -> tuple[int, int]:
    """Argument type: ``WIDTHxHEIGHT`` (or ``COLSxROWS``)."""
    try:
        width, height = (int(v) for v in text.lower().split('x'))
    except ValueError as error:
        raise argparse.ArgumentTypeError(
            f'expected WIDTHxHEIGHT such as 64x32, got {text!r}'
        ) from error
    return width, height


def frames(text: str) -> int:
    """Argument type: a whole number of frames >= 0 (a tolerance)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f'expected a whole number of frames, got {text!r}'
        ) from None
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be >= 0 frames, got {value}')
    return value


def add_learning_arguments(parser: argparse.ArgumentParser, *, epochs: int, out: str) -> None:
    """
    Add the options of the commands that learn salience offline and write a document.

    ``--tolerance``, ``--epochs`` (default ``epochs``), ``--out`` (default
    ``out/<out>-<date>-<time>``), ``--json``, ``--quiet``.
    """
    parser.add_argument(
        '--tolerance',
        type=frames,
        default=2,
        metavar='FRAMES',
        help='a template within this many frames of the query is correct (default 2)',
    )
    parser.add_argument(
        '--epochs',
        type=int,
        default=epochs,
        help=f'passes over the training frames (default {epochs})',
    )
    parser.add_argument(
        '--out', metavar='DIR', help=f'output folder (default out/{out}-<date>-<time>)'
    )
    parser.add_argument('--json', metavar='PATH', help='also write the JSON document here')
    parser.add_argument('--quiet', action='store_true', help='no progress bars')


def add_matcher_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the matcher options as one argument group.

    ``--params-file``, ``--size``, ``--ds``, ``--mask`` ...
    """
    group = parser.add_argument_group(
        'matcher (defaults: config/camera_node.yaml, config/seqslam_node.yaml)'
    )
    group.add_argument(
        '--params-file',
        action='append',
        default=[],
        metavar='YAML',
        help='ROS 2 parameter file(s) overriding the shipped defaults (camera_node, seqslam_node)',
    )
    group.add_argument(
        '--size', type=size, metavar='WxH', help='processed frame size in pixels, e.g. 48x16'
    )
    group.add_argument(
        '--patch-side', type=int, metavar='PX', help='patch normalisation side (0 = off)'
    )
    group.add_argument('--ds', type=int, metavar='FRAMES', help='sequence length in frames')
    group.add_argument(
        '--search-radius',
        type=int,
        metavar='TEMPLATES',
        help='local search around the predicted place while localised (0 = always full)',
    )
    weights = group.add_mutually_exclusive_group()
    weights.add_argument(
        '--mask',
        type=floats,
        metavar='W,W,...',
        help='region weights, row-major (rows x cols numbers)',
    )
    weights.add_argument(
        '--mask-file',
        metavar='PATH',
        help='region weights from .npy or .yaml (a list, or a rows x cols table)',
    )
    group.add_argument(
        '--grid', type=size, metavar='COLSxROWS', help='region grid, default 6x3 (paper)'
    )


#: matcher option -> the node parameters it sets (an out-of-range value names the option).
OPTION_PARAMETERS = {
    '--size': ('camera_node', ('frame_width', 'frame_height')),
    '--patch-side': ('camera_node', ('patch_side',)),
    '--ds': ('seqslam_node', ('ds',)),
    '--search-radius': ('seqslam_node', ('search_radius',)),
    '--grid': ('seqslam_node', ('mask_cols', 'mask_rows')),
}


def matcher_parameters(args) -> tuple[dict, dict]:
    """
    camera_node and seqslam_node parameters.

    The shipped files, ``--params-file``, then the options.

    Raises SettingsError (ValueError) naming the file or option for a file without a section for
    either node, a section or parameter of no node of the graph, a value of the wrong type or out
    of the node's range, a mask file that cannot be used on the grid; nothing is read but these
    files.
    """
    from ..io import parameters
    from ..runner.graph import NODES

    try:
        camera, seqslam = parameters.parameters_from_files(
            args.params_file,
            wanted=('camera_node', 'seqslam_node'),
            nodes=[n.name for n in NODES],
            scope='the graph',
        )
    except parameters.SettingsError as error:
        raise parameters.SettingsError(f'--params-file {error}') from None
    chosen = {
        '--size': args.size,
        '--patch-side': None if args.patch_side is None else (args.patch_side,),
        '--ds': None if args.ds is None else (args.ds,),
        '--search-radius': None if args.search_radius is None else (args.search_radius,),
        '--grid': args.grid,
    }
    for option, values in chosen.items():
        if values is None:
            continue
        node, names = OPTION_PARAMETERS[option]
        given = dict(zip(names, values))
        parameters.check_parameters(node, given, source=option)
        (camera if node == 'camera_node' else seqslam).update(given)
    rows, cols = int(seqslam['mask_rows']), int(seqslam['mask_cols'])
    if args.grid:
        seqslam['mask'] = [1.0] * (rows * cols)
    if args.mask_file:
        seqslam['mask'] = parameters.mask_from_file(args.mask_file, rows=rows, cols=cols).tolist()
    elif seqslam.get('mask_file'):
        seqslam['mask'] = parameters.mask_from_file(
            seqslam['mask_file'], rows=rows, cols=cols
        ).tolist()
    if args.mask is not None:
        seqslam['mask'] = args.mask
    return camera, seqslam


@dataclass(frozen=True)
class MatcherSetup:
    """Preprocessing, region grid, matcher options and validated mask of a command's matcher."""

    preprocess: PreprocessOptions
    grid: RegionGrid
    options: SeqSLAMOptions
    mask: np.ndarray


def matcher_setup(args) -> MatcherSetup:
    """
    Return :func:`matcher_parameters` as core options.

    Raises ValueError for a bad mask or parameter.
    """
    from ..core.regions import RegionGrid, validate_mask
    from ..io import parameters

    camera, seqslam = matcher_parameters(args)
    pre = parameters.preprocess_options(camera)
    grid = RegionGrid(
        pre.height, pre.width, rows=int(seqslam['mask_rows']), cols=int(seqslam['mask_cols'])
    )
    source = (
        '--mask'
        if args.mask is not None
        else f'--mask-file {args.mask_file}'
        if args.mask_file
        else 'mask'
    )
    try:
        mask = validate_mask(seqslam['mask'], regions=grid.size)
    except ValueError as error:
        raise ValueError(f'{source}: {error}') from None
    return MatcherSetup(pre, grid, parameters.seqslam_options(seqslam, width=pre.width), mask)


def read_folder(folder, *, options, progress: bool, files=None) -> np.ndarray:
    """
    Load the frames of ``folder`` with a ``reading NAME`` progress line.

    :func:`salience_ros.io.images.load_frames` of ``folder`` (or its ``files``, already listed).
    """
    from ..io.images import list_images, load_frames
    from ..reporting.progress import Progress

    files = list_images(folder) if files is None else files
    bar = Progress(
        len(files), label=f'reading {Path(folder).name}', unit='images', enabled=progress
    )
    frames = load_frames(files, options=options, progress=bar.update)
    bar.close()
    return frames
