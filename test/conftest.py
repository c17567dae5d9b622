"""Shared pytest fixtures: per-test ROS domains that stay on localhost, child processes, shared data.

DDS rule of this project: every process that uses ROS runs with its own
``ROS_DOMAIN_ID`` and the project's Fast DDS profile
(``FASTRTPS_DEFAULT_PROFILES_FILE=config/fastdds_localhost.xml``,
``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``, ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``),
so no packet leaves the machine.  The fixtures here make that the default (the helpers behind
them are in the ``support`` package):

``ros_domain_id``
    an int in 1..101 unique to this test among *all* pytest processes on the
    machine (xdist workers and concurrent runs), reserved with a lock file
    (``support.dds.acquire_domain_id``) held for the test's duration.
``ros_env``
    ``salience_ros.runner.dds.localhost_environment(ros_domain_id)``: a full environment
    dict for ``subprocess.Popen(env=...)`` (plus ``PYTHONUNBUFFERED=1`` and
    uncoloured rcutils logs, and the repo root on ``PYTHONPATH``).
``shared_data_dir``
    ``shared_data_dir('nordland', 'summer')``: that path under ``<repo>/../shared/data``;
    the test skips with the reason when it is absent (``support.paths``).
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

Markers (setup.cfg): ``ros`` on tests that start rclpy/DDS or node processes, ``slow`` on
tests that take more than about 5 s; ``pytest -m "not ros and not slow"`` is the fast loop.
"""

from __future__ import annotations

import atexit
import os
import re
import signal
import subprocess
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path

import pytest

from support.dds import acquire_domain_id, child_environment, open_session_domain, release_domain_id
from support.paths import REPO_ROOT, require_shared_data

from salience_ros.runner.dds import apply_localhost_environment  # after support: this checkout's

