#!/usr/bin/env python3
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
Our UCS beside xcsf and scikit-ExSTraCS on the 11- and 20-bit multiplexers.

Benchmark only: the peers are NOT project dependencies and must never go into
requirements.txt. Set-up (a separate venv next to the project's):

    python3 -m venv .venv-bench
    .venv-bench/bin/pip install -r bench/requirements-peers.txt
    .venv-bench/bin/python bench/ucs_speed.py            # from the repo root

Protocol: per problem and seed, every learner gets the same stream of training
instances (uniformly random inputs, seeded) for the same number of training
iterations, then is scored on the same held-out instances (all 2048 inputs of
the 11-multiplexer; 2000 random ones of the 20-multiplexer). iterations/s
counts training time only.

* ours: ``salience_ros.core.ucs.UCS`` with the literature defaults
  (N = 800 / 2000, acc0 .99, nu 10, beta .2, theta_GA 25, tau .4, chi .8, mu .04).
* xcsf: XCS (xcsf's classifier systems are reinforcement learners) with ternary
  conditions and constant predictions, single-step, explore trials with reward
  1000 for the right class and 0 otherwise, one thread, the same N, theta_GA 25,
  tournament .4, subsumption on, p# .33; tested by exploit decisions without update.
  It learns from reward, not the label, so it is expected to need more trials.
* scikit-ExSTraCS: ``ExSTraCS(learning_iterations=..., N=...)`` fitted on the
  training stream (it cycles its training set, so it is given exactly the
  stream as its data), the rest its defaults (it is a pure-Python UCS descendant).

A peer that cannot be imported or fails is reported as such, never faked.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from salience_ros.core.ucs import multiplexer_labels, UCS, UCSParameters  # noqa: E402

PROBLEMS = {
    11: {'address': 3, 'population': 800, 'iterations': 15_000},
    20: {'address': 4, 'population': 2000, 'iterations': 60_000},
}


def held_out(bits: int) -> tuple[np.ndarray, np.ndarray]:
    address = PROBLEMS[bits]['address']
    if bits == 11:
        X = ((np.arange(2048)[:, None] >> np.arange(10, -1, -1)) & 1).astype(bool)
    else:
        X = np.random.default_rng(99).random((2000, bits)) < 0.5
    return X, multiplexer_labels(X, address)


def stream(bits: int, iterations: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    X = np.random.default_rng(1000 + seed).random((iterations, bits)) < 0.5
    return X, multiplexer_labels(X, PROBLEMS[bits]['address'])


def run_ours(bits, X, y, X_test, y_test, seed):
    model = UCS(
        bits, 2, parameters=UCSParameters(population_size=PROBLEMS[bits]['population']), seed=seed
    )
    start = time.perf_counter()
    model.fit(X, y, iterations=len(X), order='cycle')
    seconds = time.perf_counter() - start
    return seconds, float(np.mean(model.predict(X_test) == y_test))


def run_xcsf(bits, X, y, X_test, y_test, seed):
    import xcsf

    model = xcsf.XCS(
        x_dim=bits,
        y_dim=1,
        n_actions=2,
        pop_size=PROBLEMS[bits]['population'],
        max_trials=1,
        perf_trials=10**9,
        random_state=seed,
        omp_num_threads=1,
        p_explore=1.0,
        condition={'type': 'ternary', 'args': {'bits': 1, 'p_dontcare': 0.33}},
        prediction={'type': 'constant'},
        action={'type': 'integer'},
        ea={
            'select_type': 'tournament',
            'select_size': 0.4,
            'theta_ea': 25,
            'subsumption': True,
            'p_crossover': 0.8,
        },
        set_subsumption=True,
        theta_sub=20,
        beta=0.2,
        alpha=0.1,
        nu=5,
        e0=0.01,
    )
    Xf, Xt = X.astype(np.float64), X_test.astype(np.float64)
    labels = y.tolist()
    start = time.perf_counter()
    for j in range(len(Xf)):
        model.init_trial()
        model.init_step()
        action = model.decision(Xf[j], True)
        model.update(1000.0 if action == labels[j] else 0.0, True)
        model.end_step()
        model.end_trial()
    seconds = time.perf_counter() - start
    right = 0
    for j in range(len(Xt)):
        model.init_trial()
        model.init_step()
        right += int(model.decision(Xt[j], False) == y_test[j])
        model.end_step()
        model.end_trial()
    return seconds, right / len(Xt)


def run_exstracs(bits, X, y, X_test, y_test, seed):
    from skExSTraCS import ExSTraCS

    model = ExSTraCS(
        learning_iterations=len(X), N=PROBLEMS[bits]['population'], nu=10, random_state=seed
    )
    start = time.perf_counter()
    model.fit(X.astype(np.float64), y)
    seconds = time.perf_counter() - start
    return seconds, float(np.mean(model.predict(X_test.astype(np.float64)) == y_test))


PEERS = {'ours (UCS)': run_ours, 'xcsf (XCS, C)': run_xcsf, 'scikit-ExSTraCS': run_exstracs}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument(
        '--problems', type=int, nargs='+', default=[11, 20], choices=sorted(PROBLEMS)
    )
    parser.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2])
    parser.add_argument(
        '--iterations', type=int, help='override the iteration budget of every problem'
    )
    parser.add_argument('--skip', nargs='*', default=[], help='peers to skip: xcsf exstracs')
    args = parser.parse_args(argv)
    results: dict = {}
    for bits in args.problems:
        iterations = args.iterations or PROBLEMS[bits]['iterations']
        X_test, y_test = held_out(bits)
        for name, run in PEERS.items():
            if any(s in name.lower() for s in args.skip):
                results[(bits, name)] = 'skipped'
                continue
            rows = []
            for seed in args.seeds:
                X, y = stream(bits, iterations, seed)
                try:
                    seconds, accuracy = run(bits, X, y, X_test, y_test, seed)
                except Exception as error:  # noqa: BLE001 - report any peer failure as such
                    rows = f'could not run here: {type(error).__name__}: {error}'
                    break
                rows.append((iterations / seconds, accuracy))
                print(
                    f'  {bits}-mux {name:<16} seed {seed}: {iterations / seconds:8.0f} it/s, '
                    f'held-out accuracy {accuracy:.4f}',
                    flush=True,
                )
            results[(bits, name)] = rows
    print()
    header = (
        f'{"problem":<8} {"learner":<18} {"iters":>7} {"it/s (mean)":>12} '
        f'{"accuracy (per seed)":>28} {"ours/theirs it/s":>17}'
    )
    print(header)
    print('-' * len(header))
    for bits in args.problems:
        iterations = args.iterations or PROBLEMS[bits]['iterations']
        ours = results.get((bits, 'ours (UCS)'))
        ours_rate = np.mean([r for r, _ in ours]) if isinstance(ours, list) and ours else None
        for name in PEERS:
            rows = results[(bits, name)]
            if not isinstance(rows, list):
                print(f'{bits}-mux   {name:<18} {iterations:>7} {rows}')
                continue
            rate = float(np.mean([r for r, _ in rows]))
            accuracy = ' '.join(f'{a:.3f}' for _, a in rows)
            ratio = (
                '' if name.startswith('ours') or ours_rate is None else f'{ours_rate / rate:.2f}x'
            )
            print(
                f'{bits}-mux   {name:<18} {iterations:>7} {rate:>12.0f} {accuracy:>28} {ratio:>17}'
            )
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
