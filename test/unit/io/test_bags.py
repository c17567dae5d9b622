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

"""Tests of salience_ros.io.bags: real rosbag2 bags, written bags, and failures."""

from __future__ import annotations

from pathlib import Path
import random
import shutil

import pytest
from salience_ros.io.bags import (
    bag_summary,
    BagError,
    BagReader,
    jazzy_typestore,
    open_bag,
    TopicInfo,
    write_bag,
)
from support.paths import needs_shared_data, shared_data
import yaml

DATA = shared_data()
BAG_SUFFIXES = ('.mcap', '.db3')
TYPESTORE = jazzy_typestore()
STRING = 'std_msgs/msg/String'
T0 = 1_600_000_000_000_000_000


def _bag_dirs() -> list[Path]:
    if not DATA.is_dir():
        return []
    return sorted(
        {
            p.parent
            for p in DATA.rglob('*')
            if p.suffix in BAG_SUFFIXES or p.name == 'metadata.yaml'
        }
    )


def _storage_files() -> list[Path]:
    if not DATA.is_dir():
        return []
    return sorted(p for p in DATA.rglob('*') if p.suffix in BAG_SUFFIXES)


def _ids(paths: list[Path]) -> list[str]:
    return [str(p.relative_to(DATA)) for p in paths]


NO_SHARED = needs_shared_data()
BAG_DIRS = _bag_dirs() or [Path('absent')]
STORAGE_FILES = _storage_files() or [Path('absent')]


def _string(text: str) -> bytes:
    return bytes(TYPESTORE.serialize_cdr(TYPESTORE.types[STRING](data=text), STRING))


def _read_all(bag: BagReader) -> list:
    msgs = list(bag.messages())
    stamps = [m.timestamp_ns for m in msgs]
    assert stamps == sorted(stamps), 'messages not in timestamp order'
    assert all(isinstance(m.rawdata, bytes) for m in msgs)
    return msgs


# -- real bags from ../shared -------------------------------------------------------------


@NO_SHARED
@pytest.mark.parametrize('bag_dir', BAG_DIRS, ids=_ids(BAG_DIRS) if _bag_dirs() else None)
def test_shared_bag_dir_read_fully_or_refused_by_name(bag_dir: Path):
    """Every real bag directory is read completely or refused with a BagError naming it."""
    meta_file = bag_dir / 'metadata.yaml'
    try:
        bag = open_bag(bag_dir)
    except BagError as err:
        text = str(err)
        assert str(bag_dir) in text and '\n' not in text
        assert err.bag == str(bag_dir)
        return
    with bag:
        msgs = _read_all(bag)
        assert meta_file.is_file()
        meta = yaml.safe_load(meta_file.read_text())['rosbag2_bagfile_information']
        assert len(msgs) == meta['message_count'] == bag.message_count
        per_topic = {
            t['topic_metadata']['name']: t['message_count']
            for t in meta['topics_with_message_count']
        }
        read_counts = {t: 0 for t in per_topic}
        for m in msgs:
            read_counts[m.topic] += 1
        assert read_counts == per_topic
        assert {t: i.count for t, i in bag.topics.items()} == per_topic
        if msgs:
            assert bag.start_ns == msgs[0].timestamp_ns
            assert bag.duration_ns == msgs[-1].timestamp_ns - msgs[0].timestamp_ns
        assert bag.storage == meta['storage_identifier']


@NO_SHARED
@pytest.mark.parametrize(
    'storage_file', STORAGE_FILES, ids=_ids(STORAGE_FILES) if _storage_files() else None
)
def test_shared_storage_file_opened_directly(storage_file: Path):
    """A single .mcap/.db3 file (no metadata.yaml needed) reads all its indexed messages."""
    try:
        bag = open_bag(storage_file)
    except BagError as err:
        assert str(storage_file) in str(err)
        assert 'serialization format' in str(err)  # the only expected refusal
        return
    with bag:
        msgs = _read_all(bag)
        assert len(msgs) == bag.message_count == sum(i.count for i in bag.topics.values())


