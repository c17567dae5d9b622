"""``salience-ros experiment``: learn a region mask with UCS on part of a route, test the paper's six masks.

Protocol (paper section 3.3 and Table 1, on a held-out part of the route):

1. Load both folders with :func:`load_frames` (shipped camera / seqslam defaults).
   Frame ``i`` of the query folder shows the place of frame ``i`` of the
   reference folder.
2. Training part: the first ``train_fraction`` of the route. The templates are
   its reference frames; each of its query frames is a training frame whose
   correct templates are those within ``tolerance`` frames of its own index.
   The salience learner (:class:`SalienceLearner`) sees every training frame
   once per epoch, in a seeded random order.
3. Test part: the rest of the route, query frames and templates the learner
   never saw. The online SeqSLAM matcher is run with each of the six masks
   derived from the learned weights (:func:`paper_mask`) and scored
   (recall at 100% precision, PR AUC).
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..core.regions import PAPER_MASKS, RegionGrid, paper_mask
from ..core.salience import SalienceLearner, SalienceParameters
from ..core.seqslam import SeqSLAMMatcher
from ..io import parameters as settings
from .evaluate import evaluate, load_frames


def learn_salience(templates: np.ndarray, queries: np.ndarray, *, grid: RegionGrid, tolerance: int = 2,
                   epochs: int = 2, seed: int = 0, parameters: SalienceParameters = SalienceParameters(),
                   options=None) -> SalienceLearner:
    """Train a :class:`SalienceLearner` on query frames against templates (same index = same place)."""
    if len(templates) != len(queries) or len(queries) == 0:
        raise ValueError(f"need as many templates as query frames (> 0), got {len(templates)} and {len(queries)}")
    if int(epochs) != epochs or epochs < 1:
        raise ValueError(f"epochs must be an integer >= 1, got {epochs}")
    if tolerance < 0:
        raise ValueError(f"tolerance must be >= 0 frames, got {tolerance}")
    matcher = SeqSLAMMatcher(grid) if options is None else SeqSLAMMatcher(grid, options=options)
    matcher.load_templates(np.asarray(templates))
    learner = SalienceLearner(grid, parameters=parameters, seed=seed)
    order_rng = np.random.default_rng(seed)
    index = np.arange(len(templates))
    for _ in range(int(epochs)):
        for i in order_rng.permutation(len(queries)).tolist():
            learner.train(matcher.region_differences(queries[i]), np.abs(index - i) <= tolerance)
    return learner


def run_experiment(reference_dir, query_dir, *, train_fraction: float = 0.5, tolerance: int = 2, seed: int = 0,
                   epochs: int = 2, parameters: SalienceParameters = SalienceParameters(), out_dir=None,
                   json_path=None, progress: bool = False, frames: tuple | None = None) -> dict:
    """Learn the mask on the first ``train_fraction`` of the route, evaluate the six masks on the rest.

    ``frames``: optional already loaded (reference, query) arrays instead of
    reading the folders. ``out_dir``: write ``experiment.png`` (PR curves and
    masks), ``salience.png`` (heat map), ``mask.npy`` (learned weights, usable as
    ``--mask-file``), ``salience_state.npz`` (learner) and ``experiment.json``.
    Returns the JSON document: per mask name ``recall_at_100p`` and ``auc``;
    ``mask`` (learned region weights); training and split details.
    """
    if not 0.0 < train_fraction < 1.0:
        raise ValueError(f"train_fraction must be in (0, 1), got {train_fraction}")
    camera = settings.default_parameters("camera_node")
    seqslam = settings.default_parameters("seqslam_node")
    pre = settings.preprocess_options(camera)
    grid = RegionGrid(pre.height, pre.width, rows=int(seqslam["mask_rows"]), cols=int(seqslam["mask_cols"]))
    options = settings.seqslam_options(seqslam, width=pre.width)
    if frames is None:
        reference = load_frames(reference_dir, options=pre, progress=progress)
        query = load_frames(query_dir, options=pre, progress=progress)
    else:
        reference, query = (np.asarray(f) for f in frames)
    count = min(len(reference), len(query))
    split = int(round(train_fraction * count))
    if split < 1 or count - split <= options.ds:
        raise ValueError(f"{count} frames split at {split}: need training frames and more than ds={options.ds} "
                         "test frames")
    start = time.perf_counter()
    learner = learn_salience(reference[:split], query[:split], grid=grid, tolerance=tolerance, epochs=epochs,
                             seed=seed, parameters=parameters, options=options)
    training_seconds = time.perf_counter() - start
    learned = learner.region_weights()
    evaluations, masks = {}, {}
    for name in PAPER_MASKS:
        masks[name] = paper_mask(name, learned)
        evaluations[name] = evaluate(reference[split:count], query[split:count], grid=grid, options=options,
                                     mask=masks[name], tolerance=tolerance, keep_matrix=False, progress=progress)
    document: dict = {name: {"recall_at_100p": ev.summary.recall_at_100p, "auc": ev.summary.auc,
                             "recall_at_1": ev.summary.recall_at_1} for name, ev in evaluations.items()}
    top, worst = document["top_region"]["recall_at_100p"], document["worst_region"]["recall_at_100p"]
    document.update({
        "mask": [float(w) for w in learned],
        "grid": [grid.rows, grid.cols],
        "top_region": document["top_region"] | {"region": int(np.argmax(learned))},
        "worst_region": document["worst_region"] | {"region": int(np.argmin(learned))},
        "top_over_worst_recall": (top / worst) if worst > 0 else (float("inf") if top > 0 else float("nan")),
        "training_seconds": training_seconds, "training_frames": split, "test_frames": count - split,
        "epochs": int(epochs), "iterations": learner.iterations, "frames_matched": learner.frames_matched,
        "macro_classifiers": learner.macro_classifiers, "tolerance": int(tolerance), "seed": int(seed),
        "train_fraction": float(train_fraction),
        "threshold": {"mode": parameters.threshold_mode, "value": parameters.threshold},
    })
    if out_dir is not None:
        from ..reporting.figures import plot_experiment, plot_salience

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        plot_experiment({n: ev.curve for n, ev in evaluations.items()}, masks, grid, out / "experiment.png",
                        title=f"held-out frames {split}..{count - 1} (tolerance {tolerance}), mask learned on 0..{split - 1}")
        plot_salience(learned, grid, query[split], out / "salience.png",
                      title=f"learned salience over query frame {split}")
        np.save(out / "mask.npy", learned.astype(np.float64))
        np.savez(out / "salience_state.npz", **learner.state())
        (out / "experiment.json").write_text(json.dumps(document, indent=2, default=_plain) + "\n")
        document["written"] = [str(out / n) for n in ("experiment.png", "salience.png", "mask.npy",
                                                       "salience_state.npz", "experiment.json")]
    if json_path is not None:
        Path(json_path).write_text(json.dumps(document, indent=2, default=_plain) + "\n")
    return document


def format_table(document: dict) -> str:
    """A plain-text table of the six masks (recall@100%P, AUC, recall@1) and the learned weights."""
    header = f"{'mask':<20} {'recall@100%P':>12} {'AUC':>7} {'recall@1':>9}"
    lines = [header, "-" * len(header)]
    for name in PAPER_MASKS:
        row = document[name]
        lines.append(f"{name:<20} {row['recall_at_100p']:>12.3f} {row['auc']:>7.3f} {row['recall_at_1']:>9.3f}")
    rows, cols = document["grid"]
    weights = np.asarray(document["mask"]).reshape(rows, cols)
    lines.append(f"top region {document['top_region']['region']}, worst region {document['worst_region']['region']}, "
                 f"top/worst recall@100%P = {document['top_over_worst_recall']:.1f}")
    lines.append(f"learned weights ({rows}x{cols}, row-major):")
    lines.extend("  " + " ".join(f"{w:.2f}" for w in row) for row in weights)
    lines.append(f"training: {document['training_frames']} frames x {document['epochs']} epochs in "
                 f"{document['training_seconds']:.1f} s; tested on {document['test_frames']} held-out frames")
    return "\n".join(lines)


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
