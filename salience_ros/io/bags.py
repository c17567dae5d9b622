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
Read and write rosbag2 bags (``.mcap`` and sqlite3 ``.db3``) as raw CDR bytes.

Over 600 lines on purpose: one reader for every bag layout (metadata or not, split, cut short),
whose recovery and reindexing paths share the reader's state; the writer is a short tail.

Built on :mod:`rosbags` (``rosbags.rosbag2.Reader`` / ``Writer``); messages are
never deserialized: what is yielded is exactly the serialized CDR payload that
was recorded, ready for ``publisher.publish(raw_bytes)``.

All times are integer **nanoseconds**: ``timestamp_ns`` is the rosbag2 record
(receive) time, nanoseconds since the Unix epoch; durations and offsets are
nanosecond counts.

Accepted bag paths:

* a rosbag2 directory with ``metadata.yaml`` (single file or split into
  several ``*_N.mcap`` / ``*_N.db3`` files; message- or file-compressed with
  zstd), or
* a single ``.mcap`` or ``.db3`` storage file, or
* with ``reindex=True``: a directory *without* ``metadata.yaml`` holding one
  storage file or the parts ``<name>_0``, ``<name>_1``, ... of one split bag
  (what ``ros2 bag reindex`` would index).  Their storage files carry
  everything replay needs (topics, types, serialization format, QoS, the
  messages): they are read directly, parts merged by timestamp.  A directory
  with storage files of different names or of both storages is refused (they
  are separate bags: open each file).

With ``recover=True``, an ``.mcap`` file cut short (no valid footer: a recording
that was killed, or ran out of disk) is read from its start up to the first record
that is cut off or fails its CRC, and :meth:`BagReader.messages` raises
:class:`BagError` after the last complete message, so a replay publishes everything
that survived and then reports the damage.

Every failure is reported as :class:`BagError`, whose message is one line
naming the bag and the cause.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from contextlib import suppress
import heapq
from pathlib import Path
import re
from typing import Any, NamedTuple

__all__ = [
    'BagError',
    'BagMessage',
    'BagReader',
    'TopicInfo',
    'open_bag',
    'write_bag',
]


class BagError(ValueError):
    """
    A bag cannot be opened, read or written.

    ``str(err)`` is a single line: ``bag '<path>': <cause>``.
    """

    def __init__(self, bag: str | Path, cause: str) -> None:
        self.bag = str(bag)
        self.cause = ' '.join(str(cause).split())  # one line
        super().__init__(f'bag {self.bag!r}: {self.cause}')


class TopicInfo(NamedTuple):
    """Per-topic summary: message type (``pkg/msg/Name``) and message count."""

    msgtype: str
    count: int


class BagMessage(NamedTuple):
    """
    One recorded message.

    :ivar topic: topic name as recorded.
    :ivar msgtype: ``pkg/msg/Name``.
    :ivar timestamp_ns: record time, ns since the Unix epoch.
    :ivar rawdata: serialized CDR payload (with its 4-byte encapsulation header).
    """

    topic: str
    msgtype: str
    timestamp_ns: int
    rawdata: bytes


_STORAGE_BY_SUFFIX = {'.mcap': 'mcap', '.db3': 'sqlite3'}