@NO_SHARED
@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_shared_known_cases(storage: str):
    root = DATA / 'rosbag2'
    # metadata v4 whose QoS text differs from the storage's: rosbags alone yields nothing
    with open_bag(root / f'rosbag2_py/test/resources/{storage}/talker') as bag:
        assert len(list(bag.messages())) == 20
        assert bag.topics['/topic'] == TopicInfo('std_msgs/msg/String', 10)
    # split bag: 5 files merged in time order
    with open_bag(root / f'rosbag2_py/test/resources/{storage}/wbag') as bag:
        assert len(list(bag.messages())) == 6074
    with pytest.raises(
        BagError,
        match=r"wrong_rmw_test'.*unsupported serialization format "
        r'wrong_format',
    ):
        open_bag(root / f'rosbag2_tests/resources/{storage}/wrong_rmw_test')
    with pytest.raises(BagError, match=r"multiple_files'.*missing metadata.yaml"):
        open_bag(root / f'rosbag2_py/test/resources/{storage}/reindex_test_bags/multiple_files')
    with open_bag(root / 'ros2bag/test/resources/empty_bag') as bag:
        assert bag.message_count == 0 and list(bag.messages()) == [] and bag.duration_ns == 0
    # a topic filter and a start offset
    with open_bag(root / f'rosbag2_transport/test/resources/{storage}/test_bag_for_seek') as bag:
        stamps = [m.timestamp_ns for m in bag.messages()]
        later = [m.timestamp_ns for m in bag.messages(start_offset_ns=stamps[2] - stamps[0])]
        assert later == stamps[2:]
        (topic,) = bag.topics
        assert len(list(bag.messages([topic]))) == 5


@NO_SHARED
@pytest.mark.parametrize('name', ['test_bag_mcap', 'test_bag_sqlite3'])
def test_shared_malformed_image_bags_read_raw(name: str):
    """Broken Image payloads are not this layer's concern: raw bytes come out unchanged."""
    with open_bag(DATA / 'malformed_bags' / name) as bag:
        msgs = _read_all(bag)
        assert len(msgs) == bag.message_count == 188
        assert any(m.msgtype == 'sensor_msgs/msg/Image' for m in msgs)


