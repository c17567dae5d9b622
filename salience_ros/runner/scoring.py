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
What a run's recording says.

Which received candidates answer this run's query frames, which frames became templates, and the
figures against the bags' ground truth.

The matcher (localise mode) stores the first ``reference_frames`` frames *it receives* as templates
and matches every later one. A frame lost before it (the camera's best-effort input at a high
replay rate) shifts that boundary: query frames become templates. So nothing here assumes that
template *k* is frame *k*: seqslam_node saves its templates' stamps (``map_path`` =
``OUT/templates.npz``) and :func:`place_templates` finds each one among the replayed frames, in
replay order. Candidates count once per query frame (:func:`assign_candidates`, by stamp, as
many as the query frames with that stamp); one with any other stamp is not this run's and is
never scored. A match to a template that was a query frame is never correct (that would be the
query traverse matched against itself).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.evaluation import judge_by_position, PrecisionRecall, summarise, Summary


@dataclass(frozen=True)
class Frames:
    """
    Every replayed frame in replay order.

    Header stamps (ns) and positions ((n, 3) metres, NaN = unknown).
    """

    stamps_ns: np.ndarray
    positions: np.ndarray


@dataclass
class RunScore:
    """
    A run's recording read against its frames.

    ``answered``: query frames with a candidate (each once); ``accepted``: of them, on
    ``/place_match``; ``foreign``: candidates with no query frame of this run left to answer
    (another graph's, or repeated); ``templates``: templates the matcher stored (None: unknown, no
    template file); ``reference_lost``: reference frames that did not become templates (None when
    template learning keeps only some by design, or unknown); ``reference_played``: the reference
    frames those are counted among (all of them, or, when the run was interrupted during the
    reference pass, those up to the last one stored: the rest were never played); ``absorbed``:
    query frames that became templates; ``unreached``: the query frames after the last answered
    one of an interrupted run (never played, or on their way when it stopped; 0 otherwise), so
    ``lost`` counts only the frames before it without an answer; ``scored_queries``: the query
    frames the figures cover (all, or up to the last answered one of an interrupted run);
    ``summary``/``curve``: None without ground truth or answers. In map mode ``first_pass``:
    reference frames answered (matched against the map as it grew), ``first_pass_accepted``: of
    them, accepted; not scored.
    ``correct``: a bool per scored candidate (``matches``); ``highest_wrong``: the wrong match
    with the highest score, where recall at 100 % precision stops (None: no wrong match scored).
    """

    queries: int
    answered: int
    accepted: int
    foreign: int = 0
    templates: int | None = None
    reference_lost: int | None = None
    reference_played: int = 0
    absorbed: int = 0
    unreached: int = 0
    unknown_templates: int = 0
    scored_queries: int = 0
    first_pass: int = 0
    first_pass_accepted: int = 0
    summary: Summary | None = None
    curve: PrecisionRecall | None = None
    matches: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    scores: np.ndarray = field(default_factory=lambda: np.zeros(0))
    query_indices: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    why_unscored: str = ''
    correct: np.ndarray | None = None
    highest_wrong: WrongMatch | None = None

    @property
    def lost(self) -> int:
        """Return the query frames that got no answer, those never reached left out."""
        return self.queries - self.unreached - self.answered


@dataclass(frozen=True)
class WrongMatch:
    """
    A query frame's wrong match: its query index, the template's, and the template's frame.

    ``reference_frame``: the template's frame in the reference pass, or ``own_frame``: in the query
    pass (map mode: the pass matched to itself), the other -1 (both -1: a template of no replayed
    frame); ``score``: unitless margin, higher = more distinct.
    """

    query: int
    template: int
    reference_frame: int
    own_frame: int
    score: float

    def where(self) -> str:
        """Say where the match went: a reference frame, or the query pass's own frame."""
        if self.reference_frame >= 0:
            return f'reference frame {self.reference_frame}'
        if self.own_frame >= 0:
            return (f"the query pass's own frame {self.own_frame}, "
                    f'{self.query - self.own_frame} frames back')
        return 'a template of no replayed frame'

    def text(self) -> str:
        """Say where the match went, and that recall at 100 % precision stops below it."""
        return (
            f'highest-scoring wrong match (recall@100%P counts the correct ones above it): query '
            f'{self.query} -> template {self.template} ({self.where()}), score {self.score:.3f}'
        )


