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
Nothing lost on a SIGKILL during map saves.

SIGKILL during map saves (a SeqSLAM node killed mid-run: test/nodes/test_seqslam_node.py).

* A child process saves a large template map in a loop (``io.maps.save_map``: temporary file,
  flush, fsync, rename); it is killed with SIGKILL at random moments (fixed seed, bounded count).
  After every kill the file on disk loads (no pickle: ``np.load(allow_pickle=False)``) and is
  exactly one complete version: the last one the child reported saved, or the one it was
  writing when killed.
"""

from __future__ import annotations

import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

if __name__ == '__main__':  # child mode: python test/integration/test_kill_during_save.py MAP
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the support package

# First: it puts this checkout on sys.path.
from support.paths import REPO_ROOT as REPO  # noqa: E402

# isort: split
from salience_ros.io.maps import load_map, save_map, TemplateMap  # noqa: E402, I100

KILLS = 20


def version_map(version: int) -> TemplateMap:
    """Version ``version``: its size differs from its neighbours', every byte says which it is."""
    count = 1500 + (version % 3) * 700  # 3 to 6 MB of templates
    templates = np.full((count, 32, 64), version % 251, np.uint8)
    return TemplateMap(templates, 3, 6, np.full(count, version, np.int64))


def _child(path: str) -> int:
    version = 0
    while True:
        version += 1
        save_map(path, version_map(version))
        print(f'saved {version}', flush=True)


def _check_one_version(path: Path) -> int:
    loaded = load_map(path)
    version = int(loaded.stamps_ns[0])
    expected = version_map(version)
    assert loaded.templates.shape == expected.templates.shape
    assert np.array_equal(loaded.templates, expected.templates) and np.array_equal(
        loaded.stamps_ns, expected.stamps_ns
    )
    return version


@pytest.mark.slow
def test_sigkill_during_saves_leaves_the_previous_or_the_new_map(tmp_path):
    rng = random.Random(1234)
    path = tmp_path / 'map.npz'
    for kill in range(KILLS):
        child = subprocess.Popen(
            [sys.executable, __file__, str(path)], stdout=subprocess.PIPE, text=True, cwd=REPO
        )
        try:
            first = child.stdout.readline()  # one complete save before the kill
            assert first.startswith('saved '), first
            time.sleep(rng.uniform(0.0, 0.25))
            os.kill(child.pid, signal.SIGKILL)
            rest = child.communicate(timeout=10)[0]
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
        assert child.returncode == -signal.SIGKILL
        reported = [
            int(line.split()[1])
            for line in (first + rest).splitlines()
            if line.startswith('saved ')
        ]
        version = _check_one_version(path)
        # the child restarts at version 1 each time: the file holds its last reported save or the
        # next one
        assert version in (reported[-1], reported[-1] + 1), (version, reported[-1])
    # a kill in the middle of a write leaves its temporary file (harmless; never loaded): they show
    # that kills did land during saves, not only between them
    leftovers = list(tmp_path.glob('.map.npz.*.tmp'))
    assert len(leftovers) >= KILLS // 4, (
        f'only {len(leftovers)} of {KILLS} kills hit a save in progress'
    )
    assert _check_one_version(path) >= 1


if __name__ == '__main__':
    sys.exit(_child(sys.argv[1]))
