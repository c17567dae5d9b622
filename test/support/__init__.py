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
Helpers shared by the tests; conftest.py holds the fixtures.

``paths``
    ``REPO_ROOT``, ``shared_data(*parts)`` (the real data under ``<repo>/../shared/data``) and
    ``needs_shared_data(...)``, a skip marker naming what is missing.
``dds``
    ROS domain ids reserved per test on this machine, the environment of ROS child processes.
``images``
    Seeded synthetic greyscale views (pure numpy): places, revisits, preprocessed stacks.
``ros``
    This test process's rclpy side: ``Probe`` (publish, record, call), ``RawCollector``,
    ``spin_until``, QoS profiles, payload and log helpers.
``seqslam_route``
    A SeqSLAM node process mapped with a 30-place synthetic route (node robustness tests).

Importing the package puts the repository root first on ``sys.path``, so ``salience_ros`` is
this checkout (also in child processes started as ``python test/.../test_x.py``).
"""

from __future__ import annotations

from pathlib import Path
import sys

_REPO_ROOT = str(Path(__file__).resolve().parents[2])
if _REPO_ROOT not in sys.path:
    sys.path.insert(0, _REPO_ROOT)
