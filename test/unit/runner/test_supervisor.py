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
``runner/supervisor.py``.

Children in process groups of their own, stopped with SIGINT -> SIGTERM -> SIGKILL (plain Python
children, no ROS).
"""

from __future__ import annotations

import os
from pathlib import Path
import sys
import time

import pytest
from salience_ros.runner.supervisor import (
    child_environment,
    ManagedProcess,
    ProcessManager,
    python_module,
)

GRANDCHILD = """
import subprocess, sys, time
grandchild = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])
print(grandchild.pid, flush=True)
time.sleep(120)
"""

HANDLES_SIGINT = """
import signal, sys, time
signal.signal(signal.SIGINT, lambda *_: (print("got SIGINT", flush=True), sys.exit(0)))
print("armed", flush=True)
time.sleep(120)
"""


def _gone(pid: int, timeout: float = 5.0) -> bool:
    """Return True once ``pid`` no longer runs (absent, or a zombie nobody reaped yet)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
        except (FileNotFoundError, ProcessLookupError):
            return True
        if state == 'Z':
            return True
        time.sleep(0.05)
    return False


def test_stop_reaches_the_grandchildren_through_the_process_group():
    with ProcessManager() as processes:
        child = processes.start([sys.executable, '-c', GRANDCHILD], name='parent', ready=r'^\d+$')
        grandchild = int(child.lines[0])
        assert os.getpgid(grandchild) == child.pid != os.getpgid(0)  # a session of its own
        child.stop(timeout=2.0)
    assert child.returncode is not None and _gone(grandchild)


def test_a_ready_child_gets_sigint_first_one_not_ready_sigterm():
    processes = ProcessManager()
    ready = processes.start([sys.executable, '-c', HANDLES_SIGINT], name='ready', ready='armed')
    assert ready.ready and ready.stop() == 0 and 'got SIGINT' in ready.output
    unready = processes.start([sys.executable, '-c', HANDLES_SIGINT], name='unready')
    unready.wait_for_line('armed', timeout=20)
    assert unready.stop() == -15 and 'got SIGINT' not in unready.output


def test_lines_echo_log_and_waiting(tmp_path):
    echoed = []
    log = tmp_path / 'child.log'
    child = ManagedProcess(
        [sys.executable, '-c', "import sys; print('one'); print('two', file=sys.stderr)"],
        name='talker',
        echo=lambda name, line: echoed.append((name, line)),
        log=log,
    )
    assert child.wait(timeout=20) == 0
    assert sorted(child.lines) == ['one', 'two'] and sorted(echoed) == [
        ('talker', 'one'),
        ('talker', 'two'),
    ]
    assert sorted(log.read_text().splitlines()) == ['one', 'two'] and child.tail(1) in (
        'one',
        'two',
    )
    with pytest.raises(TimeoutError, match="exited .* before printing 'three'"):
        child.wait_for_line('three', timeout=5)


def test_a_readiness_line_that_never_comes_stops_the_child():
    processes = ProcessManager(env=child_environment(), cwd=Path.cwd())
    with pytest.raises(TimeoutError, match="no line matching 'never'"):
        processes.start(
            [sys.executable, '-c', 'import time; time.sleep(120)'], ready='never', timeout=0.5
        )
    assert processes.children[0].returncode is not None


def test_python_module_and_child_environment():
    assert python_module('pkg.mod', '--ros-args') == [
        sys.executable,
        '-m',
        'pkg.mod',
        '--ros-args',
    ]
    env = child_environment({'PYTHONPATH': '/b'}, pythonpath=['/a'])
    assert env['PYTHONPATH'] == os.pathsep.join(['/a', '/b']) and env['PYTHONUNBUFFERED'] == '1'
    assert env['RCUTILS_COLORIZED_OUTPUT'] == '0'
