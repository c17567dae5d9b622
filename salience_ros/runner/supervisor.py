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
Child processes in process groups of their own.

Start, capture lines, wait for one, stop (no launch package).

Every child starts a new session (``start_new_session``), so a signal to its group reaches the
grandchildren too and the terminal's Ctrl-C reaches only this process, which then stops its
children in order. :meth:`ManagedProcess.stop` sends SIGINT (SIGTERM first when the child has
not said it is ready: before ``rclpy.init`` a SIGINT may go unhandled), then SIGTERM, then
SIGKILL, and at the end SIGKILL to whatever is left of the group. Used by ``salience-ros run``,
the benchmarks and the tests' ``processes`` fixture. Since the children are not in this process's
group, a signal to this process alone would orphan them: inside :func:`interruptible` SIGINT,
SIGTERM and SIGHUP are only recorded (:class:`Interruption`); the code polls
:meth:`Interruption.check`, which raises :class:`Interrupted` at a point where unwinding is safe,
so ``finally`` blocks stop the children (a signal can never land half-way through starting a
child or writing a file), and the caller exits with ``128 + signal`` (130 for SIGINT, 143 for
SIGTERM).
"""

from __future__ import annotations

import atexit
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import threading
import time

#: ``echo(name, line)``: called for every output line (from a reader thread; one call at a time
#: across all children, so lines an echo prints never interleave).
Echo = Callable[[str, str], None]
_ECHO_LOCK = threading.Lock()


class ManagedProcess:
    """
    A child process whose stdout and stderr are collected line by line, in arrival order.

    :ivar proc: the :class:`subprocess.Popen`.
    :ivar lines: output lines so far (str, without newline; stdout and stderr interleaved).
    :ivar ready: True once the caller knows the child is up (:meth:`ProcessManager.start`
        sets it when the ``ready`` line appeared); decides the first signal of :meth:`stop`.
    """

    def __init__(
        self,
        cmd: Sequence[str],
        *,
        env: Mapping[str, str] | None = None,
        cwd: str | os.PathLike[str] | None = None,
        name: str | None = None,
        echo: Echo | None = None,
        log: str | os.PathLike[str] | None = None,
    ) -> None:
        self.cmd = [str(c) for c in cmd]
        self.name = name or ' '.join(self.cmd[:3])
        self.lines: list[str] = []
        self.ready = False
        self._echo = echo
        self._log = open(log, 'w') if log is not None else None
        self._cond = threading.Condition()
        self._closed_streams = 0
        self.proc = subprocess.Popen(
            self.cmd,
            env=dict(env) if env is not None else None,
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )  # own process group: killpg reaches grandchildren
        _RUNNING.add(self)
        self._threads = [
            threading.Thread(
                target=self._pump, args=(stream,), daemon=True, name=f'{self.name}-{label}'
            )
            for label, stream in (('out', self.proc.stdout), ('err', self.proc.stderr))
        ]
        for thread in self._threads:
            thread.start()

    def _pump(self, stream) -> None:
        for raw in iter(stream.readline, b''):
            line = raw.decode('utf-8', 'replace').rstrip('\r\n')
            with self._cond:
                self.lines.append(line)
                if self._log is not None:
                    self._log.write(line + '\n')
                    self._log.flush()
                self._cond.notify_all()
            if self._echo is not None:
                with _ECHO_LOCK:
                    self._echo(self.name, line)
        stream.close()
        with self._cond:
            self._closed_streams += 1
            if self._closed_streams == 2 and self._log is not None:
                self._log.close()
            self._cond.notify_all()

    @property
    def pid(self) -> int:
        return self.proc.pid

    @property
    def output(self) -> str:
        """All output so far as one string."""
        with self._cond:
            return '\n'.join(self.lines)

    @property
    def returncode(self) -> int | None:
        """Exit code (None while running; negative = killed by that signal)."""
        return self.proc.poll()

    def running(self) -> bool:
        return self.proc.poll() is None

    def tail(self, count: int = 15) -> str:
        """Return the last ``count`` output lines."""
        with self._cond:
            return '\n'.join(self.lines[-count:])

    def wait_for_line(
        self, pattern: str | re.Pattern[str], timeout: float = 20.0, start: int = 0
    ) -> str:
        """
        Wait until an output line (index >= ``start``) matches ``pattern`` (regex search).

        :returns: the matching line.
        :raises TimeoutError: after ``timeout`` s, or if the process exits first (the message
            includes the output so far).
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
                        f'{regex.pattern!r}; output:\n' + '\n'.join(self.lines)
                    )
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise TimeoutError(
                        f'{self.name}: no line matching {regex.pattern!r} within {timeout} s; '
                        'output:\n' + '\n'.join(self.lines)
                    )
                self._cond.wait(remaining)

    def wait(self, timeout: float | None = 30.0) -> int:
        """
        Wait for the process to exit on its own and its output to be read.

        Returns the exit code.

        :raises subprocess.TimeoutExpired: if it is still running after ``timeout`` s.
        """
        code = self.proc.wait(timeout)
        self._finished()
        return code

    def signal(self, sig: int) -> None:
        """Send ``sig`` to the child's process group (nothing if it is gone)."""
        try:
            os.killpg(self.proc.pid, sig)
        except ProcessLookupError:
            pass

    def stop(self, timeout: float = 5.0) -> int:
        """
        Stop the process (and its process group) and return its exit code.

        SIGINT if the process is :attr:`ready`, then SIGTERM, waiting up to ``timeout`` s after
        each, then SIGKILL; finally SIGKILL to the rest of the group (grandchildren).
        """
        if self.proc.poll() is None:
            for sig in [signal.SIGINT, signal.SIGTERM] if self.ready else [signal.SIGTERM]:
                self.signal(sig)
                try:
                    self.proc.wait(timeout)
                    break
                except subprocess.TimeoutExpired:
                    continue
            else:
                self.signal(signal.SIGKILL)
                self.proc.wait(timeout)
        self.signal(signal.SIGKILL)
        self._finished()
        return self.proc.returncode

    def _finished(self) -> None:
        for thread in self._threads:
            thread.join(timeout=5)
        _RUNNING.discard(self)


