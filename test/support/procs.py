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
Processes seen through /proc.

A process's children, whether it still runs, whether a group lives.
"""

from __future__ import annotations

from pathlib import Path


def _stat_fields(stat: Path) -> list[str] | None:
    try:
        return stat.read_text().rsplit(')', 1)[1].split()
    except OSError:
        return None


def children(pid: int) -> set[int]:
    """Return the pids whose parent is ``pid``."""
    found = set()
    for stat in Path('/proc').glob('[0-9]*/stat'):
        fields = _stat_fields(stat)
        if fields is not None and int(fields[1]) == pid:
            found.add(int(stat.parent.name))
    return found


def running(pid: int) -> bool:
    """Return True while ``pid`` exists and is not a zombie."""
    fields = _stat_fields(Path(f'/proc/{pid}/stat'))
    return fields is not None and fields[0] != 'Z'


def group_alive(pgid: int) -> bool:
    """Return some process (not a zombie) still in process group ``pgid``."""
    for stat in Path('/proc').glob('[0-9]*/stat'):
        fields = _stat_fields(stat)
        if fields is not None and fields[0] != 'Z' and int(fields[2]) == pgid:
            return True
    return False