def place_templates(template_stamps, frame_stamps) -> np.ndarray:
    """
    Return the replay-order index of each template (-1: none of the frames has its stamp).

    The templates are the frames the matcher received first, in arrival order: a subsequence of
    the replay. Each is placed at the first frame with its stamp after the previous template's
    frame, so a bag replayed twice (the same stamps again) places the query pass's frames after
    the reference pass's.
    """
    where: dict[int, list[int]] = {}
    for index, stamp in enumerate(np.asarray(frame_stamps, dtype=np.int64).tolist()):
        where.setdefault(stamp, []).append(index)
    placed, after = [], -1
    for stamp in np.asarray(template_stamps, dtype=np.int64).tolist():
        candidates = where.get(stamp, [])
        position = np.searchsorted(candidates, after + 1)
        if position < len(candidates):
            after = candidates[position]
            placed.append(after)
        else:
            placed.append(-1)
    return np.asarray(placed, dtype=np.int64)


def assign_candidates(candidate_stamps, query_stamps, *, skip=()) -> np.ndarray:
    """
    Return for each candidate (arrival order) the query frame it answers.

    An index into ``query_stamps``, -1 when no query frame with its stamp is left (``skip``: query
    indices that cannot be answered).
    """
    slots: dict[int, deque] = {}
    skipped = {int(i) for i in skip}
    for index, stamp in enumerate(np.asarray(query_stamps, dtype=np.int64).tolist()):
        if index not in skipped:
            slots.setdefault(stamp, deque()).append(index)
    assigned = []
    for stamp in np.asarray(candidate_stamps, dtype=np.int64).tolist():
        queue = slots.get(stamp)
        assigned.append(queue.popleft() if queue else -1)
    return np.asarray(assigned, dtype=np.int64)


def load_template_stamps(path: Path) -> np.ndarray | None:
    """Return the template stamps seqslam_node saved at ``path`` (None when it saved none)."""
    from ..io.maps import load_map, MapError

    try:
        return load_map(path).stamps_ns
    except MapError:
        return None


def score_run(
    *,
    candidate_stamps,
    matches,
    scores,
    accepted_stamps,
    frames: Frames,
    reference_frames: int,
    template_stamps: np.ndarray | None,
    template_learning: bool,
    tolerance_m: float,
    interrupted: bool = False,
    map_mode: bool = False,
) -> RunScore:
    """
    Count and score a run's candidates against its frames (see the module doc).

    ``map_mode``: every frame became a template after it was matched; the query frames (the
    second pass) are scored against the reference frames' templates as in localise mode (a match
    to a query frame's template is never correct), the first pass's answers only counted.
    """
    stamps = np.asarray(frames.stamps_ns, dtype=np.int64)
    query_stamps = stamps[reference_frames:]
    queries = query_stamps.size
    matches = np.asarray(matches, dtype=np.int64)
    scores = np.asarray(scores, dtype=np.float64)
    placed = None if template_stamps is None else place_templates(template_stamps, stamps)
    absorbed = (
        np.zeros(0, np.int64)
        if placed is None or map_mode
        else placed[placed >= reference_frames] - reference_frames
    )
    first_pass = first_accepted = 0
    if map_mode:  # answers in frame order, the first pass's first
        frame_of = place_templates(candidate_stamps, stamps)
        accepted_at = place_templates(accepted_stamps, stamps)
        first_pass = int(np.count_nonzero((frame_of >= 0) & (frame_of < reference_frames)))
        first_accepted = int(
            np.count_nonzero((accepted_at >= 0) & (accepted_at < reference_frames))
        )
        assigned = np.where(frame_of >= reference_frames, frame_of - reference_frames, -1)
        foreign = int(np.count_nonzero(frame_of < 0))
        accepted = int(np.count_nonzero(accepted_at >= reference_frames))
    else:
        assigned = assign_candidates(candidate_stamps, query_stamps, skip=absorbed)
        accepted = int(
            np.count_nonzero(assign_candidates(accepted_stamps, query_stamps, skip=absorbed) >= 0)
        )
        foreign = int(np.count_nonzero(assigned < 0))
    mine = assigned >= 0
    result = RunScore(
        queries=queries,
        answered=int(np.count_nonzero(mine)),
        accepted=accepted,
        foreign=foreign,
        absorbed=int(absorbed.size),
        first_pass=first_pass,
        first_pass_accepted=first_accepted,
        matches=matches[mine],
        scores=scores[mine],
        query_indices=assigned[mine],
    )
    if interrupted:
        result.unreached = queries - (int(assigned[mine].max()) + 1 if mine.any() else 0)
    if placed is not None:
        result.templates = int(placed.size)
        result.unknown_templates = int(np.count_nonzero(placed < 0))
        stored = (placed >= 0) & (placed < reference_frames)
        in_reference = int(np.count_nonzero(stored))
        # interrupted during the reference pass: the frames after the last one stored were never
        # played
        cut_in_reference = interrupted and not absorbed.size and not np.count_nonzero(mine)
        result.reference_played = (
            (int(placed[stored].max()) + 1 if in_reference else 0)
            if cut_in_reference
            else reference_frames
        )
        result.reference_lost = (
            None if template_learning else result.reference_played - in_reference
        )
    if not result.answered:
        result.why_unscored = 'no query frame was answered: nothing to score'
        return result
    if placed is None:
        result.why_unscored = (
            'seqslam_node saved no templates (OUT/templates.npz), so which frames became '
            'templates '
            'is unknown: no scores'
        )
        return result
    scored = queries - result.unreached
    template_positions = np.full((placed.size, frames.positions.shape[1]), np.nan)
    reference = (placed >= 0) & (
        placed < reference_frames
    )  # a template that was a query frame is never right
    template_positions[reference] = frames.positions[placed[reference]]
    query_positions = frames.positions[reference_frames:reference_frames + scored]
    for what, positions in (('query', query_positions), ('reference', template_positions)):
        if not np.isfinite(positions[:, :2]).any():
            result.why_unscored = (
                f'no ground truth for the {what} frames in the bag(s) (/ground_truth/pose): '
                'no evaluation'
            )
            return result
    judged = judge_by_position(
        matches=result.matches,
        scores=result.scores,
        query_stamps_ns=result.query_indices,
        frame_stamps_ns=np.concatenate([-1 - np.arange(placed.size), np.arange(scored)]),
        frame_positions=np.concatenate([template_positions, query_positions]),
        reference_frames=int(placed.size),
        tolerance_m=tolerance_m,
    )
    result.scored_queries = scored
    if judged is not None:
        result.correct, positives = judged
        result.summary, result.curve = summarise(
            result.scores, result.correct, positives=positives)
        result.highest_wrong = next(iter(wrong_matches(result, placed, reference_frames, most=1)),
                                    None)
    return result