class ProcessManager:
    """
    Starts child processes and stops them all (last started first) with :meth:`stop_all`.

    ``env``, ``cwd`` and ``echo`` are the defaults of :meth:`start`. Also a context manager::

        with ProcessManager(env=env) as processes:
            node = processes.start([sys.executable, '-m', 'pkg.node'], name='node', ready='ready:')
            ...
    """

    def __init__(
        self,
        *,
        env: Mapping[str, str] | None = None,
        cwd: str | os.PathLike[str] | None = None,
        echo: Echo | None = None,
    ) -> None:
        self.children: list[ManagedProcess] = []
        self._env, self._cwd, self._echo = env, cwd, echo

    def start(
        self,
        cmd: Sequence[str],
        *,
        env: Mapping[str, str] | None = None,
        ready: str | re.Pattern[str] | None = None,
        timeout: float = 20.0,
        cwd: str | os.PathLike[str] | None = None,
        name: str | None = None,
        echo: Echo | None = None,
        log: str | os.PathLike[str] | None = None,
    ) -> ManagedProcess:
        """
        Start ``cmd`` and, if ``ready`` is given, wait for a matching output line.

        :param cmd: argv list (e.g. ``[sys.executable, '-m', 'pkg.mod', ...]``).
        :param env: environment (default: the manager's; for ROS, one from
            :func:`salience_ros.runner.dds.localhost_environment`).
        :param ready: regex searched in each output line; ``None`` = don't wait.
        :param timeout: seconds to wait for ``ready``.
        :param log: also write every output line to this file.
        :raises TimeoutError: readiness not seen in time or process exited (the child is stopped
            first).
        """
        child = ManagedProcess(
            cmd,
            env=self._env if env is None else env,
            cwd=self._cwd if cwd is None else cwd,
            name=name,
            echo=self._echo if echo is None else echo,
            log=log,
        )
        self.children.append(child)
        if ready is not None:
            try:
                child.wait_for_line(ready, timeout)
            except TimeoutError:
                child.stop(timeout=2.0)
                raise
            child.ready = True
        return child

    def stop_all(self, timeout: float = 5.0) -> None:
        """Stop every child still running, last started first (SIGINT/SIGTERM/SIGKILL)."""
        for child in reversed(self.children):
            child.stop(timeout)

    def __enter__(self) -> 'ProcessManager':
        return self

    def __exit__(self, *exc) -> None:
        self.stop_all()


