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
The learner node's experience without ROS.

Replay store, validation window, replay training, the guard in steps.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from salience_ros.core.evaluation import Summary
from salience_ros.core.guard import (
    BLEND_STEPS,
    choose_mask,
    validation_matches,
    validation_summary,
    ValidationSet,
    WeightDrift,
)
from salience_ros.core.loop_closure import closure_score
from salience_ros.core.placement import check_placement
from salience_ros.core.regions import RegionGrid
from salience_ros.io.parameters import default_parameters, seqslam_options
from salience_ros.nodes.learning import Experience, GuardJob, GuardResult, Lateness, ReplayStore
from salience_ros.nodes.supervision import LoopClosureLabels
from support.images import place_images, processed, revisit, route_pair

PLACES = 30


def test_the_replay_store_keeps_the_newest_frames_up_to_its_capacity():
    store = ReplayStore(3)
    for k in range(5):
        store.add(np.full((2, 4), k, dtype=np.uint8), np.array([float(k), 0.0]))
    assert len(store) == 3
    drawn = {int(store.sample(np.random.default_rng(seed))[1][0]) for seed in range(50)}
    assert drawn == {2, 3, 4}  # 0 and 1 were replaced, oldest first


def test_frames_go_to_the_templates_then_the_window_then_replay_and_are_trained_on():
    templates, queries = route_pair(PLACES, seed=81)
    experience = Experience(
        reference_frames=PLACES,
        validation_frames=8,
        replay_capacity=100,
        grid_shape=(3, 6),
        seed=0,
    )
    taken = [
        experience.take(frame, np.array([float(k), 0.0])) for k, frame in enumerate(templates)
    ]
    taken += [
        experience.take(frame, np.array([float(k), 0.0])) for k, frame in enumerate(queries[:20])
    ]
    assert taken == ['template'] * PLACES + ['validating'] * 20
    assert (experience.templates, experience.validating, len(experience.replay)) == (PLACES, 8, 12)
    assert experience.take(np.zeros((16, 64), np.uint8), np.zeros(2)) == 'wrong size'
    assert experience.train(rate=1e6, tolerance_m=0.5, slice_seconds=0.5, backlog_seconds=1.0) > 0
    assert experience.iterations == experience.trained > 0 and experience.ms_per_iteration > 0
    figures = experience.figures()
    assert figures['validation_frames'] == '8' and figures['replay_size'] == '12'


def test_a_gap_in_the_stamps_starts_the_validation_window_afresh():
    templates, queries = route_pair(PLACES, seed=81)
    experience = Experience(
        reference_frames=PLACES,
        validation_frames=50,
        replay_capacity=100,
        grid_shape=(3, 6),
        seed=0,
    )
    for k, frame in enumerate(templates):
        experience.take(frame, np.array([float(k), 0.0]), stamp_ns=k * 100_000_000)
    stamps = [10_000_000_000 + k * 100_000_000 for k in range(20)]
    stamps[12:] = [s + 200_000_000 for s in stamps[12:]]  # two frames lost after the 12th
    for k, stamp in enumerate(stamps):
        experience.take(queries[k], np.array([float(k), 0.0]), stamp_ns=stamp)
    assert (experience.gaps, experience.validating, len(experience.replay)) == (1, 8, 12)
    experience.take(
        queries[0], np.zeros(2), stamp_ns=stamps[0]
    )  # a step back: a new sequence (a looped bag)
    assert (experience.gaps, experience.validating, len(experience.replay)) == (2, 1, 20)


def test_lateness_is_the_delay_beyond_the_usual_one_while_frames_flow():
    lateness = Lateness()
    clock_offset = 5_000_000_000_000  # the camera's clock is far from the node's: it cancels
    for k in range(50):  # 10 ms apart, 20 ms latency
        lateness.frame(clock_offset + 20_000_000, now_s=100.0 + 0.01 * k)
    assert lateness.behind_s(100.5) == 0.0
    lateness.frame(clock_offset + 1_520_000_000, now_s=100.6)  # a queue: this one came 1.5 s late
    assert abs(lateness.behind_s(100.61) - 1.5) < 1e-9
    assert lateness.behind_s(100.8) == 0.0  # nothing came for 0.2 s: the queue is empty


