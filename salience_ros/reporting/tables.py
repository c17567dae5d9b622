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
Plain-text tables the commands print.

Evaluation rows, the run's figures, the experiment, bag contents.
"""

from __future__ import annotations

from datetime import datetime, timezone

import numpy as np

from ..core.evaluation import Evaluation, Summary

#: The experiment's masks, in table order (as salience_ros.commands.experiment.MASKS).
EXPERIMENT_MASKS = (
    'uniform',
    'ucs',
    'ucs_raw',
    'discriminability',
    'inverse_ucs',
    'binary_inverse_ucs',
    'top_region',
    'worst_region',
)


def format_evaluation_table(rows: list[tuple[str, Evaluation]]) -> str:
    """
    Return a table of recall@100%P, AUC, recall@1, tolerance and ms per frame.

    Fractions, higher is better.
    """
    header = (
        f'{"run":<24} {"recall@100%P":>12} {"AUC":>7} {"recall@1":>9} {"tol":>4} '
        f'{"frames":>7} {"ms/frame":>9}'
    )
    lines = [header, '-' * len(header)]
    for name, ev in rows:
        s = ev.summary
        lines.append(
            f'{name:<24} {s.recall_at_100p:>12.3f} {s.auc:>7.3f} {s.recall_at_1:>9.3f} '
            f'{ev.tolerance:>4d} {ev.matches.size:>7d} {ev.ms_per_frame:>9.2f}'
        )
    return '\n'.join(lines)


def format_run_table(name: str, summary: Summary, *, tolerance_m: float, queries: int) -> str:
    """Return the figures of a run over DDS: one row for bag ``name`` (tolerance in metres)."""
    header = (
        f'{"bag":<28} {"recall@100%P":>12} {"AUC":>7} {"recall@1":>9} {"tolerance":>10} '
        f'{"queries":>8}'
    )
    return (
        header
        + '\n'
        + '-' * len(header)
        + '\n'
        + f'{name:<28} {summary.recall_at_100p:>12.3f} {summary.auc:>7.3f} '
        f'{summary.recall_at_1:>9.3f} '
        f'{tolerance_m:>8.1f} m {queries:>8d}'
    )


def format_experiment_table(document: dict) -> str:
    """
    Return per mask the mean, spread and worst run of recall@100%P and AUC, and more.

    Then the gains, the region ratio, the masks' seed-to-seed difference and the first run's
    weights.
    """
    runs = document['runs']
    header = (
        f'{"mask":<20} {"recall@100%P mean ± sd":>22} {"worst":>6} {"AUC mean ± sd":>15} '
        f'{"worst":>6} '
        f'{"recall@1":>8}'
    )
    lines = [
        f'{len(runs)} runs: {document["folds"]} folds x {len(document["seeds"])} seeds '
        f'(seeds {document["seeds"][0]}..{document["seeds"][-1]})',
        header,
        '-' * len(header),
    ]
    for name in EXPERIMENT_MASKS:
        row = document[name]
        lines.append(
            f'{name:<20} {row["recall_at_100p"]:>14.3f} ± {row["std"]["recall_at_100p"]:.3f} '
            f'{row["worst"]["recall_at_100p"]:>6.3f} {row["auc"]:>7.3f} ± {row["std"]["auc"]:.3f} '
            f'{row["worst"]["auc"]:>6.3f} {row["recall_at_1"]:>8.3f}'
        )
    gain = document['ucs_gain']
    lines.append(
        f'ucs - uniform per run: recall@100%P {gain["recall_at_100p"]["mean"]:+.3f} mean, '
        f'{gain["recall_at_100p"]["worst"]:+.3f} worst; AUC {gain["auc"]["mean"]:+.3f} mean, '
        f'{gain["auc"]["worst"]:+.3f} worst'
    )
    alphas = [run['guard']['alpha'] for run in runs]
    lines.append(
        'guard (blend uniform -> learned chosen on validation frames): '
        + ', '.join(f'f{run["fold"]}s{run["seed"]} {a:g}' for run, a in zip(runs, alphas))
    )
    ratio = document['top_over_worst_auc']['worst']
    lines.append(
        'top / worst single region AUC, worst run: '
        + (f'{ratio:.1f}x' if ratio is not None else "unbounded (a worst region's AUC is 0)")
    )
    difference = document['mask_difference']
    if difference['raw'] is not None:
        lines.append(
            'seed-to-seed mask difference (mean |delta| per region): learned '
            f'{difference["raw"]:.3f}, '
            f'deployed {difference["deployed"]:.3f}'
        )
    rows, cols = document['grid']
    lines.append(
        f'learned weights of fold {runs[0]["fold"]}, seed {runs[0]["seed"]} ({rows}x{cols}, '
        'row-major):'
    )
    lines.extend(
        '  ' + ' '.join(f'{w:.2f}' for w in row)
        for row in np.asarray(runs[0]['mask_raw']).reshape(rows, cols)
    )
    lines.append(
        f'training: {runs[0]["training_frames"]} frames x {document["epochs"]} epochs, '
        f'{document["training_seconds"]:.1f} s a run on average; validation '
        f'{runs[0]["validation_frames"]} '
        'frames; each fold tested on its own segment'
    )
    return '\n'.join(lines)


def _time(ns: int) -> str:
    stamp = datetime.fromtimestamp(ns / 1e9, tz=timezone.utc)
    return (
        f'{stamp:%Y-%m-%d %H:%M:%S}.{ns % 1_000_000_000:09d} UTC '
        f'({ns // 1_000_000_000}.{ns % 1_000_000_000:09d})'
    )


def format_bag_info(info: dict) -> str:
    """
    Return multi-line text of a :func:`salience_ros.io.bags.bag_summary` dict.

    Like ``ros2 bag info``.
    """
    lines = [
        f'bag:        {info["path"]}',
        f'storage:    {info["storage"]} ({len(info["files"])} '
        f'file{"s" if len(info["files"]) != 1 else ""}: '
        f'{", ".join(info["files"]) or "-"})'
        + ('  [no metadata.yaml: storage files read directly]' if info.get('reindexed') else ''),
        *[
            f'cut short:  {name} has no valid mcap footer (a killed recording?): {count} complete '
            'messages '
            'read up to the cut'
            for name, count in info.get('cut_short', {}).items()
        ],
        f'messages:   {info["message_count"]}',
        f'duration:   {info["duration_ns"] / 1e9:.3f} s',
    ]
    if info['message_count']:
        lines += [f'start:      {_time(info["start_ns"])}', f'end:        {_time(info["end_ns"])}']
    topics = info['topics']
    lines.append(f'topics:     {len(topics)}')
    if topics:
        name_width = max(len(name) for name in topics)
        type_width = max(len(str(t['type'])) for t in topics.values())
        count_width = max(len(str(t['count'])) for t in topics.values())
        for name, topic in topics.items():
            lines.append(
                f'  {name:<{name_width}}  {str(topic["type"]):<{type_width}}  '
                f'{topic["count"]:>{count_width}} messages'
            )
    return '\n'.join(lines)


def format_windows_table(document: dict, *, rows: int = 10) -> str:
    """Return the best windows of ``salience-ros advise-fov`` and the recommendation, as text."""
    whole = document['whole_view']['held_out']
    lines = [
        f'{"window":<8} {"regions":<30} {"roi (x, y, w, h)":<18} {"R@100P":>7} {"AUC":>6} '
        f'{"learn AUC":>9} {"salience":>8}'
    ]

    def line(label, entry):
        regions = ','.join(str(r) for r in entry['regions'])
        roi = ', '.join(str(v) for v in entry['roi'])
        return (
            f'{label:<8} {regions:<30} {roi:<18} {entry["recall_at_100p"]:>7.3f} '
            f'{entry["auc"]:>6.3f} {entry["learning_part"]["auc"]:>9.3f} '
            f'{entry["salience"]:>8.2f}'
        )

    for entry in document['windows'][:rows]:
        lines.append(line(entry['shape'], entry))
    lines.append(line('worst', document['worst']))
    recommended = document['recommended']
    lines.append(
        f'whole view: R@100P {whole["recall_at_100p"]:.3f}, AUC {whole["auc"]:.3f} '
        f'({document["held_out_frames"]} held-out frames)'
    )
    lines.append(
        f'recommended: camera_node roi [{", ".join(str(v) for v in recommended["roi"])}] '
        f'(regions {",".join(str(r) for r in recommended["regions"])}, {recommended["shape"]}): '
        f'held-out R@100P {recommended["recall_at_100p"]:.3f}, AUC {recommended["auc"]:.3f}; '
        f'{recommended["reason"]}'
    )
    return '\n'.join(lines)
