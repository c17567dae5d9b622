"""Figures of the salience experiment: region heat map over a frame, PR curves beside the masks."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .core.evaluation import PrecisionRecall  # noqa: E402
from .core.regions import RegionGrid, validate_mask  # noqa: E402
from .plots import draw_pr_curves  # noqa: E402


def plot_salience(weights, grid: RegionGrid, frame_image, path, *, title: str = "learned region salience") -> Path:
    """Write the region weights as a translucent heat map over ``frame_image`` (a PNG).

    ``frame_image``: a greyscale (h, w) image of any size; the grid is stretched
    over it. Each region is labelled with its weight (max 1).
    """
    weights = validate_mask(weights, regions=grid.size)
    weights = weights / weights.max()
    image = np.asarray(frame_image)
    if image.ndim != 2:
        raise ValueError(f"frame_image must be a greyscale (h, w) image, got shape {image.shape}")
    fig, ax = plt.subplots(figsize=(8, 8 * image.shape[0] / image.shape[1] + 0.8), dpi=120)
    ax.imshow(image, cmap="gray", extent=(0, grid.width, grid.height, 0), interpolation="nearest")
    heat = ax.imshow(grid.expand(weights),
                     cmap="inferno", alpha=0.55, vmin=0, vmax=1, extent=(0, grid.width, grid.height, 0),
                     interpolation="nearest")
    for region in range(grid.size):
        rows, cols = grid.region_slices(region)
        ax.text((cols.start + cols.stop) / 2, (rows.start + rows.stop) / 2, f"{weights[region]:.2f}",
                ha="center", va="center", color="cyan", fontsize=9)
    fig.colorbar(heat, ax=ax, fraction=0.025, label="weight")
    ax.set_title(title)
    ax.set_xticks([])
    ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def plot_experiment(curves: dict[str, PrecisionRecall], masks: dict[str, np.ndarray], grid: RegionGrid, path,
                    *, title: str) -> Path:
    """One figure: the PR curves of every mask (left) and the masks as images (right)."""
    names = list(masks)
    fig = plt.figure(figsize=(12, 5.5), dpi=120)
    outer = fig.add_gridspec(1, 2, width_ratios=(1.3, 1.0))
    draw_pr_curves(fig.add_subplot(outer[0]), curves, title=title, fontsize=10)
    cells = outer[1].subgridspec(-(-len(names) // 2), 2)
    for k, name in enumerate(names):
        cell = fig.add_subplot(cells[k // 2, k % 2])
        cell.imshow(np.asarray(masks[name], dtype=np.float32).reshape(grid.rows, grid.cols), cmap="gray",
                    vmin=0, vmax=max(float(np.max(masks[name])), 1e-9), interpolation="nearest")
        cell.set_title(name, fontsize=9)
        cell.set_xticks([])
        cell.set_yticks([])
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
