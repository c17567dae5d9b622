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
Interrupting `salience-ros run`.

SIGINT (to its process group, as Ctrl-C does, or to its pid) and SIGTERM at seeded random points,
real bags and DDS.

Every try: the documented exit status (130 for SIGINT, 143 for SIGTERM), no traceback or abort from
the runner or any node (the runner shows every node line with SALIENCE_ROS_DEBUG_ECHO=1), no
process left in the nodes' process groups, and a finalised recording that ``salience-ros bag info``
reads, holding every candidate and match the summary counted. A SIGKILLed runner leaves a recording
cut short that ``bag info`` still reads (it is written as messages arrive).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import random
import re
import signal
import subprocess
import sys
import time

import pytest
from salience_ros.runner.supervisor import ManagedProcess
from support.paths import REPO_ROOT
from support.procs import children, group_alive
from support.run_bags import demo_slice

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SEED = 12
TRIES = 6  # start-up, query replay and the end, each with SIGINT and SIGTERM (the suite's time)
FRAMES = 30
#: Lines no process may print.
CRASHES = (
    'Traceback',
    'terminate called',
    'Fatal Python error',
    'Segmentation fault',
    'core dumped',
    'Aborted',
)


@pytest.fixture(scope='module')
def bags(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp('interrupt_bags')
    return {
        'ref': demo_slice(root / 'ref', 0, FRAMES),
        'qry': demo_slice(root / 'qry', 300, FRAMES),
    }


def _start(bags, out: Path, env, *, rate: str, quiet: bool = True) -> ManagedProcess:
    return ManagedProcess(
        [
            sys.executable,
            '-m',
            'salience_ros.cli',
            'run',
            '--reference-bag',
            str(bags['ref']),
            '--bag',
            str(bags['qry']),
            '--rate',
            rate,
            '--out',
            str(out),
            *(['--quiet'] * quiet),
            '--json',
            str(out.parent / 'run.json'),
        ],
        env=env | {'SALIENCE_ROS_DEBUG_ECHO': '1'},
        cwd=REPO_ROOT,
        name='runner',
    )


def _refuse(constant):
    raise ValueError(f'not strict JSON: {constant}')


def _bag_counts(bag: Path) -> tuple[int, dict[str, int], str]:
    info = subprocess.run(
        [sys.executable, '-m', 'salience_ros.cli', 'bag', 'info', str(bag)],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    counts = {
        m.group(1): int(m.group(2))
        for m in re.finditer(r'^\s+(/\S+)\s+\S+\s+(\d+) messages', info.stdout, re.M)
    }
    return info.returncode, counts, info.stdout + info.stderr


#: Where the tries land, two each (SIGINT, then SIGTERM): after the n-th line matching, uniform
#: seconds more.
PHASES = [
    ('start-up', r'graph on ROS domain', 1, (0.0, 2.5)),
    ('query replay', r'\[replay\].*opened bag .*/qry ', 1, (0.2, 1.4)),
    ('end', r'\[replay\].*done: ', 2, (0.0, 0.8)),
    ('reference replay', r'\[replay\].*opened bag .*/ref ', 1, (0.0, 1.4)),
]


def _wait_for_lines(process: ManagedProcess, pattern: str, count: int, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while sum(bool(re.search(pattern, line)) for line in list(process.lines)) < count:
        assert process.running() and time.monotonic() < deadline, process.output
        time.sleep(0.02)


@pytest.mark.parametrize('attempt', range(TRIES))
def test_an_interrupted_run_stops_cleanly_and_keeps_what_it_recorded(
    bags, tmp_path, ros_env, attempt
):
    rng = random.Random(SEED * 1000 + attempt)
    signum = signal.SIGINT if attempt % 2 == 0 else signal.SIGTERM
    to_group = rng.random() < 0.6
    phase, marker, count, (low, high) = PHASES[(attempt // 2) % len(PHASES)]
    delay = rng.uniform(low, high)
    out = tmp_path / 'out'
    runner = _start(bags, out, ros_env, rate='2')
    nodes: set[int] = set()
    try:
        runner.wait_for_line(
            r'graph on ROS domain', timeout=60
        )  # the runner's signal handlers are in place
        _wait_for_lines(runner, marker, count, timeout=90)
        deadline = time.monotonic() + delay
        while time.monotonic() < deadline and runner.running():
            nodes |= children(runner.pid)
            time.sleep(0.05)
        sent = runner.running()
        if to_group:
            os.killpg(runner.pid, signum)  # the runner's group: the nodes have groups of their own
        else:
            os.kill(runner.pid, signum)
        code = runner.wait(timeout=90)
    finally:
        if runner.running():
            runner.stop(timeout=5)
    output = runner.output
    where = (
        f'{signum.name} to the {"group" if to_group else "pid"} {delay:.2f} s into the '
        f'{phase}:\n{output}'
    )
    assert not [line for line in output.splitlines() if any(crash in line for crash in CRASHES)], (
        where
    )
    assert code == (128 + signum if sent else 0), where
    deadline = time.monotonic() + 10
    while any(group_alive(pid) for pid in nodes) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in nodes if group_alive(pid)], where  # no orphan in any node's group
    answered, queries = (
        int(v) for v in re.search(r'(\d+)/(\d+) query frames answered', output).groups()
    )
    accepted = int(re.search(r'(\d+) accepted matches', output).group(1))
    assert answered <= queries == FRAMES, where
    # --json: written on every exit, strict, with the counts printed and the exit status
    document = json.loads((out.parent / 'run.json').read_text(), parse_constant=_refuse)
    assert (document['answered'], document['queries'], document['accepted']) == (
        answered,
        queries,
        accepted,
    ), where
    # lost: only the frames before the last answer; the rest were not reached
    lost = int(re.search(r'answered over DDS \((\d+) lost', output).group(1))
    unreached = document['frames_not_reached']
    assert document['frames_lost'] == lost and answered + lost + unreached == queries, where
    assert unreached == 0 or f'{unreached} not reached before the stop' in output, where
    assert document['exit_status'] == code and document['interrupted'] == (
        signum.name if sent else None
    ), where
    figures = re.search(r'^qry\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)', output, re.M)
    if figures:
        assert [round(document[k], 3) for k in ('recall_at_100p', 'auc', 'recall_at_1')] == [
            float(v) for v in figures.groups()
        ], where
    else:
        assert document['recall_at_100p'] is None, where
    if 'nothing recorded' in output:
        assert answered == 0 and not (out / 'place_match').exists(), where
        return
    recorded = Path(re.search(r'recorded to (\S+)', output).group(1))
    assert (recorded / 'metadata.yaml').is_file(), where  # finalised, not cut short
    status, counts, info = _bag_counts(recorded)
    assert status == 0 and 'cut short' not in info, info
    assert counts.get('/place_match/candidates', 0) == answered, (counts, where)
    assert counts.get('/place_match', 0) == accepted, (counts, where)
    assert counts.get('/salience/mask', 0) >= 1, (counts, where)


def test_a_sigkilled_runner_leaves_a_recording_bag_info_reads(bags, tmp_path, ros_env):
    out = tmp_path / 'out'
    runner = _start(bags, out, ros_env, rate='1', quiet=False)
    nodes: set[int] = set()
    try:
        runner.wait_for_line(r'qry: .*; ([5-9]|\d\d+)/30 query frames matched', timeout=90)
        nodes = children(runner.pid)
        time.sleep(1.0)  # the recorder flushes its chunk every 0.5 s
        os.kill(runner.pid, signal.SIGKILL)
        runner.wait(timeout=30)
    finally:
        for pid in nodes | children(
            runner.pid
        ):  # orphans now: a SIGKILL leaves no time to stop them
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if runner.running():
            runner.stop(timeout=5)
    assert not (out / 'place_match' / 'metadata.yaml').exists()  # never finalised
    status, counts, info = _bag_counts(out / 'place_match')
    assert status == 0, info
    assert (
        counts.get('/place_match/candidates', 0) >= 5 and counts.get('/salience/mask', 0) == 1
    ), info
