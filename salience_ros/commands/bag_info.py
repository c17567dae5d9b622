"""``salience-ros bag info BAG``: what a bag holds (topics, types, counts, duration, storage).

:func:`bag_info` opens any bag :mod:`salience_ros.io.bags` can read (a directory with
metadata.yaml, a single .mcap/.db3 file, or a metadata-less directory of one bag's storage
files) and returns a plain dict; :func:`format_bag_info` renders it as text.  A bag that cannot
be opened raises :class:`~salience_ros.io.bags.BagError` whose message is one line naming the bag
and the cause; :func:`main` prints that line and returns 2.
"""
from __future__ import annotations

import sys
from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path

from ..io.bags import BagError, open_bag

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


def _time(ns: int) -> str:
    stamp = datetime.fromtimestamp(ns / 1e9, tz=timezone.utc)
    return f"{stamp:%Y-%m-%d %H:%M:%S}.{ns % 1_000_000_000:09d} UTC ({ns // 1_000_000_000}.{ns % 1_000_000_000:09d})"


def format_bag_info(info: dict) -> str:
    """Multi-line text of a :func:`bag_info` dict (like ``ros2 bag info``)."""
    lines = [
        f"bag:        {info['path']}",
        f"storage:    {info['storage']} ({len(info['files'])} file{'s' if len(info['files']) != 1 else ''}: "
        f"{', '.join(info['files']) or '-'})"
        + ("  [no metadata.yaml: storage files read directly]" if info.get("reindexed") else ""),
        *[f"cut short:  {name} has no valid mcap footer (a killed recording?): {count} complete messages "
          "read up to the cut" for name, count in info.get("cut_short", {}).items()],
        f"messages:   {info['message_count']}",
        f"duration:   {info['duration_ns'] / 1e9:.3f} s",
    ]
    if info["message_count"]:
        lines += [f"start:      {_time(info['start_ns'])}", f"end:        {_time(info['end_ns'])}"]
    topics = info["topics"]
    lines.append(f"topics:     {len(topics)}")
    if topics:
        name_width = max(len(name) for name in topics)
        type_width = max(len(str(t["type"])) for t in topics.values())
        count_width = max(len(str(t["count"])) for t in topics.values())
        for name, topic in topics.items():
            lines.append(f"  {name:<{name_width}}  {str(topic['type']):<{type_width}}  "
                         f"{topic['count']:>{count_width}} messages")
    return "\n".join(lines)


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
