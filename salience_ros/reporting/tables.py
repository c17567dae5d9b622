"""Plain-text tables the commands print: evaluation rows, the run's figures, the experiment, bag contents."""
from __future__ import annotations

from datetime import datetime, timezone

import numpy as np

from ..core.evaluation import Evaluation, Summary
from ..core.regions import PAPER_MASKS


def format_evaluation_table(rows: list[tuple[str, Evaluation]]) -> str:
    """A table of recall@100%P, AUC, recall@1 (fractions, higher is better), tolerance and ms per frame."""
    header = f"{'run':<24} {'recall@100%P':>12} {'AUC':>7} {'recall@1':>9} {'tol':>4} {'frames':>7} {'ms/frame':>9}"
    lines = [header, "-" * len(header)]
    for name, ev in rows:
        s = ev.summary
        lines.append(f"{name:<24} {s.recall_at_100p:>12.3f} {s.auc:>7.3f} {s.recall_at_1:>9.3f} "
                     f"{ev.tolerance:>4d} {ev.matches.size:>7d} {ev.ms_per_frame:>9.2f}")
    return "\n".join(lines)


def format_run_table(name: str, summary: Summary, *, tolerance_m: float, queries: int) -> str:
    """The figures of a run over DDS: one row for bag ``name`` (tolerance in metres)."""
    header = f"{'bag':<28} {'recall@100%P':>12} {'AUC':>7} {'recall@1':>9} {'tolerance':>10} {'queries':>8}"
    return (header + "\n" + "-" * len(header) + "\n"
            + f"{name:<28} {summary.recall_at_100p:>12.3f} {summary.auc:>7.3f} {summary.recall_at_1:>9.3f} "
              f"{tolerance_m:>8.1f} m {queries:>8d}")


def format_experiment_table(document: dict) -> str:
    """The six masks (recall@100%P, AUC, recall@1) and the learned weights of an experiment document."""
    header = f"{'mask':<20} {'recall@100%P':>12} {'AUC':>7} {'recall@1':>9}"
    lines = [header, "-" * len(header)]
    for name in PAPER_MASKS:
        row = document[name]
        lines.append(f"{name:<20} {row['recall_at_100p']:>12.3f} {row['auc']:>7.3f} {row['recall_at_1']:>9.3f}")
    rows, cols = document["grid"]
    weights = np.asarray(document["mask"]).reshape(rows, cols)
    ratio = document["top_over_worst_recall"]
    lines.append(f"top region {document['top_region']['region']}, worst region {document['worst_region']['region']}, "
                 f"top/worst recall@100%P = "
                 + (f"{ratio:.1f}" if ratio is not None else "none (the worst region's recall@100%P is 0)"))
    lines.append(f"learned weights ({rows}x{cols}, row-major):")
    lines.extend("  " + " ".join(f"{w:.2f}" for w in row) for row in weights)
    lines.append(f"training: {document['training_frames']} frames x {document['epochs']} epochs in "
                 f"{document['training_seconds']:.1f} s; tested on {document['test_frames']} held-out frames")
    return "\n".join(lines)


def _time(ns: int) -> str:
    stamp = datetime.fromtimestamp(ns / 1e9, tz=timezone.utc)
    return f"{stamp:%Y-%m-%d %H:%M:%S}.{ns % 1_000_000_000:09d} UTC ({ns // 1_000_000_000}.{ns % 1_000_000_000:09d})"


def format_bag_info(info: dict) -> str:
    """Multi-line text of a :func:`salience_ros.io.bags.bag_summary` dict (like ``ros2 bag info``)."""
    lines = [
        f"bag:        {info['path']}",
        f"storage:    {info['storage']} ({len(info['files'])} file{'s' if len(info['files']) != 1 else ''}: "
        f"{', '.join(info['files']) or '-'})"
        + ("  [no metadata.yaml: storage files read directly]" if info.get("reindexed") else ""),
        *[f"cut short:  {name} has no valid mcap footer (a killed recording?): {count} complete messages "
          "read up to the cut" for name, count in info.get("cut_short", {}).items()],
        f"messages:   {info['message_count']}",
        f"duration:   {info['duration_ns'] / 1e9:.3f} s",
    ]
    if info["message_count"]:
        lines += [f"start:      {_time(info['start_ns'])}", f"end:        {_time(info['end_ns'])}"]
    topics = info["topics"]
    lines.append(f"topics:     {len(topics)}")
    if topics:
        name_width = max(len(name) for name in topics)
        type_width = max(len(str(t["type"])) for t in topics.values())
        count_width = max(len(str(t["count"])) for t in topics.values())
        for name, topic in topics.items():
            lines.append(f"  {name:<{name_width}}  {str(topic['type']):<{type_width}}  "
                         f"{topic['count']:>{count_width}} messages")
    return "\n".join(lines)