class Interrupted(BaseException):
    """
    Raised by :meth:`Interruption.check` after a stop signal; ``signum`` is the signal.

    A BaseException, so that ``except Exception`` on the way up does not swallow it.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(f'interrupted by {signal.Signals(signum).name}')
        self.signum = signum


class Interruption:
    """The first stop signal received inside :func:`interruptible` (``signum``; None: none yet)."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def __bool__(self) -> bool:
        return self.signum is not None

    def check(self) -> None:
        """Raise :class:`Interrupted` if a stop signal came."""
        if self.signum is not None:
            raise Interrupted(self.signum)

    @property
    def exit_code(self) -> int | None:
        """
        Return ``128 + signal``, None without one.

        The shell's convention: 130 for SIGINT, 143 for SIGTERM.
        """
        return None if self.signum is None else 128 + self.signum

    @property
    def name(self) -> str:
        return '' if self.signum is None else signal.Signals(self.signum).name


@contextmanager
def interruptible(
    signums: Sequence[int] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP),
    *,
    restore: bool = True,
) -> Iterator[Interruption]:
    """
    Record ``signums`` while inside instead of ending the process.

    While inside, ``signums`` are recorded in the yielded :class:`Interruption` instead of ending
    the process or raising where they land; poll its :meth:`~Interruption.check`. A signal this
    process inherited as ignored (``nohup``, ``cmd &`` in a script) stays ignored.
    ``restore=False`` keeps recording after the block (for a command whose process ends right after
    it: a signal in its last moments then cannot kill it between its summary and its exit). No-op
    outside the main thread.
    """
    state = Interruption()
    if threading.current_thread() is not threading.main_thread():
        yield state
        return

    def record(signum, _frame) -> None:
        if state.signum is None:
            state.signum = signum

    previous = {}
    for signum in signums:
        if signal.getsignal(signum) is not signal.SIG_IGN:
            previous[signum] = signal.signal(signum, record)
    try:
        yield state
    finally:
        if restore:
            for signum, handler in previous.items():
                signal.signal(signum, handler)


def python_module(module: str, *arguments: str) -> list[str]:
    """Return the command running ``python -m module ARGUMENTS`` with this interpreter."""
    return [sys.executable, '-m', module, *arguments]


def child_environment(
    base: Mapping[str, str] | None = None, *, pythonpath: Sequence[str | Path] = ()
) -> dict:
    """
    Return ``base`` (default os.environ) with unbuffered, uncoloured output for children.

    Adds ``PYTHONUNBUFFERED=1``, ``PYTHONFAULTHANDLER=1`` (a crash prints its Python stack),
    ``RCUTILS_COLORIZED_OUTPUT=0``, ``RCUTILS_LOGGING_BUFFERED_STREAM=0``, and ``pythonpath``
    in front of ``PYTHONPATH``.
    """
    env = dict(os.environ if base is None else base)
    env.update(
        PYTHONUNBUFFERED='1',
        PYTHONFAULTHANDLER='1',
        RCUTILS_COLORIZED_OUTPUT='0',
        RCUTILS_LOGGING_BUFFERED_STREAM='0',
    )
    if pythonpath:
        paths = [str(p) for p in pythonpath] + [
            p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p
        ]
        env['PYTHONPATH'] = os.pathsep.join(dict.fromkeys(paths))
    return env


#: Children still running; SIGKILLed (group) at interpreter exit as a last resort.
_RUNNING: set[ManagedProcess] = set()


@atexit.register
def _kill_leftovers() -> None:
    for child in list(_RUNNING):
        if child.proc.poll() is None:
            child.signal(signal.SIGKILL)
