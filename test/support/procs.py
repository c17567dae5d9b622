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
