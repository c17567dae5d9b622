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

"""The ament_python template's flake8 test: ament_flake8 with ROS's configuration."""

import subprocess
import sys

import pytest
from support.paths import REPO_ROOT

#: What ament_flake8 checks: the package, its tests, the launch file, the benches, the lint tools
#: and setup.py (not .venv/, build/ or out/, which hold copies and outputs).
PATHS = ['salience_ros', 'test', 'launch', 'bench', 'tools', 'setup.py']


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    # A child process: flake8 forks its workers, and a fork of this process (which may hold an
    # rclpy context's DDS threads from earlier tests) can crash in the child and hang the pool.
    done = subprocess.run(
        [sys.executable, '-m', 'ament_flake8.main', *PATHS], cwd=REPO_ROOT,
        capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, 'ament_flake8 found code style errors / warnings:\n' + (
        done.stdout + done.stderr)
