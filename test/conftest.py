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
Shared pytest fixtures.

Per-test ROS domains that stay on localhost, child processes, shared data.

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

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from support.dds import (
    acquire_domain_id,
    child_environment,
    open_session_domain,
    release_domain_id,
)
from support.paths import REPO_ROOT, require_shared_data

# isort: split
from salience_ros.runner.dds import apply_localhost_environment  # noqa: I100  (after support)

# Session-wide default for in-process rclpy users who do not take a fixture.
SESSION_DOMAIN_ID = open_session_domain()


@pytest.fixture
def ros_domain_id() -> Iterator[int]:
    """Yield a ROS domain id (int, 1..101) reserved for this test only (xdist-safe)."""
    domain_id = acquire_domain_id()
    try:
        yield domain_id
    finally:
        release_domain_id(domain_id)


@pytest.fixture
def ros_env(ros_domain_id: int) -> dict[str, str]:
    """
    Environment dict for ROS child processes of this test.

    Contains ``ROS_DOMAIN_ID=<ros_domain_id>``,
    ``FASTRTPS_DEFAULT_PROFILES_FILE=<abs path of config/fastdds_localhost.xml>``,
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``,
    ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp`` (see ``support.dds.child_environment``).
    Pass it as ``env=`` to :meth:`ProcessManager.start` / ``subprocess``.
    """
    return child_environment(ros_domain_id)


@pytest.fixture
def shared_data_dir() -> Callable[..., Path]:
    """
    Return the shared data lookup: called with ``*parts``, the path under shared data.

    ``shared_data_dir(*parts)`` gives the path ``<repo>/../shared/data/<parts>``; it skips the test
    with the reason ("needs ../shared/data/nordland (see ../shared/data/README.md)") when absent.
    """
    return require_shared_data


@pytest.fixture
def rclpy_context(ros_domain_id: int) -> Iterator[object]:
    """
    Yield an initialised ``rclpy.Context`` of this process on ``ros_domain_id``.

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
    rclpy.init(
        context=context,
        domain_id=ros_domain_id,
        signal_handler_options=rclpy.signals.SignalHandlerOptions.NO,
    )
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)
        context.destroy()  # the participant goes now, not at garbage collection
        apply_localhost_environment(SESSION_DOMAIN_ID)


# The process supervisor is the runner's (process groups, SIGINT -> SIGTERM -> SIGKILL, line
# capture).
from salience_ros.runner.supervisor import ProcessManager  # noqa: E402


@pytest.fixture
def processes() -> Iterator[ProcessManager]:
    """
    Yield a :class:`ProcessManager`; all its children are stopped when the test ends.

    Session-domain environment, the repo as working directory.
    """
    manager = ProcessManager(env=child_environment(SESSION_DOMAIN_ID), cwd=REPO_ROOT)
    try:
        yield manager
    finally:
        manager.stop_all()
