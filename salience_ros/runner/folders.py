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
A run's output folder.

Created (a free name of its own when asked), and removed again when the run leaves it empty
(refused, or nothing recorded), up to the outermost folder the run created.
"""

from __future__ import annotations

from pathlib import Path

from .checks import RunArgumentError


def make_output_folder(out_dir: Path, *, unique: bool) -> tuple[Path, Path | None]:
    """
    Create ``out_dir`` (with ``unique``, ``out_dir-2``, ... when it exists).

    The folder, and the outermost folder this created (None if it existed), removed again if the
    run leaves it empty.
    """
    first_new = next((p for p in reversed([out_dir, *out_dir.parents]) if not p.exists()), None)
    for attempt in range(1, 1000):
        folder = out_dir if attempt == 1 else out_dir.with_name(f'{out_dir.name}-{attempt}')
        try:
            folder.parent.mkdir(parents=True, exist_ok=True)
            folder.mkdir(exist_ok=not unique)
            return folder, (first_new if attempt == 1 else folder)
        except FileExistsError:
            continue
    raise RunArgumentError(f'--out {out_dir}: no free folder name')


def remove_if_empty(created: Path | None, folder: Path) -> None:
    """
    Remove ``folder`` and its parents up to ``created`` while empty.

    ``created``: from :func:`make_output_folder`.
    """
    if created is None:
        return
    for path in [folder, *folder.parents]:
        if not path.exists() or any(path.iterdir()):
            break
        path.rmdir()
        if path == created:
            break