def _describe(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    # rosbags messages end with a full stop; keep ours uniform
    return text.rstrip('.')


def _cut_short(exc: BaseException) -> bool:
    """Return whether rosbags refused an mcap file for its missing or damaged footer."""
    text = _describe(exc)
    return 'File end magic is invalid' in text or 'Invalid MCAP footer' in text


def _classify_open_error(exc: BaseException) -> str:
    text = _describe(exc)
    found = re.search(r'Serialization format \{?([^}]*)\}? is not supported', text)
    if found:
        fmt = found.group(1).replace("'", '')
        return f'unsupported serialization format {fmt} (only cdr can be replayed)'
    if _cut_short(exc):
        return (
            'unreadable storage: truncated or damaged mcap file, no valid footer at its end (e.g. '
            'a recording '
            'that was cut short); open it with recover=True (as the replay node does) to read it '
            'up to the cut'
        )
    if 'Storage plugin' in text:
        return f'unsupported storage: {text}'
    if 'not supported' in text or 'missing' in text or 'metadata' in text:
        return text
    return f'unreadable storage: {text}'


class BagReader:
    """
    Reader of one rosbag2 bag, yielding raw serialized messages.

    Use as a context manager (or call :meth:`close`)::

        with BagReader('run1') as bag:
            print(bag.storage, bag.message_count, bag.duration_ns)
            for topic, msgtype, t_ns, raw in bag.messages(['/camera/image_raw']):
                ...

    :param path: bag directory (with ``metadata.yaml``) or ``.mcap``/``.db3`` file.
    :raises BagError: missing path or ``metadata.yaml``, unsupported storage,
        version, compression or serialization format, unreadable storage.

    Attributes (valid while open):

    * ``path``: :class:`~pathlib.Path` of the bag.
    * ``storage``: ``'mcap'`` or ``'sqlite3'``.
    * ``topics``: ``{topic: TopicInfo(msgtype, count)}`` (counts from the
      bag's metadata / index).
    * ``message_count``: total message count from the metadata.
    * ``start_ns``: timestamp of the first message (ns since epoch; 0 if empty):
      the earliest of the storage files' own index and ``metadata.yaml``'s
      ``starting_time`` (each alone is wrong in some real bags).
    * ``end_ns``: timestamp of the last message (0 if empty), from the storage
      files' index.
    * ``duration_ns``: ``end_ns - start_ns`` (ns; 0 if empty or one message).
    """

    def __init__(self, path: str | Path, *, reindex: bool = False, recover: bool = False) -> None:
        self.path = Path(path)
        self._reader: Any = None
        self._reindex = reindex
        self._recover = recover
        #: storage files read directly because ``metadata.yaml`` is missing (else empty)
        self.reindexed_files: list[Path] = []
        #: mcap files cut short, read up to their damage: ``(file, complete messages)``
        self.salvaged_files: list[tuple[Path, int]] = []
        self._open()

    # -- opening -------------------------------------------------------------
    def _fail(self, cause: str) -> BagError:
        return BagError(self.path, cause)

    def _open(self) -> None:
        from rosbags.rosbag2 import Reader

        path = self.path
        if not path.exists():
            raise self._fail('no such file or directory')
        if path.is_dir():
            if not (path / 'metadata.yaml').is_file():
                if self._reindex:
                    self._open_without_metadata()
                    return
                raise self._fail(
                    'missing metadata.yaml (not a rosbag2 directory, or it needs '
                    "'ros2 bag reindex'); a single .mcap/.db3 file can be opened directly"
                )
        elif path.suffix not in _STORAGE_BY_SUFFIX:
            raise self._fail(
                f'unsupported storage file type {path.suffix or "(no suffix)"!r}; '
                'expected a bag directory, .mcap or .db3'
            )
        try:
            reader = Reader(path)
            reader.open()
        except PermissionError as exc:
            raise self._fail(f'permission denied: {exc.filename or exc}') from None
        except Exception as exc:  # rosbags, apsw, yaml, zstd and OS errors
            if self._recover and _cut_short(exc):
                # a recording cut short: read its storage file(s) from the start
                self._open_parts(
                    self._split_parts() if path.is_dir() else [path],
                    compression_mode=self._metadata_compression_mode(),
                )
                return
            raise self._fail(_classify_open_error(exc)) from None
        self._reader = reader
        self._inspect_or_fail()

    def _inspect_or_fail(self) -> None:
        try:
            self._inspect()
        except BagError:
            self.close()
            raise
        except Exception as exc:  # e.g. a damaged metadata.yaml with a null message count
            self.close()
            raise self._fail(f'invalid bag metadata or index: {_describe(exc)}') from None
        except BaseException:
            self.close()
            raise

    def _split_parts(self) -> list[Path]:
        """Return the storage files of a metadata-less directory, in split order, or BagError."""
        files = sorted(
            p for p in self.path.iterdir() if p.is_file() and p.suffix in _STORAGE_BY_SUFFIX
        )
        if not files:
            raise self._fail(
                'missing metadata.yaml and no .mcap/.db3 storage file in the '
                'directory (not a rosbag2 bag)'
            )
        suffixes = sorted({p.suffix for p in files})
        if len(suffixes) > 1:
            raise self._fail(
                f'missing metadata.yaml and the directory holds both {" and ".join(suffixes)} '
                f'files ({", ".join(p.name for p in files)}): separate bags, not one; '
                'open each storage file directly'
            )
        if len(files) == 1:
            return files
        parts = [re.fullmatch(r'(.*)_(\d+)', p.stem) for p in files]
        prefixes = {m.group(1) if m else p.stem for m, p in zip(parts, files)}
        if not all(parts) or len(prefixes) > 1:
            raise self._fail(
                f'missing metadata.yaml and its {len(files)} storage files '
                f'({", ".join(p.name for p in files)}) are not the parts <name>_N of one '
                'split bag: separate bags; open each storage file directly'
            )
        indices = [int(m.group(2)) for m in parts if m]
        if len(set(indices)) != len(indices):
            raise self._fail(
                'missing metadata.yaml and split part numbers repeat: '
                f'{", ".join(p.name for p in files)}'
            )
        return [p for _, p in sorted(zip(indices, files))]

    def _open_without_metadata(self) -> None:
        parts = self._split_parts()
        self._open_parts(parts)
        self.reindexed_files = parts

    def _metadata_compression_mode(self) -> str | None:
        """``compression_mode`` of the bag's metadata.yaml, if it has a readable one."""
        try:
            import yaml

            text = (self.path / 'metadata.yaml').read_text()
            return (
                yaml.safe_load(text)['rosbag2_bagfile_information'].get('compression_mode') or None
            )
        except Exception:  # no metadata.yaml (a single file, a killed recording), or a damaged one
            return None

    def _open_parts(self, parts: list[Path], *, compression_mode: str | None = None) -> None:
        from rosbags.rosbag2 import Reader

        readers = []
        try:
            for part in parts:
                try:
                    reader = Reader(part)
                    reader.open()
                except PermissionError:
                    raise self._fail(f'{part.name}: permission denied') from None
                except Exception as exc:
                    if not (self._recover and _cut_short(exc)):
                        raise self._fail(f'{part.name}: {_classify_open_error(exc)}') from None
                    reader = _SalvagedMcap(part, self._fail)
                    self.salvaged_files.append((part, reader.message_count))
                readers.append(reader)
            self._reader = _PartSet(readers, compression_mode=compression_mode)
            self._inspect_or_fail()
        except BaseException:
            for reader in readers:
                with suppress(Exception):
                    reader.close()
            self._reader = None
            raise

    def _inspect(self) -> None:
        reader = self._reader
        inner = reader.storage
        if hasattr(inner, 'storages'):  # directory with metadata.yaml
            subs = list(inner.storages)
        else:
            subs = [inner]
        names = {'McapReader': 'mcap', 'Sqlite3Reader': 'sqlite3', '_SalvagedMcap': 'mcap'}
        kinds = {names.get(type(s).__name__, type(s).__name__) for s in subs}
        if not kinds:
            kinds = {_STORAGE_BY_SUFFIX.get(self.path.suffix, 'unknown')}
        self.storage = sorted(kinds)[0]
        self._subs = subs
        self._decompress = reader.compression_mode == 'message'

        formats = {
            getattr(c.ext, 'serialization_format', 'cdr') for s in subs for c in s.connections
        } | {getattr(c.ext, 'serialization_format', 'cdr') for c in reader.connections}
        if formats - {'cdr'}:
            raise self._fail(
                f'unsupported serialization format {", ".join(sorted(formats - {"cdr"}))} '
                '(only cdr can be replayed)'
            )

        topics: dict[str, TopicInfo] = {}
        for name, info in reader.topics.items():
            if info.msgtype is None:
                types = sorted({c.msgtype for c in info.connections})
                raise self._fail(f'topic {name} has several types: {", ".join(types)}')
            topics[name] = TopicInfo(info.msgtype, int(info.msgcount))
        self.topics: dict[str, TopicInfo] = dict(sorted(topics.items()))
        self.message_count: int = int(reader.message_count)
        # Real bags disagree: a metadata.yaml may carry a stale starting_time and
        # duration, and an MCAP summary written by old rosbag2 misses a first
        # message stamped 0.  Use the storage files' own index (end exclusive),
        # with the start widened to metadata.yaml's starting_time if earlier.
        spans = [
            (int(s.metadata.start_time), int(s.metadata.end_time))
            for s in subs
            if getattr(s, 'metadata', None) and s.metadata.message_count
        ]
        if not spans and self.message_count:
            spans = [(int(reader.start_time), int(reader.end_time))]
        if spans:
            self.start_ns: int = min(a for a, _ in spans)
            if self.message_count and reader.storage is not subs[0]:
                self.start_ns = min(self.start_ns, int(reader.start_time))
            self.end_ns: int = max(self.start_ns, max(b for _, b in spans) - 1)
        else:
            self.start_ns = 0
            self.end_ns = 0
        self.duration_ns: int = self.end_ns - self.start_ns

    # -- reading -------------------------------------------------------------
    def messages(
        self, topics: Iterable[str] | None = None, start_offset_ns: int = 0
    ) -> Iterator[BagMessage]:
        """
        Yield ``(topic, msgtype, timestamp_ns, rawdata)`` in timestamp order.

        Split bags are merged by timestamp across their files (ties keep file
        order).  Messages are matched to topics by name and type only, so a
        ``metadata.yaml`` whose QoS text differs from the storage's (common in
        bags from older ROS releases) still yields every message.

        :param topics: topic names to read; ``None`` or empty means all.
        :param start_offset_ns: skip messages earlier than
            ``start_ns + start_offset_ns`` (ns, >= 0).
        :raises BagError: unknown topic, negative offset, closed bag, or a
            storage error while reading.
        """
        if self._reader is None:
            raise self._fail('bag is closed')
        if start_offset_ns < 0:
            raise self._fail(f'start offset must be >= 0 ns, got {start_offset_ns}')
        wanted: set[str] | None = None
        if topics:
            wanted = set(topics)
            unknown = sorted(wanted - set(self.topics))
            if unknown:
                raise self._fail(
                    f'topic(s) not in bag: {", ".join(unknown)} '
                    f'(bag has: {", ".join(self.topics) or "none"})'
                )
        start = self.start_ns + int(start_offset_ns) if start_offset_ns else None
        return self._iterate(wanted, start)

    def _iter_storage(
        self, sub: Any, wanted: set[str] | None, start: int | None
    ) -> Iterator[BagMessage]:
        conns = [
            c
            for c in sub.connections
            if c.topic in self.topics and (wanted is None or c.topic in wanted)
        ]
        if not conns:
            return
        decompress = None
        if self._decompress:
            import sys

            if sys.version_info >= (3, 14):  # pragma: no cover
                from compression import zstd
            else:
                from backports import zstd
            decompress = zstd.decompress
        for conn, timestamp, data in sub.messages(conns, start, None):
            raw = decompress(data) if decompress else data
            yield BagMessage(conn.topic, conn.msgtype, int(timestamp), bytes(raw))

    def _iterate(self, wanted: set[str] | None, start: int | None) -> Iterator[BagMessage]:
        streams = [self._iter_storage(s, wanted, start) for s in self._subs]
        merged = (
            streams[0]
            if len(streams) == 1
            else heapq.merge(*streams, key=lambda m: m.timestamp_ns)
        )
        try:
            yield from merged
        except BagError:
            raise
        except Exception as exc:
            raise self._fail(f'error while reading messages: {_describe(exc)}') from None

    # -- lifetime ------------------------------------------------------------
    def close(self) -> None:
        """Close the underlying storage files (idempotent)."""
        reader, self._reader = self._reader, None
        if reader is not None:
            with suppress(Exception):
                reader.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        if self._reader is None:
            return f'BagReader({str(self.path)!r}, closed)'
        return (
            f'BagReader({str(self.path)!r}, storage={self.storage}, '
            f'messages={self.message_count}, duration_ns={self.duration_ns})'
        )


class _SalvagedConnection(NamedTuple):
    topic: str
    msgtype: str
    msgcount: int
    ext: Any


class _SalvagedMcap:
    """
    The complete records of an mcap file cut short, shaped like a rosbags storage reader.

    Read with the mcap library's stream reader, from the start up to the first record
    that is cut off or fails its CRC (twice: once here to count, once to replay), so
    messages come in file (recording) order. Unless the data section ended properly
    (``complete``: only the summary or footer is damaged), ``messages`` raises BagError
    after the last complete message: the rest of the recording is lost.
    """

    def __init__(self, path: Path, fail) -> None:
        self.path = path
        self._fail = fail
        self.storage = self
        schemas: dict[int, str] = {}
        channels: dict[int, tuple[str, str, str]] = {}
        counts: dict[int, int] = {}
        first = last = None
        from mcap.records import Channel, DataEnd, Message, Schema

        #: whether the data section ended properly (only the summary or footer is damaged)
        self.complete = False
        for record in self._records():
            if isinstance(record, DataEnd):
                self.complete = True
            elif isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                channels[record.id] = (
                    record.topic,
                    schemas.get(record.schema_id, ''),
                    record.message_encoding,
                )
            elif isinstance(record, Message) and record.channel_id in channels:
                counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                first = record.log_time if first is None else min(first, record.log_time)
                last = record.log_time if last is None else max(last, record.log_time)
        self.message_count = sum(counts.values())
        if not self.message_count:
            raise fail(
                f'{path.name}: cut short (no valid mcap footer) before its first complete '
                'message: '
                'nothing to recover'
            )
        self._by_channel = {
            channel: _SalvagedConnection(
                topic, msgtype, counts.get(channel, 0), _Encoding(encoding)
            )
            for channel, (topic, msgtype, encoding) in channels.items()
        }
        self.connections = [c for c in self._by_channel.values() if c.msgcount]
        self.start_time, self.end_time = int(first), int(last) + 1
        self.metadata = _Span(self.start_time, self.end_time, self.message_count)

    def _records(self) -> Iterator[Any]:
        from mcap.stream_reader import StreamReader

        with open(self.path, 'rb') as stream:
            reader = StreamReader(stream, skip_magic=False, emit_chunks=False, validate_crcs=True)
            try:
                yield from reader.records
            except (
                Exception
            ):  # the cut (EndOfFile, a short struct, a CRC or zstd error): stop there
                return

    def messages(self, connections: list, start: int | None, stop: int | None) -> Iterator[tuple]:
        from mcap.records import Message

        wanted = {channel: c for channel, c in self._by_channel.items() if c in connections}
        read = 0
        for record in self._records():
            if isinstance(record, Message) and record.channel_id in wanted:
                read += 1
                if start is None or record.log_time >= start:
                    yield wanted[record.channel_id], record.log_time, record.data
        if not self.complete:
            raise self._fail(
                f'{self.path.name} was cut short (no valid mcap footer, e.g. a recording that was '
                f'killed): read up to the cut, {read} complete messages of its topics; anything '
                'recorded after them is lost'
            )

    def close(self) -> None:
        pass


class _Encoding(NamedTuple):
    serialization_format: str


class _Span(NamedTuple):
    start_time: int
    end_time: int
    message_count: int


class _Topic(NamedTuple):
    msgtype: str | None
    msgcount: int
    connections: list


class _PartSet:
    """The parts of a metadata-less split bag, shaped like a rosbags ``Reader``."""

    def __init__(self, readers: list, *, compression_mode: str | None = None) -> None:
        self.compression_mode = compression_mode  # 'message': each payload zstd-compressed
        self._readers = readers
        self.storage = self  # ``storages`` below, like rosbags' directory reader
        self.storages = [r.storage for r in readers]
        self.connections = [c for r in readers for c in r.connections]
        self.message_count = sum(int(r.message_count) for r in readers)
        counted = [r for r in readers if r.message_count]
        self.start_time = min((int(r.start_time) for r in counted), default=0)
        self.end_time = max((int(r.end_time) for r in counted), default=0)

    @property
    def topics(self) -> dict[str, _Topic]:
        merged: dict[str, list] = {}
        for conn in self.connections:
            merged.setdefault(conn.topic, []).append(conn)
        result = {}
        for topic, conns in merged.items():
            types = {c.msgtype for c in conns}
            result[topic] = _Topic(
                types.pop() if len(types) == 1 else None,
                sum(int(c.msgcount) for c in conns),
                conns,
            )
        return result

    def close(self) -> None:
        for reader in self._readers:
            with suppress(Exception):
                reader.close()


def open_bag(path: str | Path, *, reindex: bool = False, recover: bool = False) -> BagReader:
    """
    Open a bag for reading; the result is also a context manager.

    :param path: bag directory (with ``metadata.yaml``) or ``.mcap``/``.db3`` file.
    :param reindex: also read a directory without ``metadata.yaml`` from its
        storage files (one file, or the parts of one split bag).
    :param recover: read an mcap file cut short up to its damage (see the module).
    :raises BagError: see :class:`BagReader`.
    """
    return BagReader(path, reindex=reindex, recover=recover)


def bag_summary(path) -> dict:
    """
    Summary of the bag at ``path``.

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
            files = sorted(p.name for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
        else:
            files = [path.name]
        return {
            'path': str(path),
            'storage': bag.storage,
            'files': files,
            'reindexed': bool(bag.reindexed_files),
            'cut_short': {p.name: int(count) for p, count in bag.salvaged_files},
            'message_count': int(bag.message_count),
            'start_ns': int(bag.start_ns),
            'end_ns': int(bag.end_ns),
            'duration_ns': int(bag.duration_ns),
            'topics': {
                name: {'type': info.msgtype, 'count': int(info.count)}
                for name, info in bag.topics.items()
            },
        }


def jazzy_typestore() -> Any:
    """
    Return the ROS 2 Jazzy message type store of rosbags.

    CDR (de)serialisation, no ROS needed.
    """
    from rosbags.typesys import get_typestore, Stores

    return get_typestore(Stores.ROS2_JAZZY)


def write_bag(
    path: str | Path,
    messages: Iterable[tuple[str, str, int, bytes]],
    *,
    storage: str = 'mcap',
    typestore: Any = None,
    version: int = 9,
) -> Path:
    """
    Write raw serialized messages to a new rosbag2 bag directory.

    :param path: bag directory to create (must not exist).
    :param messages: ``(topic, msgtype, timestamp_ns, rawdata)`` tuples;
        ``timestamp_ns`` in ns since the epoch, ``rawdata`` serialized CDR
        (e.g. from ``typestore.serialize_cdr(msg, msgtype)``).  Written as
        given; pass them in timestamp order.
    :param storage: ``'mcap'`` (default) or ``'sqlite3'`` (``.db3``).
    :param typestore: rosbags typestore used for the message definitions
        stored in the bag (default: ROS 2 Jazzy types).
    :param version: rosbag2 metadata version, 8 or 9.
    :returns: the bag directory path.
    :raises BagError: path exists, unknown storage or message type, write error.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    path = Path(path)
    plugins = {
        'mcap': StoragePlugin.MCAP,
        'sqlite3': StoragePlugin.SQLITE3,
        'db3': StoragePlugin.SQLITE3,
    }
    if storage not in plugins:
        raise BagError(path, f'unsupported storage {storage!r} (use mcap or sqlite3)')
    if path.exists():
        raise BagError(path, 'already exists, not overwriting')
    store = typestore if typestore is not None else jazzy_typestore()
    try:
        with Writer(path, version=version, storage_plugin=plugins[storage]) as writer:
            conns: dict[tuple[str, str], Any] = {}
            for topic, msgtype, timestamp_ns, rawdata in messages:
                key = (topic, msgtype)
                conn = conns.get(key)
                if conn is None:
                    if msgtype not in store.types:
                        raise BagError(path, f'message type {msgtype} unknown to the typestore')
                    conn = writer.add_connection(topic, msgtype, typestore=store)
                    conns[key] = conn
                writer.write(conn, int(timestamp_ns), rawdata)
    except BagError:
        raise
    except Exception as exc:
        raise BagError(path, f'cannot write bag: {_describe(exc)}') from None
    return path
