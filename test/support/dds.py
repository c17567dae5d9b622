"""ROS domain ids reserved per test, and the environment every ROS child process gets.

DDS rule of this project: every process that uses ROS runs with its own ``ROS_DOMAIN_ID`` and
the project's Fast DDS profile (``FASTRTPS_DEFAULT_PROFILES_FILE=config/fastdds_localhost.xml``,
``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``, ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``), so no
packet leaves the machine.

A domain id (1..101) is unique to its holder among *all* pytest processes on the machine (xdist
workers and concurrent runs): candidates derive from a counter plus ``os.getpid()``, and each is
reserved with an ``fcntl`` lock file under ``$TMPDIR/salience_ros_domains/``.
"""
from __future__ import annotations

import fcntl
import itertools
import os
import tempfile
import threading
import time
from collections.abc import Mapping
from pathlib import Path

from salience_ros.runner.dds import apply_localhost_environment, localhost_environment

from .paths import REPO_ROOT

# Visible here on purpose: these are the variables every ROS process must get.
LOCALHOST_VARIABLES = ('ROS_DOMAIN_ID', 'FASTRTPS_DEFAULT_PROFILES_FILE',
                       'RMW_IMPLEMENTATION', 'ROS_AUTOMATIC_DISCOVERY_RANGE')

#: Domain ids handed to tests (0 is left to whoever forgets to set one).
DOMAIN_IDS = range(1, 102)
_LOCK_DIR = Path(tempfile.gettempdir()) / 'salience_ros_domains'
_counter = itertools.count()
_held_locks: dict[int, int] = {}  # domain id -> fd of its lock file
_lock_guard = threading.Lock()


def _try_lock(domain_id: int) -> bool:
    _LOCK_DIR.mkdir(parents=True, exist_ok=True)
    fd = os.open(_LOCK_DIR / f'{domain_id}.lock', os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    os.ftruncate(fd, 0)
    os.write(fd, f'{os.getpid()}\n'.encode())
    _held_locks[domain_id] = fd
    return True


def acquire_domain_id(timeout: float = 30.0) -> int:
    """Reserve a ROS domain id (1..101) not used by any other test on this machine.

    Candidates start at ``(counter + os.getpid() * 37) % range`` so parallel
    runs start far apart; each candidate is reserved with a non-blocking
    ``flock`` (released by :func:`release_domain_id` or at process exit).

    :raises RuntimeError: if all ids stay busy for ``timeout`` seconds.
    """
    deadline = time.monotonic() + timeout
    size = len(DOMAIN_IDS)
    with _lock_guard:
        while True:
            start = next(_counter) + os.getpid() * 37
            for step in range(size):
                candidate = DOMAIN_IDS[(start + step) % size]
                if candidate not in _held_locks and _try_lock(candidate):
                    return candidate
            if time.monotonic() > deadline:
                raise RuntimeError('no free ROS domain id in 1..101 (all locked)')
            time.sleep(0.1)


def release_domain_id(domain_id: int) -> None:
    """Release a domain id reserved by :func:`acquire_domain_id`."""
    with _lock_guard:
        fd = _held_locks.pop(domain_id, None)
    if fd is not None:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def open_session_domain() -> int:
    """Reserve a domain id for the whole pytest process and point ``os.environ`` at it.

    With the localhost profile applied, code that calls ``rclpy.init()`` without a fixture
    still stays on this machine.
    """
    domain_id = acquire_domain_id()
    apply_localhost_environment(domain_id)
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
    assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'].endswith('fastdds_localhost.xml')
    return domain_id


def child_environment(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """``localhost_environment(domain_id)`` plus settings that suit child processes.

    Adds ``PYTHONUNBUFFERED=1``, ``PYTHONFAULTHANDLER=1``, ``RCUTILS_COLORIZED_OUTPUT=0``, the repo root
    on ``PYTHONPATH`` so ``python -m salience_ros...`` works from a checkout.
    """
    env = localhost_environment(domain_id, base)
    env['PYTHONUNBUFFERED'] = '1'
    env['PYTHONFAULTHANDLER'] = '1'  # a crash in a child prints its Python stack
    env['RCUTILS_COLORIZED_OUTPUT'] = '0'
    env['RCUTILS_LOGGING_BUFFERED_STREAM'] = '0'
    paths = [str(REPO_ROOT)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p]
    env['PYTHONPATH'] = os.pathsep.join(dict.fromkeys(paths))
    for name in LOCALHOST_VARIABLES:
        assert name in env, name
    return env
