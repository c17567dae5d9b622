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
ROS domain ids reserved per test, and the environment every ROS child process gets.

DDS rule of this project: every process that uses ROS runs with its own ``ROS_DOMAIN_ID`` and
the project's Fast DDS profile (``FASTRTPS_DEFAULT_PROFILES_FILE=config/fastdds_localhost.xml``,
``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``, ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp``), so no
packet leaves the machine.

A domain id (1..101) is unique to its holder among *all* pytest processes on the machine (xdist
workers and concurrent runs): candidates derive from a counter plus ``os.getpid()``, and each is
reserved with an ``fcntl`` lock file (:func:`salience_ros.runner.dds.reserve_domain_id`).
"""

from __future__ import annotations

from collections.abc import Mapping
import os

from salience_ros.runner.dds import (  # noqa: F401 - re-exported for conftest
    apply_localhost_environment,
    localhost_environment,
    release_domain_id,
    reserve_domain_id,
)
from salience_ros.runner.supervisor import child_environment as supervised_environment

from .paths import REPO_ROOT

# Visible here on purpose: these are the variables every ROS process must get.
LOCALHOST_VARIABLES = (
    'ROS_DOMAIN_ID',
    'FASTRTPS_DEFAULT_PROFILES_FILE',
    'RMW_IMPLEMENTATION',
    'ROS_AUTOMATIC_DISCOVERY_RANGE',
)


def acquire_domain_id(timeout: float = 30.0) -> int:
    """
    Return a ROS domain id (1..101) no other test, run or bench on this machine holds.

    See :func:`salience_ros.runner.dds.reserve_domain_id`.
    """
    return reserve_domain_id(timeout)


def open_session_domain() -> int:
    """
    Reserve a domain id for the whole pytest process and point ``os.environ`` at it.

    With the localhost profile applied, code that calls ``rclpy.init()`` without a fixture
    still stays on this machine.
    """
    domain_id = acquire_domain_id()
    apply_localhost_environment(domain_id)
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
    assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'].endswith('fastdds_localhost.xml')
    return domain_id


def child_environment(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """
    Return ``localhost_environment(domain_id)`` plus the supervisor's child settings.

    Unbuffered, uncoloured, fault handler; and the repo root on ``PYTHONPATH`` (``python -m
    salience_ros...`` from a checkout).
    """
    env = supervised_environment(localhost_environment(domain_id, base), pythonpath=[REPO_ROOT])
    for name in LOCALHOST_VARIABLES:
        assert name in env, name
    return env
