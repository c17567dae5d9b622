"""Child node processes for the runner: start, wait for a log line, stop cleanly (no launch package needed)."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections import deque


class NodeProcess:
    """One node in its own process, its merged output kept (and optionally echoed with a prefix).

    Started with ``subprocess.Popen`` (never a shell ``&``, which would ignore SIGINT
    until rclpy.init); stop() sends SIGINT, then SIGTERM, then SIGKILL.
    """

    def __init__(self, name: str, command: list[str], *, env: dict, echo=None, cwd=None):
        self.name = name
        self.lines: deque[str] = deque(maxlen=2000)
        self._echo = echo
        self._seen = threading.Condition()
        self.process = subprocess.Popen(command, env=env, cwd=cwd, stdin=subprocess.DEVNULL,
                                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
        self._reader = threading.Thread(target=self._read, name=f"{name}-output", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.process.stdout:
            line = line.rstrip("\n")
            with self._seen:
                self.lines.append(line)
                self._seen.notify_all()
            if self._echo is not None:
                self._echo(self.name, line)
        with self._seen:
            self._seen.notify_all()

    def wait_for(self, pattern: str, *, timeout: float) -> bool:
        """True once a line matching ``pattern`` (regex) was printed; False on exit or timeout."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        checked = 0
        with self._seen:
            while True:
                lines = list(self.lines)
                if any(regex.search(line) for line in lines[checked:]):
                    return True
                checked = len(lines)
                remaining = deadline - time.monotonic()
                if remaining <= 0 or (self.process.poll() is not None and not self._reader.is_alive()):
                    return False
                self._seen.wait(min(remaining, 0.2))

    def running(self) -> bool:
        return self.process.poll() is None

    def stop(self, *, timeout: float = 10.0) -> int:
        """SIGINT, wait; then SIGTERM; then SIGKILL. Returns the exit code."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            if self.process.poll() is not None:
                break
            self.process.send_signal(sig)
            try:
                self.process.wait(wait)
            except subprocess.TimeoutExpired:
                continue
        self._reader.join(timeout=2.0)
        return self.process.returncode

    def tail(self, count: int = 15) -> str:
        return "\n".join(list(self.lines)[-count:])


def python_module(module: str, *ros_arguments: str) -> list[str]:
    """The command running ``python -m module --ros-args ...`` with this interpreter."""
    command = [sys.executable, "-m", module]
    if ros_arguments:
        command += ["--ros-args", *ros_arguments]
    return command


def child_environment(base: dict | None = None) -> dict:
    """``base`` (default os.environ) with unbuffered, uncoloured output for children."""
    env = dict(os.environ if base is None else base)
    env.update(PYTHONUNBUFFERED="1", RCUTILS_COLORIZED_OUTPUT="0")
    return env
