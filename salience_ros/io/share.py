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
Where the package's data lives: ``config/``, ``bags/`` and ``launch/`` (one search for all).

A checkout keeps them beside the ``salience_ros`` package; an install (pip or colcon) in
``<prefix>/share/salience_ros/``. :func:`share_dir` looks in that order: the checkout, this
interpreter's prefix, then the ament index (``AMENT_PREFIX_PATH``).
"""

from __future__ import annotations

from pathlib import Path
import sys

PACKAGE_NAME = 'salience_ros'


def _candidates() -> list[Path]:
    found = [Path(__file__).resolve().parents[2], Path(sys.prefix) / 'share' / PACKAGE_NAME]
    try:
        from ament_index_python.packages import get_package_share_directory

        found.append(Path(get_package_share_directory(PACKAGE_NAME)))
    except Exception:  # noqa: BLE001 - not in the ament index: the other places decide
        pass
    return found


def share_dir() -> Path:
    """
    Return the folder holding ``config/`` (and ``bags/``, ``launch/``).

    Raises FileNotFoundError naming the places looked in when none has ``config/``.
    """
    candidates = _candidates()
    for candidate in candidates:
        if (candidate / 'config').is_dir():
            return candidate
    raise FileNotFoundError(
        f'{PACKAGE_NAME} data (config/) not found; looked in: '
        + ', '.join(str(c) for c in candidates)
    )


def config_dir() -> Path:
    """Return the package's ``config/`` folder (parameter files, the Fast DDS profile)."""
    return share_dir() / 'config'


def bundled_bag() -> Path:
    """Return the bundled demo bag, ``bags/demo_route``."""
    return share_dir() / 'bags' / 'demo_route'
