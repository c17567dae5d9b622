"""What several commands share: argument types, the matcher options over the shipped parameter files,
reading an image folder with a progress line. Not a command itself."""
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
    """Argument type: numbers separated by commas or spaces."""
    try:
        return [float(v) for v in text.replace(",", " ").split()]
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from error


def size(text: str) -> tuple[int, int]:
    """Argument type: ``WIDTHxHEIGHT`` (or ``COLSxROWS``)."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 64x32, got {text!r}") from error
    return width, height


def add_matcher_arguments(parser: argparse.ArgumentParser) -> None:
    """The matcher options (``--params-file``, ``--size``, ``--ds``, ``--mask`` ...) as one argument group."""
    group = parser.add_argument_group("matcher (defaults: config/camera_node.yaml, config/seqslam_node.yaml)")
    group.add_argument("--params-file", action="append", default=[], metavar="YAML",
                       help="ROS 2 parameter file(s) overriding the shipped defaults (camera_node, seqslam_node)")
    group.add_argument("--size", type=size, metavar="WxH", help="processed frame size in pixels, e.g. 48x16")
    group.add_argument("--patch-side", type=int, metavar="PX", help="patch normalisation side (0 = off)")
    group.add_argument("--ds", type=int, metavar="FRAMES", help="sequence length in frames")
    group.add_argument("--search-radius", type=int, metavar="TEMPLATES",
                       help="local search around the predicted place while localised (0 = always full)")
    group.add_argument("--mask", type=floats, metavar="W,W,...",
                       help="region weights, row-major (rows x cols numbers)")
    group.add_argument("--mask-file", metavar="PATH", help="region weights from .npy or .yaml")
    group.add_argument("--grid", type=size, metavar="COLSxROWS", help="region grid, default 6x3 (paper)")


def matcher_parameters(args) -> tuple[dict, dict]:
    """camera_node and seqslam_node parameters: the shipped files, ``--params-file``, then the options."""
    from ..io import parameters

    camera = parameters.default_parameters("camera_node")
    seqslam = parameters.default_parameters("seqslam_node")
    for path in args.params_file:
        camera.update(parameters.read_parameters(path, "camera_node"))
        seqslam.update(parameters.read_parameters(path, "seqslam_node"))
    if args.size:
        camera["frame_width"], camera["frame_height"] = args.size
    if args.patch_side is not None:
        camera["patch_side"] = args.patch_side
    if args.ds is not None:
        seqslam["ds"] = args.ds
    if args.search_radius is not None:
        seqslam["search_radius"] = args.search_radius
    if args.grid:
        seqslam["mask_cols"], seqslam["mask_rows"] = args.grid
        seqslam["mask"] = [1.0] * (args.grid[0] * args.grid[1])
    if args.mask_file:
        seqslam["mask"] = parameters.mask_from_file(args.mask_file).tolist()
    elif seqslam.get("mask_file"):
        seqslam["mask"] = parameters.mask_from_file(seqslam["mask_file"]).tolist()
    if args.mask:
        seqslam["mask"] = args.mask
    return camera, seqslam


@dataclass(frozen=True)
class MatcherSetup:
    """Preprocessing, region grid, matcher options and validated mask of a command's matcher."""

    preprocess: PreprocessOptions
    grid: RegionGrid
    options: SeqSLAMOptions
    mask: np.ndarray


def matcher_setup(args) -> MatcherSetup:
    """:func:`matcher_parameters` as core options; raises ValueError for a bad mask or parameter."""
    from ..core.regions import RegionGrid, validate_mask
    from ..io import parameters

    camera, seqslam = matcher_parameters(args)
    pre = parameters.preprocess_options(camera)
    grid = RegionGrid(pre.height, pre.width, rows=int(seqslam["mask_rows"]), cols=int(seqslam["mask_cols"]))
    mask = validate_mask(seqslam["mask"], regions=grid.size)
    return MatcherSetup(pre, grid, parameters.seqslam_options(seqslam, width=pre.width), mask)


def read_folder(folder, *, options, progress: bool) -> np.ndarray:
    """:func:`salience_ros.io.images.load_frames` of ``folder`` with a ``reading NAME`` progress line."""
    from ..io.images import list_images, load_frames
    from ..reporting.progress import Progress

    files = list_images(folder)
    bar = Progress(len(files), label=f"reading {Path(folder).name}", enabled=progress)
    frames = load_frames(files, options=options, progress=bar.update)
    bar.close()
    return frames
