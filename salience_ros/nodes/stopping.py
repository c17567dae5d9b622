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
SIGINT and SIGTERM end a node process quietly at any moment: never a traceback.

One handler, three phases (``salience_ros.nodes.toolkit.run`` moves between them):

* ``starting``: the node module's imports (:func:`quiet_imports`, when it runs as
  ``python -m``). Nothing to clean up yet: the process exits at once, 128 + the signal
  (130 for SIGINT, 143 for SIGTERM), without a word (``os._exit``: an exception raised inside an
  import would be turned into an ImportError by the C code doing it, traceback and all).
* ``running``: from before ``rclpy.init`` to the end of the node's spin or work. The signal is
  only recorded in :data:`received`: an exception thrown into rclpy at a random instant leaves
  half-built objects behind (an executor whose ``__del__`` fails), and code called from a handler
  may deadlock on a lock the interrupted code holds. rclpy's own handler, which ``rclpy.init``
  puts in front of this one, shuts the context down, so a spin returns and a node's work loop
  sees ``context.ok()`` turn false; ``run`` looks at :data:`received` between its steps (before
  rclpy started, while the node was being made) and takes an error of a call the shutdown cut
  short for the stop it is, not a mistake or a bug.
* ``stopping``: the clean-up (executor, threads, ``destroy_node`` with its final logs and map
  saves, rclpy shutdown) and after it. Further signals are counted and ignored, so the clean-up,
  bounded by its own timeouts, is never cut off half-way; SIGKILL still ends a hung one.

Imports nothing heavy: the node modules import it before rclpy, numpy and OpenCV.
"""

from __future__ import annotations

import os
import signal

#: The signals that stop a node.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
PHASES = ('starting', 'running', 'stopping')

_phase = 'starting'
#: Every stop signal received, in order.
received: list[int] = []


def _handle(signum, frame) -> None:
    received.append(signum)
    if _phase == 'starting':
        os._exit(128 + signum)
    # running: rclpy's handler has shut the context down; stopping: the clean-up goes on


def phase() -> str:
    """Return the phase in force (one of :data:`PHASES`)."""
    return _phase


def set_phase(name: str) -> None:
    """
    Enter phase ``name`` (one of :data:`PHASES`).

    The handler must be installed (:func:`install`).
    """
    global _phase
    if name not in PHASES:
        raise ValueError(f'phase must be one of {", ".join(PHASES)}, got {name!r}')
    _phase = name


def install(name: str) -> dict:
    """
    Enter phase ``name`` with this module's handler for :data:`STOP_SIGNALS`.

    Main thread only; before ``rclpy.init``, which puts its handler in front. Returns the handlers
    it replaced, for :func:`restore` (empty when it was installed already).
    """
    set_phase(name)
    previous = {}
    for signum in STOP_SIGNALS:
        current = signal.getsignal(signum)
        if current is not _handle:
            previous[signum] = current
            signal.signal(signum, _handle)
    return previous


def reinstall() -> None:
    """
    Install this module's handler again (phase unchanged), after rclpy's shutdown took it away.

    Rclpy puts back the default action, so a late SIGTERM would kill the process in its last
    instants.
    """
    for signum in STOP_SIGNALS:
        signal.signal(signum, _handle)


def restore(previous: dict) -> None:
    """
    Put back the handlers :func:`install` replaced.

    With none (a node process that installed it at its imports: its work is done) ignore the
    signals until the process has exited: Python's finalisation puts back the default action of
    every handler it knows, and DDS takes a moment to close, so a late SIGTERM would still end a
    clean stop as killed.
    """
    set_phase('stopping')
    for signum, handler in previous.items():
        signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
    if not previous:
        for signum in STOP_SIGNALS:
            signal.signal(signum, signal.SIG_IGN)


def quiet_imports(module_name: str) -> None:
    """
    In a node module run as a program (``module_name == "__main__"``).

    A stop signal during the imports that follow ends the process quietly (``starting``).
    """
    if module_name == '__main__':
        install('starting')
