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
Where things are: the repository root and the shared real data beside it.

The shared data (Nordland frames, real rosbag2 bags, malformed bags) lives in
``<repo>/../shared/data`` and is never copied into the repository; a fresh clone has no
``../shared``, so every test that reads it skips with the reason (see ../shared/data/README.md).
"""

from __future__ import annotations

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
SHARED_DATA = REPO_ROOT.parent / 'shared' / 'data'


def shared_data(*parts: str) -> Path:
    """``<repo>/../shared/data/<parts>`` (found relative to the repository; it may be absent)."""
    return SHARED_DATA.joinpath(*parts)


def shared_data_missing(*paths: str) -> str | None:
    """
    Return the skip reason when one of ``paths`` (relative to ../shared/data) is absent.

    Else None.

    The reason names the outermost missing folder below ../shared/data, e.g.
    ``needs ../shared/data/nordland (see ../shared/data/README.md)``.
    """
    for path in paths or ('',):
        missing = shared_data(path)
        if missing.exists():
            continue
        while (
            missing.parent != SHARED_DATA
            and missing != SHARED_DATA
            and not missing.parent.exists()
        ):
            missing = missing.parent
        return (
            f'needs ../{missing.relative_to(REPO_ROOT.parent).as_posix()} (see '
            '../shared/data/README.md)'
        )
    return None


def needs_shared_data(*paths: str) -> pytest.MarkDecorator:
    """
    Return a skip marker for tests that read ``paths`` under ../shared/data.

    All of it when none given.
    """
    reason = shared_data_missing(*paths)
    return pytest.mark.skipif(reason is not None, reason=reason or '')


def require_shared_data(*parts: str) -> Path:
    """``shared_data(*parts)``, or skip the running test with the reason when it is absent."""
    reason = shared_data_missing(Path(*parts).as_posix())
    if reason is not None:
        pytest.skip(reason)
    return shared_data(*parts)