def _aliased_route():
    """
    Return 30 places and a revisit where the top row tells the place.

    Place p shows its own top region row and the lower two rows of place p + 15 (as
    test_learner_node's): the uniform mask matches the wrong place, the top row the right one.
    """
    views = place_images(PLACES, seed=81)
    seen = processed(revisit(views, seed=82))
    seen[:, 11:] = np.roll(seen, -PLACES // 2, axis=0)[:, 11:]
    return processed(views), seen


def _experience() -> Experience:
    """Return the templates of PLACES places and a window as long (replay 100)."""
    return Experience(
        reference_frames=PLACES,
        validation_frames=PLACES,
        replay_capacity=100,
        grid_shape=(3, 6),
        seed=0,
    )


def test_the_guard_in_steps_decides_as_choose_mask_does():
    templates, queries = _aliased_route()
    grid = RegionGrid(32, 64, rows=3, cols=6)
    experience = _experience()
    for k, frame in enumerate(np.concatenate([templates, queries])):
        experience.take(frame, np.array([float(k % PLACES), 0.0]))
    options = seqslam_options(
        dict(default_parameters('seqslam_node'), ds=5, exclusion_radius=3), width=64
    )
    weights = np.r_[np.ones(6), np.full(12, 0.1)]  # the top row: the one route_pair keeps
    job = experience.guard_job(
        weights, base=np.ones(18), options=options, tolerance_m=0.5, margin=0.005
    )
    assert isinstance(job, GuardJob)
    steps = 1
    while not job.step():
        steps += 1
    assert (
        steps == 1 + 1 + len(BLEND_STEPS) + 1
    )  # the window, the mask in force and the blends, the decision
    positions = np.arange(PLACES, dtype=float)
    validation = ValidationSet(
        np.stack([experience.store.region_differences(q) for q in queries]),
        np.abs(positions[:, None] - positions[None, :]) <= 0.5,
    )
    direct = choose_mask(
        weights, lambda m: validation_summary(validation, m, grid=grid, options=options)
    )
    assert job.decision.alpha == direct.alpha and job.decision.baseline == direct.baseline
    assert np.allclose(job.decision.mask, direct.mask) and job.decision.changed  # the top row wins
    figures = GuardResult(job.decision, job.frames, job.work_seconds, 0.1).figures()
    assert figures['decision'] == 'push' and figures['guard_validation_frames'] == str(PLACES)
    assert float(figures['candidate_auc']) >= float(figures['in_force_auc'])


def test_a_push_won_by_where_the_weights_lie_stands_against_its_placement_controls():
    templates, queries = _aliased_route()
    experience = _experience()
    for k, frame in enumerate(np.concatenate([templates, queries])):
        experience.take(frame, np.array([float(k % PLACES), 0.0]))
    options = seqslam_options(
        dict(default_parameters('seqslam_node'), ds=5, exclusion_radius=3), width=64
    )
    weights = np.r_[np.ones(6), np.full(12, 0.1)]  # the top row tells the place
    job = experience.guard_job(
        weights, base=np.ones(18), options=options, tolerance_m=0.5, margin=0.005, controls=4
    )
    steps = 1
    while not job.step():
        steps += 1
    assert steps == 1 + 1 + len(BLEND_STEPS) + 1 + 4  # ... the decision, then each control
    decision = job.decision
    assert decision.changed and len(decision.controls) == 4
    # the same weights on other regions leave the lower rows' aliasing in: each control is lower
    assert all(c.auc + 0.005 <= decision.chosen.auc for c in decision.controls)
    line = GuardResult(decision, job.frames, job.work_seconds, 0.1).line(
        margin=0.005, iterations=10
    )
    assert f'-> pushing blend {decision.alpha:.3g} (its weights on other regions: R@100P' in line
    assert 'at best, of 4)' in line


def test_the_guard_line_says_when_placement_controls_kept_the_mask():
    learned = np.linspace(0.0, 1.0, 18).astype(np.float32)
    pushed = choose_mask(learned, lambda mask: Summary(0.5, 0.7 + 0.2 * (mask[0] < 1), 0.8, 100))
    assert pushed.changed
    kept = check_placement(
        pushed, [Summary(0.5, 0.75, 0.8, 100), Summary(0.6, 0.9, 0.8, 100)],
        base_mask=np.ones(18), margin=0.005,
    )
    line = GuardResult(kept, 200, 0.1, 0.2).line(margin=0.005, iterations=10)
    assert f'winner {pushed.winner:.3g} R@100P 0.500 AUC 0.900 -> kept the mask in force' in line
    assert 'weights on other regions do as well: R@100P 0.600 AUC 0.900 at best, of 2)' in line
    assert GuardResult(kept, 200, 0.1, 0.2).figures()['decision'] == 'kept'


def test_weight_drift_is_the_change_over_the_last_window_of_iterations():
    drift = WeightDrift(100)
    drift.record(0, np.zeros(4))
    drift.record(60, np.full(4, 0.5))
    assert drift.drift() is None  # no snapshot 100 iterations old yet
    drift.record(120, np.full(4, 0.2))
    assert drift.drift() == pytest.approx(0.2)  # against iteration 0
    drift.record(170, np.full(4, 0.25))
    assert drift.drift() == pytest.approx(0.25)  # iteration 60 is not 100 old: still against 0
    drift.record(200, np.full(4, 0.3))
    assert drift.drift() == pytest.approx(0.2)  # against iteration 60's 0.5
    drift.record(10, np.ones(4))  # a population replaced: start over
    assert drift.drift() is None
    with pytest.raises(ValueError, match='window'):
        WeightDrift(0)


def test_without_ground_truth_unplaced_frames_only_validate_and_the_guard_counts_closures():
    templates, queries = route_pair(PLACES, seed=81)
    grid = RegionGrid(32, 64, rows=3, cols=6)
    experience = _experience()
    for k, frame in enumerate(templates):
        experience.take(frame, np.array([float(k), 0.0, 0.0]))
    labels = np.where(np.arange(2 * PLACES) % 3 == 0, np.nan, np.arange(2 * PLACES) % PLACES)
    for k, frame in enumerate(np.concatenate([queries, queries])):
        experience.take(frame, None if np.isnan(labels[k]) else np.array([labels[k], 0.0, 0.0]))
    # the first pass left the window: only its placed frames joined the replay store
    assert experience.validating == PLACES and len(experience.replay) == 20
    options = seqslam_options(
        dict(default_parameters('seqslam_node'), ds=5, exclusion_radius=3), width=64
    )
    criterion = {'threshold': 0.1, 'neighbours': 3, 'speeds': (0.8, 1.25)}
    job = experience.guard_job(
        np.linspace(0.2, 1.0, 18),
        base=np.ones(18),
        options=options,
        tolerance_m=1.0,
        margin=0.005,
        closures=criterion,
    )
    while not job.step():
        pass
    window = ValidationSet(
        np.stack([experience.store.region_differences(q) for q in queries]),
        np.zeros((PLACES, PLACES), bool),
    )
    direct = closure_score(
        validation_matches([window], np.ones(18), grid=grid, options=options),
        [labels[PLACES:]],
        template_places=np.arange(PLACES),
        tolerance=1.0,
        **criterion,
    )
    assert job.decision.baseline == direct and direct.confident > PLACES // 2
    figures = GuardResult(job.decision, job.frames, job.work_seconds, 0.1).figures()
    assert figures['in_force_confident_closures'] == str(direct.confident)
    assert 'in_force_auc' not in figures
    line = GuardResult(job.decision, job.frames, job.work_seconds, 0.1).line(
        margin=0.005, iterations=0
    )
    assert f'in force {direct.confident}/{PLACES} confident loop closures' in line


def test_loop_closure_labels_place_templates_then_decide_queries_in_order():
    labels = LoopClosureLabels(reference_frames=3, neighbours=2)
    for stamp in range(3):
        labels.frame(stamp)
    labels.candidate(3, template=0, score=0.9, query=0)  # before the threshold is known
    assert not any(labels.ready(s) for s in range(4))  # until the target's mode is read
    labels.configure(threshold=0.5, speeds=(0.8, 1.25))
    for stamp in range(3):  # localise mode: the first 3 frames are the templates
        assert labels.ready(stamp) and labels.decision(stamp).tolist() == [stamp, 0.0, 0.0]
    assert labels.ready(3) and labels.decision(3) is None
    for query, stamp in enumerate(range(10, 20)):
        labels.frame(stamp)
        if stamp != 15:  # frame 15's candidate is lost
            labels.candidate(stamp, template=query, score=0.9, query=query)
    assert not labels.ready(18) and not labels.ready(19)  # waiting for 2 later candidates
    assert labels.ready(15) and labels.decision(15) is None and labels.lost == 1
    # the break at query 5 restarts the window: 10, 11 and 16, 17 are the runs' first two
    assert [labels.ready(s) for s in (10, 11, 16, 17)] == [True] * 4
    assert all(labels.decision(s) is None for s in (10, 11, 16, 17))
    # on one line: the first run's middle query is confident, its last two end with the break
    assert labels.decision(12).tolist() == [2.0, 0.0, 0.0]
    assert labels.decision(13) is None and labels.decision(14) is None and labels.lost == 1
    assert (labels.confident, labels.not_confident) == (1, 7)  # 3, and 10, 11, 13, 14, 16, 17


def test_loop_closure_labels_in_map_mode_place_no_frame_on_arrival():
    labels = LoopClosureLabels(reference_frames=3, neighbours=1)
    level, said = labels.configure_from(
        {**default_parameters('seqslam_node'), 'mode': 'map', 'exclude_recent': 5},
        target='/seqslam_node',
    )
    assert level == 'info' and 'map mode' in said and labels.exclude_recent == 5
    for stamp in range(6):  # the map too short to match: no candidate
        labels.frame(stamp)
    for stamp in range(6, 10):  # a loop closure onto frames 0..3, one template a frame
        labels.frame(stamp)
        labels.candidate(stamp, template=stamp - 6, score=0.9, query=stamp)
    assert all(labels.ready(s) and labels.decision(s) is None for s in range(6))
    assert labels.lost == 0  # before the first candidate: not lost
    assert labels.decision(7).tolist() == [1.0, 0.0, 0.0]  # accepted neighbours each side
    # with a shortest loop for the guard: these 6-frame loops still train
    short = LoopClosureLabels(reference_frames=3, neighbours=1, min_loop=7)
    level, said = short.configure_from(
        {**default_parameters('seqslam_node'), 'mode': 'map', 'exclude_recent': 5},
        target='/seqslam_node',
    )
    assert 'the guard counting loop closures of 7 frames or more' in said
    assert short.criterion()['min_loop'] == 7
    for stamp in range(6, 10):
        short.frame(stamp)
        short.candidate(stamp, template=stamp - 6, score=0.9, query=stamp)
    assert short.decision(7).tolist() == [1.0, 0.0, 0.0]
    localise = LoopClosureLabels(reference_frames=3, neighbours=1, min_loop=7)
    localise.configure(threshold=0.5, speeds=(0.8, 1.25))  # localise: no loop, nothing to check
    assert localise.criterion()['min_loop'] == 0
    learning = {**default_parameters('seqslam_node'), 'mode': 'map', 'template_learning': True}
    level, said = LoopClosureLabels(reference_frames=0, neighbours=1).configure_from(
        learning, target='/seqslam_node'
    )
    assert level == 'warning' and 'template_learning' in said


def test_in_map_mode_every_frame_is_a_template_and_a_query_meets_what_its_matcher_met():
    templates, queries = route_pair(PLACES, seed=81)
    experience = Experience(
        reference_frames=0, validation_frames=5, replay_capacity=100, grid_shape=(3, 6), seed=0
    )
    experience.use_map(exclude_recent=10)
    taken = [experience.take(frame, None, stamp_ns=k) for k, frame in enumerate(templates)]
    # the route again, each frame placed at its loop closure onto the first pass
    for k, frame in enumerate(queries):
        place = experience.template_place(k)
        taken.append(experience.take(frame, place, stamp_ns=PLACES + k))
    assert taken == ['template'] * 11 + ['validating'] * (2 * PLACES - 11)  # 10 met none
    assert experience.templates == 2 * PLACES and experience.validating == 5
    places = experience.template_positions()[:, 0]
    # the first pass at its own indices, the second merged onto it
    assert places.tolist() == [float(k) for k in range(PLACES)] * 2
    assert len(experience.replay) == PLACES - 5  # the placed frames that left the window
    job = experience.guard_job(
        np.ones(18),
        base=np.ones(18),
        options=seqslam_options(default_parameters('seqslam_node'), width=64),
        tolerance_m=1.0,
        margin=0.005,
    )
    # the window's oldest frame (index 55) met templates 0..44; all its frames meet those
    assert [d.shape for d in job._inputs[0]] == [(2 * PLACES - 5 - 10, 18)] * 5
    assert experience.train(rate=1e6, tolerance_m=1.0, slice_seconds=0.2, backlog_seconds=1.0) > 0
    with pytest.raises(ValueError, match='before the first frame'):
        experience.use_map(exclude_recent=10)


def test_the_guard_line_says_when_the_step_limit_kept_a_winning_blend_back():
    learned = np.linspace(0.0, 1.0, 18).astype(np.float32)

    def far_only(mask):  # only the far blend gains; the steps within the limit lose
        moved = 1.0 - float(mask[0])
        return Summary(0.5, 0.9 if moved > 0.5 else 0.69 if moved > 0 else 0.7, 0.8, 100)

    held_back = choose_mask(learned, far_only, max_step=0.05)
    line = GuardResult(held_back, 200, 0.1, 0.2).line(margin=0.005, iterations=10)
    assert not held_back.changed and held_back.winner > 0.5
    assert (
        f'kept the mask in force (blend {held_back.winner:.3g} wins but moves it further than '
        'max_mask_step' in line
    )
    nothing = choose_mask(learned, lambda mask: Summary(0.5, 0.7, 0.8, 100), max_step=0.05)
    line = GuardResult(nothing, 200, 0.1, 0.2).line(margin=0.005, iterations=10)
    assert 'kept the mask in force (no blend beats it by 0.005)' in line


def test_the_guard_line_names_the_winner_of_a_push_and_the_step_it_pushed():
    learned = np.linspace(0.0, 1.0, 18).astype(np.float32)

    def towards(mask):  # the far blend wins; the steps within the limit tie with the mask in force
        moved = 1.0 - float(mask[0])
        return Summary(0.5, 0.9 if moved > 0.5 else 0.7, 0.8, 100)

    pushed = choose_mask(learned, towards, max_step=0.05)
    assert pushed.changed and pushed.alpha < pushed.winner
    line = GuardResult(pushed, 200, 0.1, 0.2).line(margin=0.005, iterations=10)
    winner = f'winner {pushed.winner:.3g} R@100P 0.500 AUC 0.900'
    assert f'{winner} -> pushing blend {pushed.alpha:.3g} (' in line
    assert '(R@100P 0.500 AUC 0.700: a step towards the winner within max_mask_step)' in line
    whole = choose_mask(learned, towards)
    line = GuardResult(whole, 200, 0.1, 0.2).line(margin=0.005, iterations=10)
    winner = f'winner {whole.winner:.3g} R@100P 0.500 AUC 0.900'
    assert f'{winner} -> pushing blend {whole.alpha:.3g} (' in line
    assert 'a step towards' not in line


def test_in_map_mode_the_guard_counts_only_closures_of_loops_as_long_as_min_loop():
    templates, queries = route_pair(PLACES, seed=81)
    experience = Experience(
        reference_frames=0, validation_frames=20, replay_capacity=100, grid_shape=(3, 6), seed=0
    )
    experience.use_map(exclude_recent=10)
    for k, frame in enumerate(templates):
        experience.take(frame, None, stamp_ns=k)
    for k, frame in enumerate(queries):  # the route again: each loop is PLACES frames long
        experience.take(frame, experience.template_place(k), stamp_ns=PLACES + k)
    options = seqslam_options(
        dict(default_parameters('seqslam_node'), ds=5, exclusion_radius=3), width=64
    )

    def in_force(min_loop):
        job = experience.guard_job(
            np.ones(18),
            base=np.ones(18),
            options=options,
            tolerance_m=1.0,
            margin=0.005,
            closures={'threshold': 0.1, 'neighbours': 2, 'speeds': (0.8, 1.25),
                      'min_loop': min_loop},
        )
        while not job.step():
            pass
        return job.decision.baseline

    assert in_force(0).confident > 10
    assert in_force(PLACES) == in_force(0)
    assert in_force(PLACES + 1).confident == 0 and in_force(PLACES + 1).isolated == 0


def _drive(frames: int, *, seed: int, period: int) -> np.ndarray:
    """
    Return a drive along one road, processed: the top row tells the place, the lower rows repeat.

    The top region row (image rows 0..10) is a smooth panorama passing 1 px a frame; the lower
    rows show the view of ``period`` frames before again (with noise): aliased along the road.
    """
    rng = np.random.default_rng(seed)
    panorama = cv2.GaussianBlur(rng.uniform(0, 255, (32, 64 + frames)), (0, 0), 3)
    images = np.stack([panorama[:, k:k + 64] for k in range(frames)])
    for k in range(period, frames):
        images[k, 11:] = images[k - period, 11:] + rng.normal(0, 2, (21, 64))
    return processed(np.clip(images, 0, 255).astype(np.uint8))


def test_in_map_mode_adjacency_learns_from_the_frames_order_and_the_guard_blends_towards_it():
    experience = Experience(
        reference_frames=0, validation_frames=5, replay_capacity=100, grid_shape=(3, 6), seed=0,
        adjacency=True,
    )
    assert experience.adjacency_unused() is not None  # map mode not set yet
    experience.use_map(exclude_recent=10)
    drive = _drive(60, seed=5, period=15)
    for k, frame in enumerate(drive):
        experience.take(frame, None, stamp_ns=k)
    weights, (frames, unit) = experience.candidate(), experience.learned
    assert experience.adjacency_unused() is None and unit == 'frames in order'
    assert frames == 60 - 11  # every query from frame 11 on: it meets frame 0, beyond its 10
    assert weights[:6].min() > 2 * weights[6:].max()
    assert experience.iterations == 0  # UCS never trained: no frame had a position
    plain = _experience()
    plain.take(drive[0], np.zeros(2), stamp_ns=0)
    assert plain.learned[1] == 'training iterations' and plain.adjacency_unused() is None
    assert plain.candidate().tolist() == plain.learner.region_weights().tolist()
