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
Figures a person looks at: PR curves, difference matrices, region masks.

matplotlib, headless.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core.evaluation import PrecisionRecall  # noqa: E402
from ..core.regions import RegionGrid, validate_mask  # noqa: E402


def draw_pr_curves(
    ax, curves: dict[str, PrecisionRecall], *, title: str, fontsize: float | None = None
) -> None:
    """
    Plot precision against recall of each named curve on ``ax``.

    Starting at recall 0, precision 1.
    """
    for name, curve in curves.items():
        ax.plot(np.r_[0.0, curve.recall], np.r_[1.0, curve.precision], label=name, linewidth=1.6)
    ax.set_xlabel('recall')
    ax.set_ylabel('precision')
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=fontsize)
    ax.legend(loc='lower left', fontsize=fontsize and fontsize - 2)


def plot_pr_curves(curves: dict[str, PrecisionRecall], path, *, title: str) -> Path:
    """Write precision against recall for each named curve as a PNG."""
    fig, ax = plt.subplots(figsize=(6, 4.5), dpi=120)
    draw_pr_curves(ax, curves, title=title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def plot_difference_matrix(
    matrix: np.ndarray, path, *, matches=None, accepted=None, title: str, max_side: int = 1200
) -> Path:
    """
    Write a (templates x queries) difference matrix as a PNG, darker = more similar.

    ``matches``: the matched template of each query, drawn as dots (green where
    ``accepted``, red elsewhere). Large matrices are block-averaged to ``max_side``.
    """
    matrix = np.asarray(matrix, dtype=np.float32)
    step_t = max(1, -(-matrix.shape[0] // max_side))
    step_q = max(1, -(-matrix.shape[1] // max_side))
    rows, cols = matrix.shape[0] // step_t, matrix.shape[1] // step_q
    small = (
        matrix[: rows * step_t, : cols * step_q]
        .reshape(rows, step_t, cols, step_q)
        .mean(axis=(1, 3))
    )
    fig, ax = plt.subplots(figsize=(7, 6), dpi=130)
    low, high = np.nanpercentile(small, [1, 99])
    image = ax.imshow(
        small,
        cmap='magma',
        vmin=low,
        vmax=high,
        aspect='auto',
        interpolation='nearest',
        extent=(0, matrix.shape[1], matrix.shape[0], 0),
    )
    fig.colorbar(image, ax=ax, label='masked mean |difference| (patch std)')
    if matches is not None:
        queries = np.arange(len(matches))
        accepted = np.zeros(len(matches), bool) if accepted is None else np.asarray(accepted, bool)
        ax.scatter(
            queries[~accepted], np.asarray(matches)[~accepted], s=1, c='tab:red', label='rejected'
        )
        ax.scatter(
            queries[accepted], np.asarray(matches)[accepted], s=1, c='lime', label='accepted'
        )
        ax.legend(loc='upper left', markerscale=6, fontsize=8)
    ax.set_xlabel('query frame')
    ax.set_ylabel('template')
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def plot_salience(
    weights, grid: RegionGrid, frame_image, path, *, title: str = 'learned region salience'
) -> Path:
    """
    Write the region weights as a translucent heat map over ``frame_image`` (a PNG).

    ``frame_image``: a greyscale (h, w) image of any size; the grid is stretched
    over it. Each region is labelled with its weight (max 1).
    """
    weights = validate_mask(weights, regions=grid.size)
    weights = weights / weights.max()
    image = np.asarray(frame_image)
    if image.ndim != 2:
        raise ValueError(f'frame_image must be a greyscale (h, w) image, got shape {image.shape}')
    fig, ax = plt.subplots(figsize=(8, 8 * image.shape[0] / image.shape[1] + 0.8), dpi=120)
    ax.imshow(image, cmap='gray', extent=(0, grid.width, grid.height, 0), interpolation='nearest')
    heat = ax.imshow(
        grid.expand(weights),
        cmap='inferno',
        alpha=0.55,
        vmin=0,
        vmax=1,
        extent=(0, grid.width, grid.height, 0),
        interpolation='nearest',
    )
    for region in range(grid.size):
        rows, cols = grid.region_slices(region)
        ax.text(
            (cols.start + cols.stop) / 2,
            (rows.start + rows.stop) / 2,
            f'{weights[region]:.2f}',
            ha='center',
            va='center',
            color='cyan',
            fontsize=9,
        )
    fig.colorbar(heat, ax=ax, fraction=0.025, label='weight')
    ax.set_title(title)
    ax.set_xticks([])
    ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def plot_experiment(
    curves: dict[str, PrecisionRecall],
    masks: dict[str, np.ndarray],
    grid: RegionGrid,
    path,
    *,
    title: str,
) -> Path:
    """One figure: the PR curves of every mask (left) and the masks as images (right)."""
    names = list(masks)
    fig = plt.figure(figsize=(12, 5.5), dpi=120)
    outer = fig.add_gridspec(1, 2, width_ratios=(1.3, 1.0))
    draw_pr_curves(fig.add_subplot(outer[0]), curves, title=title, fontsize=10)
    cells = outer[1].subgridspec(-(-len(names) // 2), 2)
    for k, name in enumerate(names):
        cell = fig.add_subplot(cells[k // 2, k % 2])
        cell.imshow(
            np.asarray(masks[name], dtype=np.float32).reshape(grid.rows, grid.cols),
            cmap='gray',
            vmin=0,
            vmax=max(float(np.max(masks[name])), 1e-9),
            interpolation='nearest',
        )
        cell.set_title(name, fontsize=9)
        cell.set_xticks([])
        cell.set_yticks([])
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def plot_runs(runs: list[dict], masks: list[str], path, *, title: str) -> Path:
    """
    Every run's recall at 100% precision (left) and AUC (right) per mask.

    One dot a run, a bar the mean.
    """
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), dpi=120, sharey=False)
    folds = sorted({run['fold'] for run in runs})
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    for ax, figure, label in zip(
        axes, ('recall_at_100p', 'auc'), ('recall at 100% precision', 'PR AUC')
    ):
        for x, name in enumerate(masks):
            values = np.array([run[name][figure] for run in runs])
            ax.hlines(values.mean(), x - 0.3, x + 0.3, color='black', linewidth=2)
            for run, value in zip(runs, values):
                jitter = (run['seed'] % 7 - 3) * 0.04
                ax.plot(
                    x + jitter,
                    value,
                    'o',
                    markersize=4,
                    alpha=0.8,
                    color=colours[folds.index(run['fold']) % len(colours)],
                )
        ax.set_xticks(range(len(masks)))
        ax.set_xticklabels(masks, rotation=30, ha='right', fontsize=9)
        ax.set_ylabel(label)
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3, axis='y')
    for k, fold in enumerate(folds):
        axes[1].plot([], [], 'o', color=colours[k % len(colours)], label=f'fold {fold}')
    axes[1].legend(loc='lower left', fontsize=8)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def draw_salience(
    ax, weights, grid: RegionGrid, frame_image, *, title: str, fontsize: float | None = None
):
    """
    Draw the region weights as a translucent heat map over ``frame_image`` on ``ax``.

    Weights scaled to a maximum of 1; ``frame_image`` greyscale, any size (the grid is stretched
    over it); each region labelled with its weight. Returns the heat map's image (for a colorbar).
    """
    weights = validate_mask(weights, regions=grid.size)
    weights = weights / weights.max()
    image = np.asarray(frame_image)
    if image.ndim != 2:
        raise ValueError(f'frame_image must be a greyscale (h, w) image, got shape {image.shape}')
    extent = (0, grid.width, grid.height, 0)
    ax.imshow(image, cmap='gray', extent=extent, interpolation='nearest')
    heat = ax.imshow(
        grid.expand(weights),
        cmap='inferno',
        alpha=0.55,
        vmin=0,
        vmax=1,
        extent=extent,
        interpolation='nearest',
    )
    for region in range(grid.size):
        rows, cols = grid.region_slices(region)
        ax.text(
            (cols.start + cols.stop) / 2,
            (rows.start + rows.stop) / 2,
            f'{weights[region]:.2f}',
            ha='center',
            va='center',
            color='cyan',
            fontsize=fontsize or 9,
        )
    ax.set_title(title, fontsize=fontsize)
    ax.set_xticks([])
    ax.set_yticks([])
    return heat


def plot_demo(
    curves: dict[str, PrecisionRecall],
    weights,
    grid: RegionGrid,
    frame_image,
    path,
    *,
    title: str,
    mask_title: str,
) -> Path:
    """
    One figure.

    The PR curves of the runs (left) and the learned ``weights`` over ``frame_image`` (right;
    ``weights`` None: a note that no mask was learned).
    """
    fig = plt.figure(figsize=(13, 4.8), dpi=120)
    outer = fig.add_gridspec(1, 2, width_ratios=(1.0, 1.6))
    draw_pr_curves(fig.add_subplot(outer[0]), curves, title=title, fontsize=10)
    ax = fig.add_subplot(outer[1])
    if weights is None:
        ax.text(
            0.5,
            0.5,
            'no learned mask (the learned run did not run)',
            ha='center',
            va='center',
            transform=ax.transAxes,
        )
        ax.set_axis_off()
    else:
        heat = draw_salience(ax, weights, grid, frame_image, title=mask_title, fontsize=10)
        fig.colorbar(heat, ax=ax, fraction=0.025, label='weight')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def plot_windows(image, document: dict, path, *, best: int = 5) -> Path:
    """
    Write the camera windows of ``salience-ros advise-fov`` over ``image`` (a PNG).

    ``image``: a raw camera frame (greyscale or RGB, input pixels). The recommended window's roi
    is drawn thick with its held-out figures, the ``best`` next windows by held-out matching thin,
    the worst dashed.
    """
    image = np.asarray(image, dtype=np.float64)
    low, high = float(image.min()), float(image.max())  # stretched for the eye (dark frames)
    shown = np.sqrt((image - low) / max(high - low, 1e-9))
    fig, ax = plt.subplots(figsize=(9, 9 * image.shape[0] / image.shape[1] + 0.9), dpi=110)
    ax.imshow(shown, cmap='gray' if image.ndim == 2 else None, interpolation='nearest')

    def box(entry, color, width, style, label):
        x, y, w, h = entry['roi']
        ax.add_patch(
            plt.Rectangle((x, y), w, h, fill=False, ec=color, lw=width, ls=style, label=label)
        )

    recommended = document['recommended']
    others = [w for w in document['windows'] if w['regions'] != recommended['regions']][:best]
    for k, entry in enumerate(others):
        box(entry, 'deepskyblue', 1.2, '-', f'next best ({best} by held-out)' if k == 0 else None)
    worst = document['worst']
    box(worst, 'red', 1.5, '--', f'worst: AUC {worst["auc"]:.2f}')
    box(
        recommended,
        'yellow',
        3.0,
        '-',
        f'recommended {recommended["shape"]}: R@100P {recommended["recall_at_100p"]:.2f}, '
        f'AUC {recommended["auc"]:.2f}',
    )
    whole = document['whole_view']['held_out']
    ax.set_title(
        f'camera windows, held-out matching (whole view: R@100P {whole["recall_at_100p"]:.2f}, '
        f'AUC {whole["auc"]:.2f})'
    )
    ax.legend(loc='lower right', fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
