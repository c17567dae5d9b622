"""What a bag holds (topics, types, counts, duration, storage), for ``salience-ros bag info``.

:func:`bag_info` opens any bag :mod:`salience_ros.io.bags` can read (a directory with
metadata.yaml, a single .mcap/.db3 file, or a metadata-less directory of one bag's storage
files) and returns a plain dict; :func:`~salience_ros.reporting.tables.format_bag_info` renders
it as text.  A bag that cannot be opened raises :class:`~salience_ros.io.bags.BagError` whose
message is one line naming the bag and the cause; :func:`main` (``python -m
salience_ros.commands.bag_info BAG ...``) prints that line and returns 2. The ``salience-ros``
command is :mod:`salience_ros.commands.bag`.
"""
from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from ..io.bags import BagError, open_bag
from ..reporting.tables import format_bag_info

__all__ = ["bag_info", "format_bag_info", "main"]


def bag_info(path) -> dict:
    """Summary of the bag at ``path``.

    :returns: ``{'path', 'storage', 'files', 'reindexed', 'cut_short', 'message_count', 'start_ns',
        'end_ns', 'duration_ns', 'topics': {name: {'type', 'count'}}}`` (times in ns since the
        epoch; ``files`` the storage files; ``reindexed`` True when metadata.yaml is missing and
        the storage files were read directly; ``cut_short`` the mcap files without a valid
        footer, ``{name: complete messages}``, counted up to the cut as the replay reads them).
    :raises BagError: the bag cannot be opened (one line: ``bag '<path>': <cause>``).
    """
    path = Path(path)
    with open_bag(path, reindex=True, recover=True) as bag:
        if bag.reindexed_files:
            files = [p.name for p in bag.reindexed_files]
        elif path.is_dir():
            files = sorted(p.name for p in path.iterdir() if p.suffix in (".mcap", ".db3"))
        else:
            files = [path.name]
        return {
            "path": str(path),
            "storage": bag.storage,
            "files": files,
            "reindexed": bool(bag.reindexed_files),
            "cut_short": {p.name: int(count) for p, count in bag.salvaged_files},
            "message_count": int(bag.message_count),
            "start_ns": int(bag.start_ns),
            "end_ns": int(bag.end_ns),
            "duration_ns": int(bag.duration_ns),
            "topics": {name: {"type": info.msgtype, "count": int(info.count)} for name, info in bag.topics.items()},
        }


def main(argv: Sequence[str] | None = None) -> int:
    """``bag info BAG [BAG ...]``: print each bag's summary; 2 (and one line) if one cannot be read."""
    paths = list(sys.argv[1:] if argv is None else argv)
    if not paths:
        print("usage: salience-ros bag info BAG [BAG ...]", file=sys.stderr)
        return 2
    code = 0
    for k, path in enumerate(paths):
        try:
            text = format_bag_info(bag_info(path))
        except BagError as error:
            print(f"error: {error}", file=sys.stderr)
            code = 2
            continue
        print(("\n" if k else "") + text)
    return code


if __name__ == "__main__":
    sys.exit(main())