# -- written bags -------------------------------------------------------------------------


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_write_and_read_back(tmp_path: Path, storage: str):
    msgs = [('/a' if i % 3 else '/b', STRING, T0 + i * 1000, _string(f'm{i}')) for i in range(30)]
    path = write_bag(tmp_path / 'bag', msgs, storage=storage)
    with open_bag(path) as bag:
        assert bag.storage == storage
        assert bag.topics == {'/a': TopicInfo(STRING, 20), '/b': TopicInfo(STRING, 10)}
        assert bag.start_ns == T0 and bag.duration_ns == 29 * 1000
        assert [tuple(m) for m in bag.messages()] == msgs
        assert [m.rawdata for m in bag.messages(['/b'])] == [m[3] for m in msgs if m[0] == '/b']
        assert [tuple(m) for m in bag.messages(start_offset_ns=25_000)] == msgs[25:]
        with pytest.raises(BagError, match='not in bag: /nope'):
            bag.messages(['/nope'])
        with pytest.raises(BagError, match='start offset'):
            bag.messages(start_offset_ns=-1)
    with pytest.raises(BagError, match='closed'):
        bag.messages()


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_split_bag_is_merged_in_timestamp_order(tmp_path: Path, storage: str):
    """Two files with interleaved timestamps in one bag come out globally sorted."""
    suffix = '.mcap' if storage == 'mcap' else '.db3'
    evens = [('/a', STRING, T0 + 2 * i, _string(f'e{i}')) for i in range(10)]
    odds = [('/a', STRING, T0 + 2 * i + 1, _string(f'o{i}')) for i in range(10)]
    parts = [
        write_bag(tmp_path / f'part{k}', m, storage=storage) for k, m in enumerate((evens, odds))
    ]
    split = tmp_path / 'split'
    split.mkdir()
    meta = yaml.safe_load((parts[0] / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    files = []
    for k, part in enumerate(parts):
        dst = split / f'split_{k}{suffix}'
        shutil.copy(part / f'part{k}{suffix}', dst)
        files.append(dst.name)
    info['relative_file_paths'] = files
    info['message_count'] = 20
    info['duration'] = {'nanoseconds': 19}
    info['topics_with_message_count'][0]['message_count'] = 20
    info['files'] = [
        {
            'path': f,
            'starting_time': {'nanoseconds_since_epoch': T0 + k},
            'duration': {'nanoseconds': 18},
            'message_count': 10,
        }
        for k, f in enumerate(files)
    ]
    (split / 'metadata.yaml').write_text(yaml.safe_dump(meta))
    with open_bag(split) as bag:
        msgs = [tuple(m) for m in bag.messages()]
    assert msgs == sorted(evens + odds, key=lambda m: m[2])


def test_bag_errors_are_one_line_and_name_the_bag(tmp_path: Path):
    good = write_bag(tmp_path / 'good', [('/a', STRING, T0, _string('x'))] * 1)
    cases: dict[str, Path] = {}
    cases['no such file'] = tmp_path / 'missing'
    (tmp_path / 'empty_dir').mkdir()
    cases['missing metadata.yaml'] = tmp_path / 'empty_dir'
    (tmp_path / 'notes.txt').write_text('hi')
    cases['unsupported storage file type'] = tmp_path / 'notes.txt'
    truncated = tmp_path / 'truncated'
    shutil.copytree(good, truncated)
    (truncated / 'good.mcap').write_bytes((good / 'good.mcap').read_bytes()[:100])
    cases['unreadable storage'] = truncated
    garbage = tmp_path / 'garbage.db3'
    garbage.write_bytes(b'not a database' * 100)
    cases['unreadable'] = garbage
    badyaml = tmp_path / 'badyaml'
    badyaml.mkdir()
    (badyaml / 'metadata.yaml').write_text('rosbag2_bagfile_information: [')
    cases['YAML'] = badyaml
    lost = tmp_path / 'lost'
    shutil.copytree(good, lost)
    (lost / 'good.mcap').unlink()
    cases['missing'] = lost
    for cause, path in cases.items():
        with pytest.raises(BagError) as info:
            open_bag(path)
        text = str(info.value)
        assert text.startswith(f"bag '{path}': "), text
        assert cause in text, text
        assert '\n' not in text
        assert isinstance(info.value, ValueError)


def test_write_bag_refuses_existing_path_and_bad_storage(tmp_path: Path):
    msgs = [('/a', STRING, T0, _string('x'))]
    write_bag(tmp_path / 'b', msgs)
    with pytest.raises(BagError, match='already exists'):
        write_bag(tmp_path / 'b', msgs)
    with pytest.raises(BagError, match='unsupported storage'):
        write_bag(tmp_path / 'c', msgs, storage='rosbag1')
    with pytest.raises(BagError, match='unknown to the typestore'):
        write_bag(tmp_path / 'd', [('/a', 'nope_msgs/msg/Nope', T0, b'')])


def _chunked_bag(path: Path, count: int = 240, first: int = 0) -> tuple[Path, list]:
    """Return a bag of 16 kB strings, large enough for the mcap writer to close several chunks."""
    msgs = [
        (
            '/a' if i % 4 else '/b',
            STRING,
            T0 + (first + i) * 1000,
            _string(f'{first + i:05d}' + 'x' * 16000),
        )
        for i in range(count)
    ]
    bag = write_bag(path, msgs)
    return next(bag.glob('*.mcap')), msgs


def test_an_mcap_cut_short_is_read_up_to_the_cut_with_recover(tmp_path: Path):
    storage, msgs = _chunked_bag(tmp_path / 'whole')
    data = storage.read_bytes()
    read = []
    for fraction in (0.35, 0.7, 0.95):
        cut = tmp_path / f'cut{fraction}'
        cut.mkdir()
        (cut / storage.name).write_bytes(data[: int(len(data) * fraction)])
        with pytest.raises(BagError, match='no valid footer'):
            open_bag(cut / storage.name)  # refused without recover, saying what can be done
        with open_bag(cut / storage.name, recover=True) as bag:
            assert [p.name for p, _ in bag.salvaged_files] == [storage.name]
            assert bag.storage == 'mcap' and bag.message_count == bag.salvaged_files[0][1]
            got = []
            with pytest.raises(
                BagError, match=f'{storage.name} was cut short.*recorded after them is lost'
            ):
                for message in bag.messages():
                    got.append(tuple(message))
        assert 0 < len(got) < len(msgs) and got == msgs[: len(got)]  # a prefix, bytes intact
        assert len(got) == bag.message_count
        from salience_ros.reporting.tables import format_bag_info

        info = bag_summary(cut)
        assert info['cut_short'] == {storage.name: len(got)} and info['message_count'] == len(got)
        assert f'{len(got)} complete messages read up to the cut' in format_bag_info(info)
        assert sum(info.count for info in bag.topics.values()) == len(got)
        read.append(len(got))
    assert read == sorted(read) and read[0] < read[-1]  # a later cut keeps more
    stub = tmp_path / 'stub'
    stub.mkdir()
    (stub / storage.name).write_bytes(data[:200])
    with pytest.raises(BagError, match='before its first complete message: nothing to recover'):
        open_bag(stub / storage.name, recover=True)


def test_a_killed_split_recording_without_metadata_is_recovered_part_by_part(tmp_path: Path):
    # What a killed `ros2 bag record --max-bag-size` leaves: no metadata.yaml, the last part cut.
    first, early = _chunked_bag(tmp_path / 'p0', count=240)
    second, late = _chunked_bag(tmp_path / 'p1', count=240, first=240)
    killed = tmp_path / 'killed'
    killed.mkdir()
    shutil.copy(first, killed / 'run_0.mcap')
    data = second.read_bytes()
    (killed / 'run_1.mcap').write_bytes(data[: len(data) // 2])
    with pytest.raises(BagError, match='run_1.mcap: unreadable storage: truncated'):
        open_bag(killed, reindex=True)
    with open_bag(killed, reindex=True, recover=True) as bag:
        assert [p.name for p in bag.reindexed_files] == ['run_0.mcap', 'run_1.mcap']
        assert [p.name for p, _ in bag.salvaged_files] == ['run_1.mcap']
        got = []
        with pytest.raises(BagError, match='run_1.mcap was cut short'):
            for message in bag.messages():
                got.append(tuple(message))
    assert got[:240] == early and 0 < len(got) - 240 < 240 and got[240:] == late[: len(got) - 240]


def test_a_cut_short_bag_with_per_message_compression_is_decompressed(tmp_path: Path):
    # metadata.yaml (written at the start here) says each payload is zstd-compressed.
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.writer import CompressionFormat, CompressionMode

    noise = random.Random(3)  # incompressible text, so the writer closes several chunks
    payloads = [_string(f'{i:05d}' + noise.randbytes(8000).hex()) for i in range(240)]
    writer = Writer(tmp_path / 'zbag', version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
    with writer:
        connection = writer.add_connection('/a', STRING, typestore=TYPESTORE)
        for i, payload in enumerate(payloads):
            writer.write(connection, T0 + i, payload)
    storage = tmp_path / 'zbag' / 'zbag.mcap'
    data = storage.read_bytes()
    storage.write_bytes(data[: int(len(data) * 0.6)])
    with open_bag(tmp_path / 'zbag', recover=True) as bag:
        got = []
        with pytest.raises(BagError, match='cut short'):
            for message in bag.messages():
                got.append(message.rawdata)
    assert 0 < len(got) < len(payloads) and got == payloads[: len(got)]