# Session-wide default for in-process rclpy users who do not take a fixture.
SESSION_DOMAIN_ID = open_session_domain()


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
    ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp`` (see ``support.dds.child_environment``).
    Pass it as ``env=`` to :meth:`ProcessManager.start` / ``subprocess``.
    """
    return child_environment(ros_domain_id)


@pytest.fixture
def shared_data_dir() -> Callable[..., Path]:
    """``shared_data_dir(*parts)``: the path ``<repo>/../shared/data/<parts>``; skips the test
    with the reason ("needs ../shared/data/nordland (see ../shared/data/README.md)") when absent."""
    return require_shared_data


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


class ManagedProcess:
    """A child process whose merged stdout+stderr is collected line by line.

    :ivar proc: the :class:`subprocess.Popen`.
    :ivar lines: output lines so far (str, without newline; stdout and stderr
        interleaved in arrival order).
    :ivar ready: True once the readiness pattern has been seen.
    """

    def __init__(self, cmd: Sequence[str], *, env: Mapping[str, str] | None,
                 cwd: str | os.PathLike[str] | None, name: str) -> None:
        self.cmd = [str(c) for c in cmd]
        self.name = name
        self.lines: list[str] = []
        self.ready = False
        self._cond = threading.Condition()
        self._closed_streams = 0
        self.proc = subprocess.Popen(
            self.cmd, env=dict(env) if env is not None else None, cwd=cwd,
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            start_new_session=True)  # own process group: killpg reaches grandchildren
        self._threads = [
            threading.Thread(target=self._pump, args=(stream,), daemon=True,
                             name=f'{name}-{label}')
            for label, stream in (('out', self.proc.stdout), ('err', self.proc.stderr))]
        for thread in self._threads:
            thread.start()

    def _pump(self, stream) -> None:
        for raw in iter(stream.readline, b''):
            line = raw.decode('utf-8', 'replace').rstrip('\r\n')
            with self._cond:
                self.lines.append(line)
                self._cond.notify_all()
        stream.close()
        with self._cond:
            self._closed_streams += 1
            self._cond.notify_all()

    @property
    def output(self) -> str:
        """All output so far as one string."""
        with self._cond:
            return '\n'.join(self.lines)

    @property
    def returncode(self) -> int | None:
        """Exit code (None while running; negative = killed by that signal)."""
        return self.proc.poll()

    def wait_for_line(self, pattern: str | re.Pattern[str], timeout: float = 20.0,
                      start: int = 0) -> str:
        """Wait until an output line (index >= ``start``) matches ``pattern`` (regex search).

        :returns: the matching line.
        :raises TimeoutError: after ``timeout`` s, or if the process exits first
            (the message includes the output so far).
        """
        regex = re.compile(pattern) if isinstance(pattern, str) else pattern
        deadline = time.monotonic() + timeout
        index = start
        with self._cond:
            while True:
                while index < len(self.lines):
                    if regex.search(self.lines[index]):
                        return self.lines[index]
                    index += 1
                if self._closed_streams == 2:
                    raise TimeoutError(
                        f'{self.name} exited (rc={self.proc.wait()}) before printing '
                        f'{regex.pattern!r}; output:\n' + '\n'.join(self.lines))
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise TimeoutError(
                        f'{self.name}: no line matching {regex.pattern!r} within {timeout} s; '
                        'output:\n' + '\n'.join(self.lines))
                self._cond.wait(remaining)

    def wait(self, timeout: float = 30.0) -> int:
        """Wait for the process to exit on its own; returns the exit code.

        :raises subprocess.TimeoutExpired: if it is still running after ``timeout`` s.
        """
        code = self.proc.wait(timeout)
        for thread in self._threads:
            thread.join(timeout=5)
        return code

    def _signal(self, sig: int) -> None:
        try:
            os.killpg(self.proc.pid, sig)
        except ProcessLookupError:
            pass

    def stop(self, timeout: float = 5.0) -> int:
        """Stop the process (and its process group) and return its exit code.

        Sends SIGINT if the process announced readiness (before that, an rclpy
        process may not handle it yet), then SIGTERM, then SIGKILL, waiting up
        to ``timeout`` s after each.
        """
        if self.proc.poll() is None:
            signals = [signal.SIGINT, signal.SIGTERM] if self.ready else [signal.SIGTERM]
            for sig in signals:
                self._signal(sig)
                try:
                    self.proc.wait(timeout)
                    break
                except subprocess.TimeoutExpired:
                    continue
            else:
                self._signal(signal.SIGKILL)
                self.proc.wait(timeout)
        # reap anything left in the group (grandchildren)
        self._signal(signal.SIGKILL)
        for thread in self._threads:
            thread.join(timeout=5)
        return self.proc.returncode


class ProcessManager:
    """Starts child processes for one test and stops them all at teardown.

    Use through the ``processes`` fixture::

        def test_node(processes, ros_env):
            node = processes.start(
                [sys.executable, '-m', 'salience_ros.nodes.replay_node',
                 '--ros-args', '-p', f'bag_path:={bag}'],
                env=ros_env, ready=r'opened bag')
            ...
            assert node.wait(timeout=30) == 0
    """

    def __init__(self) -> None:
        self.children: list[ManagedProcess] = []

    def start(self, cmd: Sequence[str], *, env: Mapping[str, str] | None = None,
              ready: str | re.Pattern[str] | None = None, timeout: float = 20.0,
              cwd: str | os.PathLike[str] | None = None,
              name: str | None = None) -> ManagedProcess:
        """Start ``cmd`` and, if ``ready`` is given, wait for a matching output line.

        :param cmd: argv list (e.g. ``[sys.executable, '-m', 'pkg.mod', ...]``).
        :param env: environment; pass ``ros_env`` for anything using ROS.  ``None``
            uses a :func:`child_environment` on the session domain (still localhost).
        :param ready: regex searched in each stdout/stderr line; ``None`` = don't wait.
        :param timeout: seconds to wait for ``ready``.
        :raises TimeoutError: readiness not seen in time or process exited
            (the child is stopped first).
        """
        if env is None:
            env = child_environment(SESSION_DOMAIN_ID)
        child = ManagedProcess(cmd, env=env, cwd=cwd or REPO_ROOT,
                               name=name or ' '.join(str(c) for c in cmd[:3]))
        self.children.append(child)
        _ALL_CHILDREN.append(child)
        if ready is not None:
            try:
                child.wait_for_line(ready, timeout)
            except TimeoutError:
                child.stop(timeout=2.0)
                raise
            child.ready = True
        return child

    def stop_all(self, timeout: float = 5.0) -> None:
        """Stop every child still running (SIGINT/SIGTERM/SIGKILL)."""
        for child in reversed(self.children):
            child.stop(timeout)


_ALL_CHILDREN: list[ManagedProcess] = []


@atexit.register
def _kill_leftovers() -> None:  # last resort if a finaliser did not run
    for child in _ALL_CHILDREN:
        if child.proc.poll() is None:
            child._signal(signal.SIGKILL)


@pytest.fixture
def processes() -> Iterator[ProcessManager]:
    """A :class:`ProcessManager`; all its children are stopped when the test ends."""
    manager = ProcessManager()
    try:
        yield manager
    finally:
        manager.stop_all()