def wrong_matches(result: RunScore, placed, reference_frames: int, *, most: int) -> list:
    """
    Return a judged run's ``most`` highest-scoring wrong matches (:class:`WrongMatch`), best first.

    ``placed``: each template's frame in replay order (:func:`place_templates`); ties keep the
    candidates' order.
    """
    wrong = np.flatnonzero(~result.correct & np.isfinite(result.scores))
    found = []
    for k in wrong[np.argsort(-result.scores[wrong], kind='stable')][:most]:
        template = int(result.matches[k])
        frame = int(placed[template]) if 0 <= template < placed.size else -1
        reference = frame if 0 <= frame < reference_frames else -1
        own = frame - reference_frames if frame >= reference_frames else -1
        found.append(WrongMatch(int(result.query_indices[k]), template, reference, own,
                                float(result.scores[k])))
    return found


def report_lines(result: RunScore, *, reference_frames: int) -> list[str]:
    """
    Return one line per thing the user must know about the counts.

    Lost reference frames, foreign answers.
    """
    lines = []
    if result.reference_lost:
        played = result.reference_played or reference_frames
        lines.append(
            f'{result.reference_lost} reference frames were lost before the matcher (templates: '
            f'{played - result.reference_lost} of {played}'
            + ('' if played == reference_frames else f' played of {reference_frames}')
            + (f', plus {result.absorbed} query frames' if result.absorbed else '')
            + ')'
        )
    elif result.reference_lost is None and result.templates is not None:
        lines.append(
            f'templates: {result.templates} of {reference_frames} reference frames (template '
            'learning '
            'keeps only novel frames)'
        )
    if result.absorbed:
        lines.append(
            f'{result.absorbed} query frames became templates (frames lost earlier moved the end '
            'of the '
            'reference pass): they count as unanswered, and a match to them is never correct'
        )
    if result.unknown_templates:
        lines.append(
            f'{result.unknown_templates} templates have a stamp of none of the replayed frames '
            '(another '
            "graph's frames on this domain?): a match to them is never correct"
        )
    if result.first_pass:
        lines.append(
            f'map mode: {result.first_pass} reference frames matched against the map as it grew, '
            f'{result.first_pass_accepted} accepted (not scored: the query frames are)'
        )
    if result.foreign:
        lines.append(
            f'{result.foreign} candidates answer no query frame of this run (another graph on '
            'this '
            'domain, or repeated): not counted'
        )
    return lines
