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
The mask guard: a learned mask is deployed only when it wins on held-out validation frames.

Validation frames are consecutive frames with ground truth that the learner did not train
on. For each of them the caller keeps its per-region differences to the templates
(:meth:`TemplateStore.region_differences`, (templates, regions), patch-std units) and which
templates are correct. A mask's difference column is then a weighted sum of those, so
scoring a mask costs no image pass: :func:`validation_summary` runs SeqSLAM's contrast
enhancement, sequence search and margin (full search, the matcher's values up to float32
rounding) and scores the answers as :func:`~salience_ros.core.evaluation.evaluate` does.

:func:`choose_mask` tries blends from the mask in force towards the learned weights
(:func:`blend`) and keeps the mask in force unless a blend is a clear winner on the
validation AUC (:func:`objective`).
:func:`discriminability_mask` is the plain per-region baseline (a d').
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .evaluation import Summary
from .loop_closure import CLEAR_GAIN
from .regions import RegionGrid, uniform_mask, validate_mask
from .seqslam import distinctiveness, select_backend, SeqSLAMOptions

__all__ = [
    'BLEND_STEPS',
    'GuardDecision',
    'ValidationSet',
    'blend',
    'candidate_masks',
    'choose_mask',
    'decide',
    'discriminability_mask',
    'figures_text',
    'finds_more',
    'mask_step',
    'objective',
    'region_gap',
    'step_limited_alpha',
    'validation_matches',
    'validation_summary',
    'WarmUp',
    'WeightDrift',
]

#: Blend factors tried from the mask in force (0) to the learned weights (1).
BLEND_STEPS = (0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0)


def blend(weights, alpha: float, *, base=None) -> np.ndarray:
    """
    ``(1 - alpha) * base + alpha * weights``, both scaled to a maximum of 1 (``base``: uniform).

    ``alpha`` in [0, 1]: 0 gives ``base``, 1 the learned ``weights``. float32, max 1.
    """
    if not 0.0 <= float(alpha) <= 1.0:
        raise ValueError(f'alpha must be in [0, 1], got {alpha}')
    learned = validate_mask(weights, regions=np.size(weights)).astype(np.float64)
    base = (
        uniform_mask(learned.size) if base is None else validate_mask(base, regions=learned.size)
    )
    mixed = (1.0 - alpha) * (base / base.max()) + alpha * (learned / learned.max())
    return (mixed / mixed.max()).astype(np.float32)


def mask_step(mask, base) -> float:
    """
    How far ``mask`` is from ``base``.

    The mean absolute difference per region, both scaled to a maximum of 1 (0 = the same mask; at
    most 1). Lower = a smaller change.
    """
    a = validate_mask(mask, regions=np.size(mask)).astype(np.float64)
    b = validate_mask(base, regions=a.size).astype(np.float64)
    return float(np.abs(a / a.max() - b / b.max()).mean())


def step_limited_alpha(weights, *, base, max_step: float) -> float:
    """
    Return the largest blend factor that moves at most ``max_step`` per region.

    The :func:`blend` of ``base`` towards ``weights`` at that factor moves at most ``max_step`` per
    region (:func:`mask_step`); 1.0 when the learned weights themselves do.
    """
    if not 0.0 < float(max_step) <= 1.0:
        raise ValueError(f'max_step must be in (0, 1], got {max_step}')
    if mask_step(blend(weights, 1.0, base=base), base) <= max_step:
        return 1.0
    low, high = 0.0, 1.0
    for _ in range(30):
        middle = 0.5 * (low + high)
        low, high = (
            (middle, high)
            if mask_step(blend(weights, middle, base=base), base) <= max_step
            else (low, middle)
        )
    return low


@dataclass(frozen=True)
class ValidationSet:
    """
    Consecutive validation frames.

    ``region_differences`` (frames, templates, regions) float32, patch-std units, lower = more
    similar; ``correct`` (frames, templates) bool.
    """

    region_differences: np.ndarray
    correct: np.ndarray

    def __post_init__(self) -> None:
        D, correct = np.asarray(self.region_differences), np.asarray(self.correct)
        if D.ndim != 3 or D.shape[0] < 1 or D.shape[1] < 1:
            raise ValueError(
                f'region_differences must be (frames, templates, regions), got shape {D.shape}'
            )
        if correct.shape != D.shape[:2] or correct.dtype != bool:
            raise ValueError(
                f'correct must be {D.shape[:2]} bool, got {correct.shape} {correct.dtype}'
            )
        if not np.all(np.isfinite(D)):
            raise ValueError('region_differences must be finite')

    @property
    def frames(self) -> int:
        return int(self.region_differences.shape[0])

    @property
    def positives(self) -> int:
        """Frames with at least one correct template (recall's denominator)."""
        return int(np.count_nonzero(self.correct.any(axis=1)))


def validation_summary(
    validation, mask, *, grid: RegionGrid, options: SeqSLAMOptions, backend=None
) -> Summary:
    """
    Return recall at 100% precision, AUC and recall@1 of ``mask`` on ``validation``.

    0..1, higher is better.

    ``validation``: a :class:`ValidationSet`, or several (stretches of the route, each matched
    on its own, their answers pooled into one curve). The frames of a stretch are matched in
    order as the online matcher would (full search; its first ds - 1 are partial: never accepted).
    """
    stretches = [validation] if isinstance(validation, ValidationSet) else list(validation)
    if not stretches or not all(isinstance(v, ValidationSet) for v in stretches):
        raise ValueError('validation must be a ValidationSet or a non-empty list of them')
    if not isinstance(grid, RegionGrid) or any(
        v.region_differences.shape[2] != grid.size for v in stretches
    ):
        raise ValueError(
            f"validation regions do not match the grid's {getattr(grid, 'size', '?')}"
        )
    answers = validation_matches(stretches, mask, grid=grid, options=options, backend=backend)
    scores = np.concatenate([a[1] for a in answers])
    correct = np.concatenate(
        [v.correct[np.arange(v.frames), best] for v, (best, _) in zip(stretches, answers)]
    )
    return Summary.of(scores, correct, positives=max(sum(v.positives for v in stretches), 1))


def validation_matches(
    stretches: Sequence[ValidationSet],
    mask,
    *,
    grid: RegionGrid,
    options: SeqSLAMOptions,
    backend=None,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """
    Return per stretch (best template per frame, its score) under ``mask``, matched in order.

    Scores: the distinctiveness margin, higher = better, NaN for the first ds - 1 (partial).
    """
    weights = validate_mask(mask, regions=grid.size).astype(np.float64) * grid.pixel_counts
    weights = (weights / weights.sum()).astype(np.float32)
    backend = select_backend('auto') if backend is None else backend
    return [_answers(v, weights, options, backend) for v in stretches]


def _answers(
    validation: ValidationSet, weights: np.ndarray, options: SeqSLAMOptions, backend
) -> tuple[np.ndarray, np.ndarray]:
    D = np.asarray(validation.region_differences, dtype=np.float32)
    templates = D.shape[1]
    columns = D @ weights  # (frames, templates): the masked differences
    window: list[np.ndarray] = []
    scores = np.empty(D.shape[0])
    matched = np.zeros(D.shape[0], dtype=np.int64)
    for k in range(D.shape[0]):
        window.append(
            backend.enhance(
                np.ascontiguousarray(columns[k]),
                window=options.contrast_window,
                std_floor=options.contrast_std_floor,
            ).copy()
        )
        window = window[-options.ds:]
        sequence, _ = backend.path_scores(window, templates, vmin=options.vmin, vmax=options.vmax)
        best, margin = distinctiveness(sequence, exclusion_radius=options.exclusion_radius)
        scores[k] = margin if len(window) >= options.ds else np.nan
        matched[k] = best
    return matched, scores


def objective(summary) -> float:
    """
    Return the guard's validation score: the PR AUC (0..1, higher is better).

    Figures with an ``objective`` of their own (a
    :class:`~salience_ros.core.loop_closure.ClosureScore`) give that.

    Recall at 100% precision is reported, not chosen on: it hinges on the single
    highest-scoring false match, and between neighbouring blends it jumped by tenths on
    synthetic routes and by several hundredths on Nordland validation frames; the AUC
    summarises the whole curve.
    """
    own = getattr(summary, 'objective', None)
    return float(summary.auc if own is None else own)


def finds_more(summary, baseline) -> bool:
    """
    Return whether ``summary``'s mask may win over ``baseline``'s at all.

    Figures with a ``finds_more_than`` of their own (a
    :class:`~salience_ros.core.loop_closure.ClosureScore`: ``CLEAR_GAIN`` or more confident loop
    closures beyond the base's) answer it; an AUC always may.
    """
    own = getattr(summary, 'finds_more_than', None)
    return True if own is None else bool(own(baseline))


def figures_text(summary) -> str:
    """Return validation figures for a log line (their own ``text()`` when they have one)."""
    own = getattr(summary, 'text', None)
    return own() if own else f'R@100P {summary.recall_at_100p:.3f} AUC {summary.auc:.3f}'


@dataclass(frozen=True)
class GuardDecision:
    """
    What :func:`choose_mask` deployed and why.

    ``mask``: the deployed mask (float32, max 1); ``alpha``: its blend factor (0 = the mask
    in force kept); ``baseline``: the in-force mask's validation figures; ``tried``: (alpha,
    figures) of every blend; ``reason``: one line for the log; ``winner``: the blend that won on
    validation (0: none); ``alpha`` is smaller when ``max_step`` held the push back; ``kept``:
    why the mask in force stayed, '' on a push: ``'step'`` (a winner further than ``max_step``,
    no smaller step as good), ``'clear_gain'`` (no blend finds ``CLEAR_GAIN`` or more confident
    loop closures), ``'margin'`` (no blend beats it by the margin), ``'control'`` (the learned
    weights on other regions do as well, :func:`~salience_ros.core.placement.check_placement`);
    ``controls``: those controls' figures, when they were scored.
    """

    mask: np.ndarray
    alpha: float
    baseline: Summary
    tried: tuple[tuple[float, Summary], ...]
    reason: str
    winner: float = 0.0
    kept: str = ''
    controls: tuple[Summary, ...] = ()

    @property
    def changed(self) -> bool:
        return self.alpha > 0.0

    @property
    def chosen(self) -> Summary:
        return dict(self.tried).get(self.alpha, self.baseline)


def candidate_masks(
    weights, *, base=None, steps: Sequence[float] = BLEND_STEPS, max_step: float | None = None
) -> tuple[np.ndarray, list[tuple[float, np.ndarray]]]:
    """
    Return what :func:`choose_mask` scores.

    ``base`` (the mask in force, default uniform) scaled to a maximum of 1, and the (alpha, blend
    towards ``weights``) of every step, alpha ascending.

    With ``max_step`` the :func:`step_limited_alpha` blend is among them too (when it is not
    already a step), so a limited push has validation figures of its own.
    """
    if not steps or any(not 0.0 < float(a) <= 1.0 for a in steps):
        raise ValueError(f'steps must be blend factors in (0, 1], got {list(steps)}')
    learned = validate_mask(weights, regions=np.size(weights))
    base_mask = (
        uniform_mask(learned.size) if base is None else validate_mask(base, regions=learned.size)
    )
    base_mask = base_mask / base_mask.max()
    alphas = {float(a) for a in steps}
    if max_step is not None:
        limit = step_limited_alpha(learned, base=base_mask, max_step=max_step)
        if limit > 0.0:
            alphas.add(limit)
    return base_mask, [(alpha, blend(learned, alpha, base=base_mask)) for alpha in sorted(alphas)]


def _required_gain(margin: float, positives: int | None) -> float:
    if not 0.0 <= margin < 1.0:
        raise ValueError(f'margin must be in [0, 1), got {margin}')
    if positives is not None and int(positives) < 1:
        raise ValueError(f'positives must be >= 1, got {positives}')
    return max(margin, 1.0 / int(positives)) if positives is not None else margin


def choose_mask(
    weights,
    score: Callable[[np.ndarray], Summary],
    *,
    base=None,
    steps: Sequence[float] = BLEND_STEPS,
    margin: float = 0.005,
    positives: int | None = None,
    max_step: float | None = None,
) -> GuardDecision:
    """
    Return the blend of ``base`` towards ``weights`` that wins on validation.

    ``base``: the mask in force, default uniform.

    ``score(mask)`` gives a mask's validation :class:`Summary`; every mask of
    :func:`candidate_masks` is scored, then :func:`decide` chooses.
    """
    _required_gain(margin, positives)
    base_mask, candidates = candidate_masks(weights, base=base, steps=steps, max_step=max_step)
    return decide(
        weights,
        base_mask,
        score(base_mask),
        [(alpha, score(mask)) for alpha, mask in candidates],
        margin=margin,
        positives=positives,
        max_step=max_step,
    )


def decide(
    weights,
    base_mask,
    baseline: Summary,
    tried: Sequence[tuple[float, Summary]],
    *,
    margin: float = 0.005,
    positives: int | None = None,
    max_step: float | None = None,
) -> GuardDecision:
    """
    Return the guard's choice from the scores of :func:`candidate_masks`.

    ``baseline``: the base mask's; ``tried``: (alpha, figures) of the blends.

    A blend qualifies when its :func:`objective` beats the base's by ``margin`` or more, and by
    at least one frame's worth (1 / ``positives``, the validation frames with a true match) when
    ``positives`` is given, so a gain a lucky frame could make is not a win, and it
    :func:`finds_more` than the base (without ground truth: ``CLEAR_GAIN`` or more confident loop
    closures, so a mask that only accepts fewer false-looking matches never wins). Of the
    qualifying blends the smallest step whose objective is within ``margin`` of the best one's is
    deployed (validation figures are noisy: a step further from the mask in force must earn its
    place); none qualifying, the base stays.

    ``max_step`` (mean change per region, :func:`mask_step`; None = no limit): when the winner
    moves the mask further, the largest tried blend within the limit is deployed instead, if
    its objective is at least the base's (a step towards a validated winner, no worse itself);
    else the base stays. Successive pushes then change the mask by at most ``max_step``.
    """
    required = _required_gain(margin, positives)
    if max_step is not None and not 0.0 < float(max_step) <= 1.0:
        raise ValueError(f'max_step must be in (0, 1], got {max_step}')
    tried = [(float(alpha), summary) for alpha, summary in tried]
    floor = objective(baseline) + required
    qualified = [
        (alpha, objective(summary))
        for alpha, summary in tried
        if objective(summary) >= floor and finds_more(summary, baseline)
    ]
    best_alpha = 0.0
    if (
        qualified
    ):  # the smallest step whose gain is within margin of the best: a larger one's extra is noise
        top = max(value for _, value in qualified)
        best_alpha = min(alpha for alpha, value in qualified if value >= top - margin)
    learned = validate_mask(weights, regions=np.size(weights))
    winner, limited = best_alpha, False
    if best_alpha > 0 and max_step is not None:

        def within(alpha):
            return mask_step(blend(learned, alpha, base=base_mask), base_mask) <= max_step + 1e-6

        if not within(best_alpha):
            steps = [
                a
                for a, summary in tried
                if a < best_alpha and within(a) and objective(summary) >= objective(baseline)
            ]
            best_alpha, limited = (max(steps) if steps else 0.0), True
    mask = (
        blend(learned, best_alpha, base=base_mask)
        if best_alpha > 0
        else np.asarray(base_mask, np.float32)
    )
    base_text = figures_text(baseline)
    kept = ''
    if best_alpha > 0:
        reason = (
            f'blend {best_alpha:.3g} wins on validation: '
            f'{figures_text(dict(tried)[best_alpha])} against {base_text}'
        )
        if limited:
            reason += (
                f' (a step of at most {max_step:g} per region towards blend {winner:g}, '
                'the winner)'
            )
    elif limited:
        kept = 'step'
        reason = (
            f'blend {winner:g} wins on validation but moves the mask more than {max_step:g} per '
            'region and '
            f'no smaller step is as good as the mask in force ({base_text}): kept'
        )
    elif not any(finds_more(summary, baseline) for _, summary in tried):
        kept = 'clear_gain'
        reason = (
            f'no blend finds {CLEAR_GAIN} or more confident loop closures beyond the mask in '
            f'force ({base_text}): kept'
        )
    else:
        kept = 'margin'
        reason = (
            f'no blend beats the mask in force by {required:.3g} on validation ({base_text}): kept'
        )
    return GuardDecision(
        mask.astype(np.float32),
        best_alpha,
        baseline,
        tuple(tried),
        reason,
        winner=winner,
        kept=kept,
    )


# -- the plain baseline ------------------------------------------------------------------------


def region_gap(region_differences, correct) -> np.ndarray | None:
    """
    Return per region the gap between wrong and correct templates' mean differences.

    Per region: mean difference to the wrong templates minus mean difference to the correct ones.

    Patch-std units, higher = the region tells this frame's place apart better. None when
    the frame has no correct or no wrong template.
    """
    D = np.asarray(region_differences, dtype=np.float64)
    correct = np.asarray(correct, dtype=bool)
    if D.ndim != 2 or correct.shape != (D.shape[0],):
        raise ValueError(
            f'region_differences must be (templates, regions) and correct (templates,), got '
            f'{D.shape} and {correct.shape}'
        )
    if correct.all() or not correct.any():
        return None
    return D[~correct].mean(axis=0) - D[correct].mean(axis=0)


def discriminability_mask(gaps) -> np.ndarray:
    """
    Return the d' mask from per-frame :func:`region_gap` rows (frames, regions).

    Per region: the mean gap over frames divided by its standard deviation over frames,
    clipped at 0 and scaled to a maximum of 1 (uniform when no region separates). float32.
    """
    gaps = np.asarray(gaps, dtype=np.float64)
    if gaps.ndim != 2 or gaps.shape[0] < 2:
        raise ValueError(f'gaps must be (frames >= 2, regions), got shape {gaps.shape}')
    spread = gaps.std(axis=0)
    d_prime = np.where(spread > 0, gaps.mean(axis=0) / np.where(spread > 0, spread, 1.0), 0.0)
    d_prime = np.clip(d_prime, 0.0, None)
    if not np.any(d_prime > 0):
        return uniform_mask(gaps.shape[1])
    return (d_prime / d_prime.max()).astype(np.float32)


# -- when the guard may first run (the learner node's warm-up) --------------------------------


class WeightDrift:
    """
    How far the learned weights moved over the last ``window`` training iterations.

    The mean absolute change per region (0..1, lower = settled), from snapshots :meth:`record`
    keeps.
    """

    def __init__(self, window: int) -> None:
        if int(window) != window or window < 1:
            raise ValueError(f'window must be an integer >= 1, got {window}')
        self.window = int(window)
        self._snapshots: deque[tuple[int, np.ndarray]] = deque()

    def record(self, iterations: int, weights) -> None:
        if self._snapshots and iterations < self._snapshots[-1][0]:
            self._snapshots.clear()  # a population replaced: start over
        self._snapshots.append((int(iterations), np.asarray(weights, dtype=np.float64).copy()))
        while len(self._snapshots) > 1 and self._snapshots[1][0] <= iterations - self.window:
            # Keep one snapshot at least ``window`` old, and the newer ones.
            self._snapshots.popleft()

    def drift(self) -> float | None:
        """
        Return the mean |change| per region over the last ``window`` iterations.

        Between the newest snapshot and the newest one at least ``window`` iterations older; None
        until there is one.
        """
        if len(self._snapshots) < 2:
            return None
        (then, old), (now, new) = self._snapshots[0], self._snapshots[-1]
        return float(np.abs(new - old).mean()) if now - then >= self.window else None


class WarmUp:
    """
    The guard's warm-up.

    Over once the learned weights moved at most ``limit`` per region over the last ``window``
    iterations (:class:`WeightDrift`); ``limit`` >= 1: no warm-up.
    """

    def __init__(self, window: int, limit: float) -> None:
        self.drift = WeightDrift(window)
        self.limit = float(limit)
        self.over = self.limit >= 1.0
        self.announced = True  # nothing to announce until the warm-up ends

    def waiting(self) -> str | None:
        """Why the warm-up is not over (None: it is, from now on)."""
        if self.over:
            return None
        moved = self.drift.drift()
        if moved is not None and moved <= self.limit:
            self.over, self.announced, self.moved = True, False, moved
            return None
        said = 'not measured yet' if moved is None else f'moved {moved:.3f}'
        return (
            f'warm-up: the learned weights {said} per region over the last {self.drift.window} '
            'iterations; '
            f'the guard runs once they move at most {self.limit:g}'
        )

    def announcement(self) -> str | None:
        """Return the one line saying the warm-up just ended (None after it was taken)."""
        if self.announced:
            return None
        self.announced = True
        return (
            f'warm-up over: the learned weights moved {self.moved:.3f} per region over the '
            f'last {self.drift.window}'
        )
