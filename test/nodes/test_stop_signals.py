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
SIGINT and SIGTERM end every node quietly at any moment.

Never a traceback (salience_ros.nodes.stopping).

Each node (camera, seqslam with a map to save, learner, replay on a small bag while it plays) is
started as ``python -m salience_ros.nodes.X`` and signalled at seeded moments: right after the
process starts, during its imports, after it is ready (for the replay: while it plays and around
its end), and twice (SIGINT, then SIGTERM during the clean-up, as the supervisor escalates). Exit
codes: 0 for a clean stop once the node runs, 130/143 (128 + the signal) during its imports, and
-SIGTERM for a SIGTERM before the interpreter runs the node module at all (Python's default action,
no output). A SIGINT in the interpreter's own first instants (its start-up and site packages,
before any line of this package runs) is Python's to handle; the SIGINT moments here start when the
node module is running, which the test sees from the process's first extension module being mapped.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
import random
import signal
import subprocess
import sys
import threading
import time

import cv2
import pytest
from salience_ros.io.image_bags import bag_from_images
from support.images import place_images
from support.paths import REPO_ROOT

pytestmark = [pytest.mark.ros, pytest.mark.slow]

ALLOWED = {0, 128 + signal.SIGINT, 128 + signal.SIGTERM}


def _module_running(pid: int) -> bool:
    """
    Return the node module runs once its first extension module (rclpy's or numpy's) is mapped.

    Its first line, the signal guard, comes before any such import.
    """
    try:
        with open(f'/proc/{pid}/maps') as maps:
            text = maps.read()
    except OSError:
        return True  # gone already
    return '_rclpy_pybind11' in text or '_multiarray_umath' in text


class _Child:
    """A node process whose output is read in a thread; ``ready`` is set at its ready line."""

    def __init__(self, argv, env, ready: str) -> None:
        self.proc = subprocess.Popen(
            argv,
            cwd=REPO_ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        self.lines: list[str] = []
        self.ready = threading.Event()
        self._reader = threading.Thread(target=self._read, args=(ready,), daemon=True)
        self._reader.start()

    def _read(self, ready: str) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)
            if ready in line:
                self.ready.set()

    def finish(self, timeout: float = 20.0) -> tuple[int, str]:
        try:
            code = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            self.lines.append('test: HUNG after the signal, killed\n')
            code = None
        self._reader.join(5)
        return code, ''.join(self.lines)


def _moments(seed: int, *, plays: bool) -> list[tuple[str, list[tuple[int, float]]]]:
    """(when, [(signal, seconds after that moment), ...]) for one node, seeded."""
    rng = random.Random(seed)
    after_ready = [
        ('ready', [(signal.SIGINT, rng.uniform(0.0, 0.3))]),
        ('ready', [(signal.SIGTERM, rng.uniform(0.0, 0.3))]),
        (
            'ready',
            [(signal.SIGINT, rng.uniform(0.0, 0.2)), (signal.SIGTERM, rng.uniform(0.01, 0.3))],
        ),
    ]
    if plays:  # while it plays and around the end of a short play
        after_ready += [
            ('ready', [(signal.SIGINT, rng.uniform(0.4, 1.2))]),
            ('ready', [(signal.SIGTERM, rng.uniform(0.4, 1.2))]),
        ]
    return [
        ('spawn', [(signal.SIGTERM, 0.0)]),
        ('module', [(signal.SIGINT, rng.uniform(0.0, 0.2))]),
        ('module', [(signal.SIGTERM, rng.uniform(0.0, 0.2))]),
        *after_ready,
    ]


def _signalled(argv, env, ready: str, when: str, signals) -> tuple[str, int | None, str]:
    child = _Child(argv, env, ready)
    try:
        if when == 'module':
            deadline = time.monotonic() + 20
            while not _module_running(child.proc.pid) and time.monotonic() < deadline:
                time.sleep(0.002)
        elif when == 'ready':
            assert child.ready.wait(30), ''.join(child.lines)
        for signum, delay in signals:
            time.sleep(delay)
            child.proc.send_signal(signum)
    finally:
        code, output = child.finish()
    text = (
        f'{" then ".join(f"{signal.Signals(s).name} +{d:.2f}s" for s, d in signals)} after {when}'
    )
    return text, code, output


@pytest.fixture(scope='module')
def small_bag(tmp_path_factory):
    """40 frames at 10 Hz (4 s of bag time)."""
    root = tmp_path_factory.mktemp('stop_signals')
    folder = root / 'images'
    folder.mkdir()
    for k, image in enumerate(place_images(40, seed=71, height=32, width=64)):
        cv2.imwrite(str(folder / f'f{k:03d}.png'), image)
    return bag_from_images(folder, root / 'bag')


def _nodes(bag, tmp_path):
    python = [sys.executable, '-m']
    return {
        'camera': (
            [
                *python,
                'salience_ros.nodes.camera_node',
                '--ros-args',
                '--params-file',
                'config/camera_node.yaml',
            ],
            'ready:',
            False,
        ),
        'seqslam': (
            [
                *python,
                'salience_ros.nodes.seqslam_node',
                '--ros-args',
                '--params-file',
                'config/seqslam_node.yaml',
                '-p',
                f'map_path:={tmp_path / "map.npz"}',
            ],
            'ready:',
            False,
        ),
        'learner': (
            [
                *python,
                'salience_ros.nodes.learner_node',
                '--ros-args',
                '--params-file',
                'config/learner_node.yaml',
                '-p',
                f'population_path:={tmp_path / "population.npz"}',
            ],
            'ready:',
            False,
        ),
        'replay': (
            [
                *python,
                'salience_ros.nodes.replay_node',
                '--ros-args',
                '-p',
                f'bag_path:={bag}',
                '-p',
                'rate:=4.0',
            ],
            'opened bag',
            True,
        ),
    }


def test_every_node_stops_quietly_whenever_a_signal_comes(small_bag, ros_env, tmp_path):
    cases = []
    for seed, (name, (argv, ready, plays)) in enumerate(_nodes(small_bag, tmp_path).items()):
        cases += [
            (name, argv, ready, when, signals)
            for when, signals in _moments(1200 + seed, plays=plays)
        ]
    with ThreadPoolExecutor(max_workers=3) as pool:
        results = list(
            pool.map(lambda c: (c[0], *_signalled(c[1], ros_env, c[2], c[3], c[4])), cases)
        )
    bad = []
    for name, text, code, output in results:
        allowed = ALLOWED | ({-signal.SIGTERM} if text.endswith('after spawn') else set())
        if code not in allowed or 'Traceback' in output or 'Fatal Python error' in output:
            bad.append(f'{name}, {text}: exit {code}\n{output[-2000:]}')
    assert not bad, '\n\n'.join(bad)
    assert len(results) == 4 * 6 + 2
    # a stop after ready is a clean one: exit 0, and the node said its last words
    stopped = [
        (name, code, output)
        for name, text, code, output in results
        if text.endswith('after ready')
    ]
    assert all(code == 0 for _, code, _ in stopped), [(n, c) for n, c, _ in stopped]
    last_words = {
        'camera': ('published',),
        'seqslam': ('statistics',),
        'learner': ('trained',),
        'replay': (
            'interrupted:',
            'done:',
            'stopped before playing anything',
            'stopped by a signal while starting',
        ),
    }
    silent = [
        (name, output)
        for name, _, output in stopped
        if not any(w in output for w in last_words[name])
    ]
    assert not silent, silent
