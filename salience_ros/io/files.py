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

"""Atomic file writes: a reader sees the old file or the new one, never half of either."""

from __future__ import annotations

from collections.abc import Callable
import os
from pathlib import Path
import tempfile


def write_atomically(path, write: Callable[[object], None]) -> Path:
    """
    Call ``write(binary_file)`` on a temporary file, fsync it, rename it over ``path``.

    The temporary file is beside ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    descriptor, temporary = tempfile.mkstemp(
        prefix=f'.{path.name}.', suffix='.tmp', dir=path.parent
    )
    try:
        with os.fdopen(descriptor, 'wb') as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    directory = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(directory)
    finally:
        os.close(directory)
    return path


class OutputError(ValueError):
    """An output path that cannot be written (named with the argument that gave it)."""


def check_writable(path, *, what: str, folder: bool = False) -> Path:
    """
    Refuse, before any work, an output ``path`` that cannot be written.

    ``what`` names the argument.

    ``folder``: the path is a folder (it may exist, or is created with its parents), else a file
    (it may exist and is replaced, but must not be a folder). The check creates and removes a
    temporary file in the nearest existing folder, so permissions, read-only or immutable folders
    and a root user are all judged as the real write will be.
    """
    path = Path(path)
    if path.exists() and path.is_dir() != folder:
        raise OutputError(f'{what} {path}: exists and is {"not " if folder else ""}a folder')
    existing = path if folder else path.parent
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(f'{what} {path}: {existing} is a file, not a folder')
    try:
        descriptor, probe = tempfile.mkstemp(prefix='.salience-ros-write-check-', dir=existing)
        os.close(descriptor)
        os.unlink(probe)
    except OSError as error:
        raise OutputError(
            f'{what} {path}: cannot write in {existing} ({error.strerror or error})'
        ) from None
    return path
