"""``salience-ros experiment``: learn a region mask with UCS on part of a route, test the paper's six masks.

Protocol (paper section 3.3 and Table 1, on a held-out part of the route):

1. Load both folders (shipped camera / seqslam defaults).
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

import time
from pathlib import Path

import numpy as np

from ..core.evaluation import evaluate
from ..core.regions import PAPER_MASKS, RegionGrid, paper_mask
from ..core.salience import SalienceLearner, SalienceParameters
from ..core.seqslam import TemplateStore
from ..io import parameters as settings
from .options import frames as frame_count
from .options import read_folder

HELP = "the paper's experiment: learn the mask with UCS, compare the six masks"
DESCRIPTION = ("Learn region salience with UCS on the first --train-fraction of the route (reference "
               "images as templates, query images with ground truth: same index = same place within "
               "--tolerance frames), then evaluate the paper's six masks (Table 1) on the rest of the "
               "route with the online matcher, and print recall at 100%% precision and AUC (Table 2).")


def add_arguments(parser) -> None:
    parser.add_argument("--reference", required=True, metavar="DIR")
    parser.add_argument("--query", required=True, metavar="DIR")
    parser.add_argument("--train-fraction", type=float, default=0.5, metavar="F",
                        help="share of the route (from its start) to learn on; the rest is held out (default 0.5)")
    parser.add_argument("--tolerance", type=frame_count, default=2, metavar="FRAMES", help="default 2")
    parser.add_argument("--epochs", type=int, default=2, help="passes over the training frames (default 2)")
    parser.add_argument("--seed", type=int, default=0, help="learner seed, >= 0 (default 0)")
    parser.add_argument("--out", metavar="DIR", help="output folder (default out/experiment-<date>-<time>)")
    parser.add_argument("--json", metavar="PATH", help="write the table and learned mask as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def main(args) -> int:
    from ..io.files import check_writable
    from ..reporting.tables import format_experiment_table

    out = Path(args.out) if args.out else Path("out") / time.strftime("experiment-%Y%m%d-%H%M%S")
    check_arguments(train_fraction=args.train_fraction, tolerance=args.tolerance, epochs=args.epochs, seed=args.seed)
    check_writable(out, what="--out", folder=True)  # before any training: the results must have a place
    if args.json:
        check_writable(args.json, what="--json")
    document = run_experiment(args.reference, args.query, train_fraction=args.train_fraction,
                              tolerance=args.tolerance, seed=args.seed, epochs=args.epochs, out_dir=out,
                              json_path=args.json, progress=not args.quiet)
    print(format_experiment_table(document))
    print(f"wrote {out}/ (experiment.png, salience.png, mask.npy, experiment.json)"
          + (f" and {args.json}" if args.json else ""))
    return 0


def check_arguments(*, train_fraction: float, tolerance: int, epochs: int, seed: int) -> None:
    """ValueError naming the first argument of the experiment that cannot be used."""
    if not 0.0 < train_fraction < 1.0:
        raise ValueError(f"--train-fraction must be in (0, 1), got {train_fraction}")
    if int(tolerance) != tolerance or tolerance < 0:
        raise ValueError(f"--tolerance must be a whole number of frames >= 0, got {tolerance}")
    if int(epochs) != epochs or epochs < 1:
        raise ValueError(f"--epochs must be an integer >= 1, got {epochs}")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"--seed must be an integer >= 0, got {seed}")


def check_split(count: int, split: int, *, ds: int, epochs: int, parameters: SalienceParameters) -> None:
    """ValueError unless ``split`` of ``count`` frames leaves enough to learn on and to test."""
    if split < 1 or count - split <= ds:
        raise ValueError(f"{count} frames split at {split}: need training frames and more than ds={ds} "
                         "test frames")
    if split * epochs < parameters.weight_min_experience:
        raise ValueError(f"too few training frames: {split} x {epochs} epochs, but a rule needs "
                         f"{parameters.weight_min_experience} to count in the learned mask; use a longer route, "
                         "a larger --train-fraction or more --epochs")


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
    store = TemplateStore(grid) if options is None else TemplateStore(grid, offsets=options.offsets)
    store.load_templates(np.asarray(templates))
    learner = SalienceLearner(grid, parameters=parameters, seed=seed)
    order_rng = np.random.default_rng(seed)
    index = np.arange(len(templates))
    for _ in range(int(epochs)):
        for i in order_rng.permutation(len(queries)).tolist():
            learner.train(store.region_differences(queries[i]), np.abs(index - i) <= tolerance)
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
    from ..reporting.outputs import write_experiment, write_json
    from ..reporting.progress import Progress

    check_arguments(train_fraction=train_fraction, tolerance=tolerance, epochs=epochs, seed=seed)
    camera = settings.default_parameters("camera_node")
    seqslam = settings.default_parameters("seqslam_node")
    pre = settings.preprocess_options(camera)
    grid = RegionGrid(pre.height, pre.width, rows=int(seqslam["mask_rows"]), cols=int(seqslam["mask_cols"]))
    options = settings.seqslam_options(seqslam, width=pre.width)
    if frames is None:
        from ..io.images import list_images
        files = list_images(reference_dir), list_images(query_dir)
        sizes = [len(f) for f in files]
    else:
        sizes = [len(f) for f in frames]
    count = min(sizes)
    split = int(round(train_fraction * count))
    check_split(count, split, ds=options.ds, epochs=epochs, parameters=parameters)
    if frames is None:
        reference = read_folder(reference_dir, options=pre, progress=progress, files=files[0])
        query = read_folder(query_dir, options=pre, progress=progress, files=files[1])
    else:
        reference, query = (np.asarray(f) for f in frames)
    start = time.perf_counter()
    learner = learn_salience(reference[:split], query[:split], grid=grid, tolerance=tolerance, epochs=epochs,
                             seed=seed, parameters=parameters, options=options)
    training_seconds = time.perf_counter() - start
    learned = learner.region_weights()
    if np.ptp(learned) == 0:
        raise ValueError(f"the learned mask is uniform after {split} training frames x {epochs} epochs "
                         f"({learner.iterations} iterations): too few training frames for UCS to tell the regions "
                         "apart; use a longer route, a larger --train-fraction or more --epochs")
    evaluations, masks = {}, {}
    for name in PAPER_MASKS:
        masks[name] = paper_mask(name, learned)
        bar = Progress(count - split, label="matching", enabled=progress)
        evaluations[name] = evaluate(reference[split:count], query[split:count], grid=grid, options=options,
                                     mask=masks[name], tolerance=tolerance, keep_matrix=False, progress=bar.update)
        bar.close()
    document: dict = {name: {"recall_at_100p": ev.summary.recall_at_100p, "auc": ev.summary.auc,
                             "recall_at_1": ev.summary.recall_at_1} for name, ev in evaluations.items()}
    top, worst = document["top_region"]["recall_at_100p"], document["worst_region"]["recall_at_100p"]
    document.update({
        "mask": [float(w) for w in learned],
        "grid": [grid.rows, grid.cols],
        "top_region": document["top_region"] | {"region": int(np.argmax(learned))},
        "worst_region": document["worst_region"] | {"region": int(np.argmin(learned))},
        # JSON null when the worst region recalls nothing (write_json: strict JSON, no Infinity)
        "top_over_worst_recall": (top / worst) if worst > 0 else None,
        "training_seconds": training_seconds, "training_frames": split, "test_frames": count - split,
        "epochs": int(epochs), "iterations": learner.iterations, "frames_matched": learner.frames_matched,
        "macro_classifiers": learner.macro_classifiers, "tolerance": int(tolerance), "seed": int(seed),
        "train_fraction": float(train_fraction),
        "threshold": {"mode": parameters.threshold_mode, "value": parameters.threshold},
    })
    if out_dir is not None:
        document["written"] = [str(p) for p in write_experiment(
            out_dir, curves={n: ev.curve for n, ev in evaluations.items()}, masks=masks, grid=grid, learned=learned,
            frame=query[split], learner_state=learner.state(), document=document, split=split, count=count,
            tolerance=tolerance)]
    if json_path is not None:
        write_json(document, json_path)
    return document
