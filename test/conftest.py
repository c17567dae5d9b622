"""Shared pytest fixtures: per-test ROS domains that stay on localhost, child processes.

DDS rule of this project: every process that uses ROS runs with its own
``ROS_DOMAIN_ID`` and the project's Fast DDS profile
(``FASTRTPS_DEFAULT_PROFILES_FILE=config/fastdds_localhost.xml``,
``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``, ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``),
so no packet leaves the machine.  The fixtures here make that the default:

``ros_domain_id``
    an int in 1..101 unique to this test among *all* pytest processes on the
    machine (xdist workers and concurrent runs): derived from a counter plus
    ``os.getpid()`` modulo the range, and reserved with an ``fcntl`` lock file
    under ``$TMPDIR/salience_ros_domains/`` held for the test's duration.
``ros_env``
    ``salience_ros.runner.dds.localhost_environment(ros_domain_id)``: a full environment
    dict for ``subprocess.Popen(env=...)`` (plus ``PYTHONUNBUFFERED=1`` and
    uncoloured rcutils logs, and the repo root on ``PYTHONPATH``).
``rclpy_context``
    an initialised ``rclpy.Context`` in *this* process on ``ros_domain_id``,
    shut down after the test.  Create nodes with ``Node(name, context=ctx)``.
``processes``
    a :class:`ProcessManager`; ``processes.start(cmd, env=ros_env, ready='...')``
    starts a child, waits for a readiness line, and every child is stopped
    (SIGINT, then SIGTERM, then SIGKILL) when the test ends.

At import time this module also points ``os.environ`` at the localhost profile
with a session domain id, so code that calls ``rclpy.init()`` without a fixture
still stays on this machine.
"""

from __future__ import annotations

import fcntl
import itertools
import os
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from salience_ros.runner.dds import (  # noqa: E402
    apply_localhost_environment,
    localhost_environment,
)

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


# Session-wide default for in-process rclpy users who do not take a fixture.
SESSION_DOMAIN_ID = acquire_domain_id()
apply_localhost_environment(SESSION_DOMAIN_ID)
assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'].endswith('fastdds_localhost.xml')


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


@pytest.fixture
def ros_domain_id() -> Iterator[int]:
    """A ROS domain id (int, 1..101) reserved for this test only (xdist-safe)."""
    domain_id = acquire_domain_id()
    try:
        yield domain_id
    finally:
        release_domain_id(domain_id)


@pytest.fixture
def ros_env(ros_domain_id: int) -> dict[str, str]:
    """Environment dict for ROS child processes of this test.

    Contains ``ROS_DOMAIN_ID=<ros_domain_id>``,
    ``FASTRTPS_DEFAULT_PROFILES_FILE=<abs path of config/fastdds_localhost.xml>``,
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``,
    ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp`` (see :func:`child_environment`).
    Pass it as ``env=`` to :meth:`ProcessManager.start` / ``subprocess``.
    """
    return child_environment(ros_domain_id)


@pytest.fixture
def rclpy_context(ros_domain_id: int) -> Iterator[object]:
    """An initialised ``rclpy.Context`` of this process on ``ros_domain_id``.

    The localhost profile is applied to ``os.environ`` before ``rclpy.init``
    (Fast DDS reads the profile once per process, when the first participant
    is created, so every in-process context uses it).  Example::

        def test_x(rclpy_context, ros_env, processes):
            node = rclpy.node.Node('probe', context=rclpy_context)
            executor = rclpy.executors.SingleThreadedExecutor(context=rclpy_context)
            ...

    Nodes created on it are destroyed by ``rclpy.try_shutdown`` at teardown.
    """
    import rclpy

    apply_localhost_environment(ros_domain_id)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain_id,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)
        apply_localhost_environment(SESSION_DOMAIN_ID)


# The process supervisor is the runner's (process groups, SIGINT -> SIGTERM -> SIGKILL, line capture).
from salience_ros.runner.supervisor import ProcessManager  # noqa: E402


@pytest.fixture
def processes() -> Iterator[ProcessManager]:
    """A :class:`ProcessManager` (session-domain environment, the repo as working directory); all
    its children are stopped when the test ends."""
    manager = ProcessManager(env=child_environment(SESSION_DOMAIN_ID), cwd=REPO_ROOT)
    try:
        yield manager
    finally:
        manager.stop_all()
