"""``salience-ros evaluate``: online SeqSLAM over two image folders, with figures."""
from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..core.evaluation import PrecisionRecall, Summary, correct_by_index, precision_recall
from ..core.preprocess import PreprocessOptions, preprocess
from ..core.regions import RegionGrid
from ..core.seqslam import SeqSLAMMatcher, SeqSLAMOptions
from ..io.images import list_images, read_image
from ..reporting.progress import Progress


@dataclass
class Evaluation:
    """The outcome of matching every query frame once.

    ``matches``: best template per query; ``scores``: its distinctiveness margin
    (higher is better); ``truth``: true template (-1 = none); ``correct`` at
    ``tolerance`` frames; ``ms_per_frame``: mean matching time per query (ms).
    """

    matches: np.ndarray
    scores: np.ndarray
    truth: np.ndarray
    correct: np.ndarray
    tolerance: int
    summary: Summary
    curve: PrecisionRecall
    ms_per_frame: float
    difference_matrix: np.ndarray | None

    @classmethod
    def scored(cls, matches, scores, truth, *, tolerance: int, ms_per_frame: float,
               difference_matrix: np.ndarray | None = None) -> "Evaluation":
        """Score candidate ``matches`` against ``truth`` at ``tolerance`` frames."""
        correct = correct_by_index(matches, truth, tolerance=tolerance)
        positives = max(int(np.sum(truth >= 0)), 1)
        curve = precision_recall(scores, correct, positives=positives)
        return cls(matches, scores, truth, correct, tolerance, Summary.from_curve(curve, correct, positives=positives),
                   curve, ms_per_frame, difference_matrix)

    def at_tolerance(self, tolerance: int) -> "Evaluation":
        """The same matches scored at another tolerance (no difference matrix)."""
        return Evaluation.scored(self.matches, self.scores, self.truth, tolerance=tolerance,
                                 ms_per_frame=self.ms_per_frame)

    def figures(self) -> dict:
        """The headline figures as plain numbers (the ``--json`` document)."""
        return {"recall_at_100p": self.summary.recall_at_100p, "auc": self.summary.auc,
                "recall_at_1": self.summary.recall_at_1, "tolerance": self.tolerance,
                "frames": int(self.matches.size), "ms_per_frame": self.ms_per_frame}


def load_frames(folder, *, options: PreprocessOptions, progress: bool = True) -> np.ndarray:
    """Read and preprocess every image of ``folder`` (sorted by name): (count, h, w) uint8."""
    files = list_images(folder)
    bar = Progress(len(files), label=f"reading {Path(folder).name}", enabled=progress)
    frames = np.empty((len(files), options.height, options.width), dtype=np.uint8)
    for k, path in enumerate(files):
        frames[k] = preprocess(read_image(path), options=options)
        bar.update()
    bar.close()
    return frames


def run_matcher(templates: np.ndarray, queries: np.ndarray, *, grid: RegionGrid, options: SeqSLAMOptions,
                mask=None, keep_matrix: bool = True, progress: bool = True):
    """Match every query online against ``templates``; return matches, scores, ms/frame, matrix."""
    matcher = SeqSLAMMatcher(grid, options=options, mask=mask)
    matcher.load_templates(templates)
    matches = np.empty(len(queries), dtype=np.int64)
    scores = np.empty(len(queries), dtype=np.float64)
    matrix = np.empty((len(templates), len(queries)), dtype=np.float32) if keep_matrix else None
    bar = Progress(len(queries), label="matching", enabled=progress)
    elapsed = 0.0
    for k, frame in enumerate(queries):
        start = time.perf_counter()
        match = matcher.match(frame)
        elapsed += time.perf_counter() - start
        matches[k], scores[k] = match.template_index, match.score
        if matrix is not None:
            matrix[:, k] = matcher.last_difference
        bar.update()
    bar.close()
    return matches, scores, 1000.0 * elapsed / max(len(queries), 1), matrix


def evaluate(templates: np.ndarray, queries: np.ndarray, *, grid: RegionGrid, options: SeqSLAMOptions,
             mask=None, truth=None, tolerance: int = 2, keep_matrix: bool = True,
             progress: bool = True) -> Evaluation:
    """Run the online matcher and score it; ``truth`` defaults to same index = same place."""
    truth = np.arange(len(queries)) if truth is None else np.asarray(truth, dtype=np.int64)
    matches, scores, ms, matrix = run_matcher(templates, queries, grid=grid, options=options, mask=mask,
                                              keep_matrix=keep_matrix, progress=progress)
    return Evaluation.scored(matches, scores, truth, tolerance=tolerance, ms_per_frame=ms, difference_matrix=matrix)


def format_table(rows: list[tuple[str, Evaluation]]) -> str:
    """A plain-text table of recall@100%P, AUC, recall@1, tolerance and ms per frame."""
    header = f"{'run':<24} {'recall@100%P':>12} {'AUC':>7} {'recall@1':>9} {'tol':>4} {'frames':>7} {'ms/frame':>9}"
    lines = [header, "-" * len(header)]
    for name, ev in rows:
        s = ev.summary
        lines.append(f"{name:<24} {s.recall_at_100p:>12.3f} {s.auc:>7.3f} {s.recall_at_1:>9.3f} "
                     f"{ev.tolerance:>4d} {ev.matches.size:>7d} {ev.ms_per_frame:>9.2f}")
    return "\n".join(lines)


def threshold_at_full_precision(ev: Evaluation) -> float:
    """Lowest score threshold that still gives 100% precision (inf when none does)."""
    perfect = ev.curve.precision >= 1.0
    return float(ev.curve.thresholds[perfect].min()) if np.any(perfect) else float("inf")


def write_outputs(ev: Evaluation, out_dir, *, title: str) -> list[Path]:
    """Write ``pr_curve.png``, ``matches.csv`` and ``difference_matrix.png`` into ``out_dir``."""
    from ..reporting.figures import plot_difference_matrix, plot_pr_curves

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [plot_pr_curves({title: ev.curve}, out / "pr_curve.png", title=f"{title} (tolerance {ev.tolerance})")]
    with open(out / "matches.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["query", "template", "score", "true_template", "correct"])
        for k in range(ev.matches.size):
            writer.writerow([k, int(ev.matches[k]), f"{ev.scores[k]:.6g}", int(ev.truth[k]), int(ev.correct[k])])
    written.append(out / "matches.csv")
    if ev.difference_matrix is not None:
        accepted = ev.scores >= threshold_at_full_precision(ev)
        written.append(plot_difference_matrix(ev.difference_matrix, out / "difference_matrix.png",
                                              matches=ev.matches, accepted=accepted,
                                              title=f"{title}: difference matrix and matches"))
    return written


def write_json(ev: Evaluation, path, **extra) -> Path:
    """Write the headline figures (plus ``extra`` keys) as JSON."""
    document = ev.figures() | extra
    Path(path).write_text(json.dumps(document, indent=2, default=_plain) + "\n")
    return Path(path)


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if hasattr(value, "__dataclass_fields__"):
        return asdict(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
