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

"""Files a command writes: an evaluation's figures and CSV, an experiment's, JSON documents."""

from __future__ import annotations

import csv
from dataclasses import asdict
import json
import math
from pathlib import Path

import numpy as np

from .figures import (
    plot_difference_matrix,
    plot_experiment,
    plot_pr_curves,
    plot_runs,
    plot_salience,
)
from ..core.evaluation import Evaluation, PrecisionRecall, threshold_at_full_precision
from ..core.regions import RegionGrid


def json_default(value):
    """``json.dumps(default=...)``: numpy scalars and arrays, dataclasses."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if hasattr(value, '__dataclass_fields__'):
        return asdict(value)
    raise TypeError(f'not JSON serialisable: {type(value).__name__}')


def strict_json(value):
    """
    ``value`` with numpy values as plain numbers and every NaN or infinity as None (JSON null).

    JSON has no Infinity or NaN, and strict readers refuse them.
    """
    if isinstance(value, dict):
        return {str(k): strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    if isinstance(value, (np.generic, np.ndarray)) or hasattr(value, '__dataclass_fields__'):
        return strict_json(json_default(value))
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(document: dict, path) -> Path:
    """
    Write ``document`` as indented, strict JSON.

    numpy values as plain numbers, NaN and infinities as null; ``allow_nan=False`` checks it.
    """
    path = Path(path)
    if path.parent != path:
        path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(strict_json(document), indent=2, allow_nan=False) + '\n')
    return path


def write_outputs(ev: Evaluation, out_dir, *, title: str) -> list[Path]:
    """Write ``pr_curve.png``, ``matches.csv`` and ``difference_matrix.png`` into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [
        plot_pr_curves(
            {title: ev.curve}, out / 'pr_curve.png', title=f'{title} (tolerance {ev.tolerance})'
        )
    ]
    with open(out / 'matches.csv', 'w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(['query', 'template', 'score', 'true_template', 'correct'])
        for k in range(ev.matches.size):
            writer.writerow(
                [
                    k,
                    int(ev.matches[k]),
                    f'{ev.scores[k]:.6g}',
                    int(ev.truth[k]),
                    int(ev.correct[k]),
                ]
            )
    written.append(out / 'matches.csv')
    if ev.difference_matrix is not None:
        accepted = ev.scores >= threshold_at_full_precision(ev.curve)
        written.append(
            plot_difference_matrix(
                ev.difference_matrix,
                out / 'difference_matrix.png',
                matches=ev.matches,
                accepted=accepted,
                title=f'{title}: difference matrix and matches',
            )
        )
    return written


def write_experiment(
    out_dir,
    *,
    curves: dict[str, PrecisionRecall],
    masks: dict[str, np.ndarray],
    grid: RegionGrid,
    learned: np.ndarray,
    deployed: np.ndarray,
    frame: np.ndarray,
    learner_state: dict,
    document: dict,
    runs: list[dict],
    test: tuple[int, int],
    tolerance: int,
) -> list[Path]:
    """
    Write the experiment's figures, masks, learner state and JSON document.

    ``experiment.png``, ``runs.png``, ``salience.png``, ``mask.npy``, ``masks.npz``,
    ``salience_state.npz`` and ``experiment.json``.

    ``curves``/``masks``/``learned``/``deployed``/``learner_state``: of the first run, which
    tested on frames ``test`` (first, last); ``frame``: the query frame the salience is drawn over.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    first, last = test
    plot_experiment(
        curves,
        masks,
        grid,
        out / 'experiment.png',
        title=f'fold 0, seed {runs[0]["seed"]}: test frames {first}..{last} (tolerance '
        f'{tolerance})',
    )
    plot_runs(
        runs,
        list(masks),
        out / 'runs.png',
        title=f'{len(runs)} runs ({document.get("folds", "?")} folds x '
        f'{len(document.get("seeds", []))} seeds), '
        'a dot per run, the bar their mean',
    )
    plot_salience(
        learned,
        grid,
        frame,
        out / 'salience.png',
        title=f'learned salience over query frame {first}',
    )
    np.save(out / 'mask.npy', np.asarray(deployed, dtype=np.float64))
    np.savez(
        out / 'masks.npz',
        raw=np.array([r['mask_raw'] for r in runs]),
        deployed=np.array([r['mask'] for r in runs]),
        fold=np.array([r['fold'] for r in runs]),
        seed=np.array([r['seed'] for r in runs]),
    )
    np.savez(out / 'salience_state.npz', **learner_state)
    write_json(document, out / 'experiment.json')
    return [
        out / n
        for n in (
            'experiment.png',
            'runs.png',
            'salience.png',
            'mask.npy',
            'masks.npz',
            'salience_state.npz',
            'experiment.json',
        )
    ]
