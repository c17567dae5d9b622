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
Our UCS beside xcsf and scikit-ExSTraCS on the 11- and 20-bit multiplexers, each at its best.

Benchmark only: the peers are NOT project dependencies and must never go into
requirements.txt. Set-up (a separate venv next to the project's):

    python3 -m venv .venv-bench
    .venv-bench/bin/pip install -r bench/requirements-peers.txt
    .venv-bench/bin/python bench/ucs_speed.py            # from the repo root

Protocol: per problem and seed every learner gets the same stream of training instances
(uniformly random inputs, seeded) up to the same budget. Every ``check`` iterations training
pauses and the learner is tested (no learning) on the same held-out instances: all 2048
inputs of the 11-multiplexer, 2000 random ones of the 20-multiplexer. Reported per learner:
iterations/s over the whole budget (training time only, higher is better), held-out accuracy
at the budget, and the iterations at which held-out accuracy first reached 100 % (lower is
better), so "faster" is read at equal accuracy. Ratios are ours / theirs per seed, in the same
run; a seed's ratio counts only if both are at 100 % at the budget.

How each learner is driven (its best configuration on these problems):

* ours, ``salience_ros.core.ucs.UCS`` with the literature defaults (N = 800 / 2000, acc0 .99,
  nu 10, beta .2, theta_GA 25, tau .4, chi .8, mu .04, P# .33), on the C kernels (``c``) and,
  as the in-run reference, the numpy path (``numpy``; both give the same populations).
* xcsf 1.5 (C; XCS, a reinforcement learner) as its authors run the multiplexer, single-step
  explore trials (``init_trial``, ``decision(x, True)``, ``update(reward)``, ...) with reward 1
  for the right class and 0 otherwise: ``pop_size`` N, ``p_explore`` 1, ``e0`` 0.01 (in reward
  units), ``beta`` .2, ``alpha`` .1, ``nu`` 5, ``delta`` .1, ``theta_del`` 20, ``init_fitness``
  .01, ``init_error`` 0, ``theta_sub`` 20, set subsumption on, ``pop_init`` off; EA tournament
  .4, ``theta_ea`` 25, ``lambda`` 2, crossover .8, subsumption on; ternary conditions with
  ``p_dontcare`` .5, constant predictions, integer actions, one thread. Tested by exploit
  decisions (``decision(x, False)``), which do not learn.
* scikit-ExSTraCS 1.1 (pure Python; a UCS descendant), ``ExSTraCS(learning_iterations=budget,
  N=N, nu=10)`` (its authors' advice for noise-free problems), the rest its defaults, fitted once
  on the whole stream. It cannot pause a fit to be tested, so it has no learning curve: its
  accuracy is the one at the budget.

A peer that cannot be imported or fails is reported as such, never faked.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from salience_ros.core.ucs import (  # noqa: E402
    kernels_available,
    multiplexer_labels,
    UCS,
    UCSParameters,
)

PROBLEMS = {
    11: {'address': 3, 'population': 800, 'budget': 20_000, 'check': 500},
    20: {'address': 4, 'population': 2000, 'budget': 60_000, 'check': 2000},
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


class Ours:
    """Our UCS on one backend; trains chunk by chunk on the stream (each chunk once)."""

    curve = True

    def __init__(self, bits, seed, backend):
        self.model = UCS(
            bits,
            2,
            parameters=UCSParameters(population_size=PROBLEMS[bits]['population']),
            seed=seed,
            backend=backend,
        )

    def train(self, X, y):
        self.model.fit(X, y, iterations=len(X), order='cycle')

    def accuracy(self, X, y):
        return float(np.mean(self.model.predict(X) == y))


class Xcsf:
    """xcsf's XCS, driven as in its authors' multiplexer runs (see the module docstring)."""

    curve = True

    def __init__(self, bits, seed):
        import xcsf

        self.model = xcsf.XCS(
            x_dim=bits,
            y_dim=1,
            n_actions=2,
            pop_size=PROBLEMS[bits]['population'],
            max_trials=1,
            perf_trials=10**9,
            random_state=seed,
            omp_num_threads=1,
            pop_init=False,
            p_explore=1.0,
            e0=0.01,
            beta=0.2,
            alpha=0.1,
            nu=5,
            delta=0.1,
            theta_del=20,
            init_fitness=0.01,
            init_error=0,
            set_subsumption=True,
            theta_sub=20,
            condition={'type': 'ternary', 'args': {'bits': 1, 'p_dontcare': 0.5}},
            prediction={'type': 'constant'},
            action={'type': 'integer'},
            ea={
                'select_type': 'tournament',
                'select_size': 0.4,
                'theta_ea': 25,
                'lambda': 2,
                'p_crossover': 0.8,
                'subsumption': True,
            },
        )

    def train(self, X, y):
        model, X, labels = self.model, X.astype(np.float64), y.tolist()
        for j in range(len(X)):
            model.init_trial()
            model.init_step()
            action = model.decision(X[j], True)
            model.update(1.0 if action == labels[j] else 0.0, True)
            model.end_step()
            model.end_trial()

    def accuracy(self, X, y):
        model, X, right = self.model, X.astype(np.float64), 0
        for j in range(len(X)):
            model.init_trial()
            model.init_step()
            right += int(model.decision(X[j], False) == y[j])
            model.end_step()
            model.end_trial()
        return right / len(X)


class Exstracs:
    """scikit-ExSTraCS, one fit over the whole stream (no learning curve)."""

    curve = False

    def __init__(self, bits, seed):
        from skExSTraCS import ExSTraCS

        self.bits, self.seed, self.factory = bits, seed, ExSTraCS
        self.model = None

    def train(self, X, y):
        self.model = self.factory(
            learning_iterations=len(X),
            N=PROBLEMS[self.bits]['population'],
            nu=10,
            random_state=self.seed,
        )
        self.model.fit(X.astype(np.float64), y)

    def accuracy(self, X, y):
        return float(np.mean(self.model.predict(X.astype(np.float64)) == y))


LEARNERS = {
    'ours (C)': lambda bits, seed: Ours(bits, seed, 'c'),
    'ours (numpy)': lambda bits, seed: Ours(bits, seed, 'numpy'),
    'xcsf (C)': Xcsf,
    'scikit-ExSTraCS': Exstracs,
}


def run(name, bits, seed, budget, check, X_test, y_test):
    """Return it/s, accuracy at the budget and the iterations to first 100 % (or None)."""
    learner = LEARNERS[name](bits, seed)
    X, y = stream(bits, budget, seed)
    if not learner.curve:
        start = time.perf_counter()
        learner.train(X, y)
        seconds = time.perf_counter() - start
        accuracy = learner.accuracy(X_test, y_test)
        return budget / seconds, accuracy, (budget if accuracy == 1.0 else None), False
    seconds, first, accuracy = 0.0, None, 0.0
    for start_at in range(0, budget, check):
        began = time.perf_counter()
        learner.train(X[start_at:start_at + check], y[start_at:start_at + check])
        seconds += time.perf_counter() - began
        accuracy = learner.accuracy(X_test, y_test)
        if first is None and accuracy == 1.0:
            first = start_at + check
    return budget / seconds, accuracy, first, True


def _range(values, digits=0):
    low, high = min(values), max(values)
    text = f'{low:,.{digits}f}' if low == high else f'{low:,.{digits}f} - {high:,.{digits}f}'
    return text.replace(',', ' ')


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument(
        '--problems', type=int, nargs='+', default=[11, 20], choices=sorted(PROBLEMS)
    )
    parser.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2])
    parser.add_argument('--budget', type=int, help="override every problem's iteration budget")
    parser.add_argument(
        '--skip', nargs='*', default=[], help='learners to skip: numpy xcsf exstracs'
    )
    args = parser.parse_args(argv)
    if args.budget is not None and args.budget < 1:
        parser.error(f'--budget must be >= 1, got {args.budget}')
    if kernels_available():
        print(f'note: {kernels_available()}; "ours (C)" is skipped')
        args.skip.append('ours (c)')
    names = [n for n in LEARNERS if not any(s in n.lower() for s in args.skip)]
    results: dict = {}
    for bits in args.problems:
        budget = args.budget or PROBLEMS[bits]['budget']
        check = min(PROBLEMS[bits]['check'], budget)
        X_test, y_test = held_out(bits)
        for name in names:
            rows = []
            for seed in args.seeds:
                try:
                    row = run(name, bits, seed, budget, check, X_test, y_test)
                except Exception as error:  # noqa: BLE001 - report any peer failure as such
                    rows = f'could not run here: {type(error).__name__}: {error}'
                    break
                rows.append(row)
                rate, accuracy, first, curve = row
                reached = f'100 % first at {first or "-"}' if curve else 'no learning curve'
                print(
                    f'  {bits}-mux {name:<16} seed {seed}: {rate:8.0f} it/s, held-out accuracy '
                    f'{accuracy:.4f} at {budget}, {reached}',
                    flush=True,
                )
            results[(bits, name)] = rows
    print()
    header = (
        f'{"problem":<8} {"learner":<16} {"budget":>7} {f"it/s ({len(args.seeds)} seeds)":>17} '
        f'{"accuracy at budget":>20} {"iterations to 100 %":>22} {"ours (C) / this":>16}'
    )
    print(header)
    print('-' * len(header))
    for bits in args.problems:
        budget = args.budget or PROBLEMS[bits]['budget']
        ours = results.get((bits, 'ours (C)'))
        for name in names:
            rows = results[(bits, name)]
            if not isinstance(rows, list):
                print(f'{bits}-mux   {name:<16} {budget:>7} {rows}')
                continue
            rates = [r for r, *_ in rows]
            accuracy = ' '.join(f'{a:.3f}' for _, a, _, _ in rows)
            firsts = ' '.join(
                (str(f) if f else '-') if curve else 'no curve' for _, _, f, curve in rows
            )
            ratio = ''
            if isinstance(ours, list) and name != 'ours (C)':
                both = [o[0] / r[0] for o, r in zip(ours, rows) if o[1] == 1.0 and r[1] == 1.0]
                ratio = _range(both, 2) + 'x' if both else 'no seed at 100 %'
                if both and len(both) < len(rows):
                    ratio += f' ({len(both)} seeds)'
            print(
                f'{bits}-mux   {name:<16} {budget:>7} {_range(rates):>17} {accuracy:>20} '
                f'{firsts:>22} {ratio:>16}'
            )
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
