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
UCS over binary inputs (:class:`UCS`) and the multiplexer problems it is benchmarked on.

Matching and covering of ternary conditions; the rest of an iteration is
:class:`~.population.ClassifierPopulation`'s. With the ``c`` backend a whole :meth:`UCS.fit`
runs in the kernels, one call per block of the uniform stream.
"""

from __future__ import annotations

import numpy as np

from . import _binding
from .population import ClassifierPopulation, FIT, pack_bits, UCSParameters


class UCS(ClassifierPopulation):
    """
    UCS over ``n_inputs`` binary inputs and ``n_classes`` classes (labels 0..n_classes-1).

    ``train(x, label)`` is one explore iteration; ``fit`` runs many;
    ``predict`` is test mode (no learning): the class with the largest sum of
    F**vote_exponent over [M]; an input no classifier matches gets the most
    frequent training label. ``backend``: "auto" (the C kernels when built), "c" or "numpy"
    (the reference); both give the same population for the same seed.
    """

    def __init__(
        self,
        n_inputs: int,
        n_classes: int,
        *,
        parameters: UCSParameters = UCSParameters(),
        seed=0,
        backend: str = 'auto',
    ) -> None:
        super().__init__(n_inputs, n_classes, parameters=parameters, seed=seed, backend=backend)
        if self.n_classes < 2:
            raise ValueError(f'UCS needs at least 2 classes, got {n_classes}')
        self._label_counts = np.zeros(self.n_classes, dtype=np.int64)

    @property
    def n_inputs(self) -> int:
        return self.n_bits

    # -- input checks ----------------------------------------------------------
    def _pack_inputs(self, X, *, name: str = 'X') -> np.ndarray:
        X = np.asarray(X)
        if X.ndim != 2 or X.shape[1] != self.n_bits:
            raise ValueError(
                f'{name} must be (samples, {self.n_bits}) binary, got shape {X.shape}'
            )
        if X.dtype != bool:
            if not np.all((X == 0) | (X == 1)):
                raise ValueError(f'{name} must hold only 0/1 or bools')
            X = X.astype(bool)
        return pack_bits(X, self._words)

    def _check_labels(self, y, count: int) -> np.ndarray:
        y = np.asarray(y)
        if y.shape != (count,):
            raise ValueError(f'y must be ({count},) labels, got shape {y.shape}')
        if not np.issubdtype(y.dtype, np.integer):
            if not np.all(np.equal(np.mod(y, 1), 0)):
                raise ValueError('labels must be integers')
        y = y.astype(np.int64)
        if count and (y.min() < 0 or y.max() >= self.n_classes):
            raise ValueError(
                f'labels must be in 0..{self.n_classes - 1}, got {y.min()}..{y.max()}'
            )
        return y

    # -- matching / covering -----------------------------------------------------
    def _match_rows(self, x_packed: np.ndarray) -> np.ndarray:
        n = self._size
        if self._words == 1:
            mismatch = (self._value[:n, 0] ^ x_packed[0]) & self._care[:n, 0]
            return np.flatnonzero(mismatch == 0)
        mismatch = (self._value[:n] ^ x_packed) & self._care[:n]
        return np.flatnonzero(~mismatch.any(axis=1))

    def _current_correct_rows(self, x_packed: np.ndarray) -> np.ndarray:
        rows = self._match_rows(x_packed)
        return rows[self._class[rows] == self._label]

    def _cover(self, x_packed: np.ndarray, label: int) -> int:
        care = pack_bits(self._rng.random(self.n_bits) >= self.parameters.p_hash, self._words)
        return self._add(care, x_packed & care, label, self.parameters.initial_fitness)

    def _train_packed(self, x_packed: np.ndarray, label: int) -> None:
        self._label = label
        self._label_counts[label] += 1
        match = self._match_rows(x_packed)
        in_correct = self._class[match] == label
        if not in_correct.any():
            match = np.append(match, self._cover(x_packed, label))
            in_correct = np.append(in_correct, True)
        self._learn(match, in_correct, x_packed)

    # -- public API --------------------------------------------------------------
    def train(self, x, label: int) -> None:
        """
        Run one explore iteration on input ``x`` with its class ``label``.

        ``x``: n_inputs bools or 0/1.
        """
        x_packed = self._pack_inputs(np.asarray(x).reshape(1, -1), name='x')
        labels = self._check_labels(np.asarray([label]), 1)
        if self._kernel is not None:
            self._fit_kernel(x_packed, labels, np.zeros(1, dtype=np.int64))
        else:
            self._train_packed(x_packed[0], int(labels[0]))

    def fit(self, X, y, *, iterations: int, order: str = 'random') -> 'UCS':
        """
        Run ``iterations`` explore iterations over the instances ``X`` with labels ``y``.

        ``order``: "random" draws an instance uniformly each iteration (the
        multiplexer protocol); "cycle" goes through them in order, repeatedly.
        """
        packed = self._pack_inputs(X)
        labels = self._check_labels(y, packed.shape[0])
        if int(iterations) != iterations or iterations < 0:
            raise ValueError(f'iterations must be an integer >= 0, got {iterations}')
        if packed.shape[0] == 0:
            raise ValueError('X has no instances')
        if order == 'random':
            picks = (self._rng.random(int(iterations)) * packed.shape[0]).astype(np.int64)
        elif order == 'cycle':
            picks = np.arange(int(iterations)) % packed.shape[0]
        else:
            raise ValueError(f"order must be 'random' or 'cycle', got {order!r}")
        if self._kernel is not None:
            self._fit_kernel(packed, labels, picks)
            return self
        label_list = labels.tolist()
        for k in picks.tolist():
            self._train_packed(packed[k], label_list[k])
        return self

    def _fit_kernel(self, packed: np.ndarray, labels: np.ndarray, picks: np.ndarray) -> None:
        packed = np.ascontiguousarray(packed, dtype=np.uint64)
        labels = np.ascontiguousarray(labels, dtype=np.int64)
        picks = np.ascontiguousarray(picks, dtype=np.int64)
        fit = _binding.library().salience_ucs_fit
        block = max(65536, 16 * self._uniform_bound)
        done = 0
        while done < picks.size:
            rest = picks[done:]
            done += self._run_kernel(
                lambda record: fit(
                    record, packed.ctypes.data, labels.ctypes.data, rest.ctypes.data, rest.size,
                    self._label_counts.ctypes.data),
                block)

    def class_votes(self, X, *, chunk: int = 4096) -> np.ndarray:
        """Test-mode votes, (samples, n_classes) sums of F**vote_exponent over [M]."""
        packed = self._pack_inputs(X)
        n = self._size
        weight = self._stats[:n, FIT] ** self.parameters.vote_exponent
        onehot = np.zeros((n, self.n_classes))
        onehot[np.arange(n), self._class[:n]] = weight
        votes = np.zeros((packed.shape[0], self.n_classes))
        care, value = self._care[:n], self._value[:n]
        for start in range(0, packed.shape[0], chunk):
            block = packed[start:start + chunk]
            mismatch = (block[:, None, :] ^ value[None]) & care[None]
            matched = ~mismatch.any(axis=2)
            votes[start:start + chunk] = matched @ onehot
        return votes

    def predict(self, X) -> np.ndarray:
        """Test mode: the most voted class of each row of ``X`` (int64)."""
        votes = self.class_votes(X)
        labels = np.argmax(votes, axis=1)
        unmatched = ~np.any(votes > 0, axis=1)
        labels[unmatched] = int(np.argmax(self._label_counts))
        return labels.astype(np.int64)

    def state(self) -> dict:
        """
        Return the population, counters and generator state as numpy arrays.

        np.savez-safe, no pickle.
        """
        document = self._core_state()
        document['label_counts'] = self._label_counts.copy()
        document['shape'] = np.array([self.n_bits, self.n_classes], dtype=np.int64)
        return document

    @classmethod
    def from_state(
        cls, state, *, parameters: UCSParameters = UCSParameters(), backend: str = 'auto'
    ) -> 'UCS':
        n_bits, n_classes = (int(v) for v in np.asarray(state['shape']))
        model = cls(n_bits, n_classes, parameters=parameters, backend=backend)
        model._load_core_state(state)
        model._label_counts = np.asarray(state['label_counts'], dtype=np.int64).copy()
        return model


def multiplexer(address_bits: int, count: int, *, seed) -> tuple[np.ndarray, np.ndarray]:
    """
    ``count`` random instances of the (k + 2**k)-bit multiplexer: (X bool, y int64).

    The first k bits address one of the 2**k data bits; the class is that bit.
    """
    k = int(address_bits)
    if k < 1:
        raise ValueError(f'address_bits must be >= 1, got {address_bits}')
    rng = np.random.default_rng(seed)
    X = rng.random((int(count), k + 2**k)) < 0.5
    return X, multiplexer_labels(X, k)


def multiplexer_labels(X: np.ndarray, address_bits: int) -> np.ndarray:
    """Classes of multiplexer inputs ``X`` (first bit of the address most significant)."""
    k = int(address_bits)
    X = np.asarray(X, dtype=bool)
    address = X[:, :k].astype(np.int64) @ (1 << np.arange(k - 1, -1, -1))
    return X[np.arange(X.shape[0]), k + address].astype(np.int64)
