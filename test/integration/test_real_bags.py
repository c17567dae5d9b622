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
Every real rosbag2 test bag of ../shared replayed through the replay node, or refused by name.

The replay node is a real child process (``ros_env``: own ROS_DOMAIN_ID, the project's localhost
Fast DDS profile); this test process subscribes (raw bytes) to every topic it can publish,
remapped under ``/bagtest`` so the bags' ``/rosout`` and ``/parameter_events`` never mix with the
live ones.  For each bag one of two things must happen:

* replayed: the node exits 0 and every message of every publishable topic arrives, in the bag's
  order per topic, byte-identical (DDS pads payloads to 4 bytes).  Topics whose message type is
  not installed here (test_msgs, example_interfaces, rosbag2_interfaces) cannot be published:
  the node logs ``skipping <topic>`` for each and this test checks that all the *other* topics
  are delivered in full;
* refused: exit code 2, no traceback, within the timeout, and exactly one ``[ERROR]`` line that
  names the bag and the cause (unsupported serialization format ``wrong_format``; no topic
  publishable here; a directory without metadata.yaml whose files are separate bags).

Directories without metadata.yaml are read from their storage files (``reindex``): the split
parts ``multiple_files_0..2`` are replayed as one bag.  ``rosbag2_cpp/.../bags`` holds four
unrelated single-file bags: the directory is refused and each file is replayed on its own.

The expected messages come from :mod:`salience_ros.io.bags` (``test_bags.py`` checks the reader
against each bag's metadata.yaml).
"""

from __future__ import annotations

from pathlib import Path
import re
import sys

import pytest
from salience_ros.io.bags import BagError, open_bag
from salience_ros.nodes.replay_node import import_message_class, ReplayError
from support.paths import needs_shared_data, REPO_ROOT, shared_data
from support.ros import dds_padded, error_lines, RawCollector

ROSBAG2 = shared_data('rosbag2')
SUFFIXES = ('.mcap', '.db3')
NAMESPACE = '/bagtest'
#: ``salience-ros replay``: its options become the replay node's parameters
REPLAY = [sys.executable, '-m', 'salience_ros.cli', 'replay']


def _bags() -> list[Path]:
    """
    Return every bag directory, and the storage files of metadata-less directories.

    Those are refused.
    """
    if not ROSBAG2.is_dir():
        return []
    dirs = sorted(
        {p.parent for p in ROSBAG2.rglob('*') if p.suffix in SUFFIXES or p.name == 'metadata.yaml'}
    )
    bags = list(dirs)
    for directory in dirs:
        if (directory / 'metadata.yaml').is_file():
            continue
        try:
            open_bag(directory, reindex=True).close()
        except BagError:
            bags += sorted(p for p in directory.iterdir() if p.suffix in SUFFIXES)
    return bags


BAGS = _bags()
NO_SHARED = needs_shared_data('rosbag2')


def _publishable(msgtype: str):
    try:
        return import_message_class(msgtype)
    except ReplayError:
        return None


def _out(topic: str) -> str:
    return NAMESPACE + (topic if topic.startswith('/') else '/' + topic)


def _expected(bag: Path):
    """(messages per topic in order, topic classes, skipped topics) or the BagError text."""
    try:
        reader = open_bag(bag, reindex=True)
    except BagError as error:
        return str(error)
    with reader:
        classes = {t: _publishable(i.msgtype) for t, i in reader.topics.items()}
        wanted = [t for t, c in classes.items() if c is not None]
        messages: dict[str, list[bytes]] = {t: [] for t in wanted}
        if wanted:
            for message in reader.messages(wanted):
                messages[message.topic].append(dds_padded(message.rawdata))
    return (
        messages,
        {t: c for t, c in classes.items() if c is not None},
        sorted(t for t, c in classes.items() if c is None),
    )


def _check_refusal(node, bag: Path, cause: str) -> None:
    assert node.wait(30) == 2, node.output
    assert 'Traceback' not in node.output, node.output
    errors = error_lines(node.output)
    assert len(errors) == 1, node.output
    assert str(bag) in errors[0] and cause in errors[0], errors[0]


@pytest.mark.ros
@NO_SHARED
@pytest.mark.parametrize(
    'bag', BAGS or [Path('absent')], ids=[str(b.relative_to(ROSBAG2)) for b in BAGS] or None
)
def test_real_bag_is_replayed_in_full_or_refused_by_name(bag, processes, ros_env, rclpy_context):
    expected = _expected(bag)
    if isinstance(expected, str):  # the reader refuses it: so must the node, the same way
        node = processes.start(REPLAY + [str(bag)], env=ros_env, name='replay')
        cause = expected.split(': ', 1)[1]
        _check_refusal(node, bag, cause)
        return
    messages, classes, skipped = expected
    if not classes:  # e.g. only test_msgs topics: nothing can be published here
        node = processes.start(REPLAY + [str(bag)], env=ros_env, name='replay')
        _check_refusal(node, bag, 'none of its topics can be published here')
        for topic in skipped:
            assert f'skipping {topic}:' in node.output
        return
    collector = RawCollector(rclpy_context, {_out(t): c for t, c in classes.items()})
    try:
        remaps = [f'{t}:={_out(t)}' for t in classes]
        node = processes.start(
            REPLAY
            + [
                str(bag),
                '--rate',
                '50',
                '--no-clock',
                '--wait-for-subscribers',
                '20',
                '--qos-depth',
                '10000',
                '--remap',
                *remaps,
            ],
            env=ros_env,
            ready=r'opened bag',
            name='replay',
        )
        total = sum(len(v) for v in messages.values())
        done = collector.spin_until(
            lambda: (
                node.returncode is not None and sum(map(len, collector.received.values())) >= total
            ),
            60,
        )
        assert done, f'timed out; output:\n{node.output}'
        assert node.wait(10) == 0, node.output
    finally:
        collector.close()
    assert 'Traceback' not in node.output
    for topic, payloads in messages.items():
        got = collector.received[_out(topic)]
        assert len(got) == len(payloads), f'{topic}: {len(got)} of {len(payloads)} delivered'
        assert got == payloads, f'{topic}: payloads differ or out of order'
    for topic in skipped:  # not installed here: skipped with a warning, the rest still delivered
        assert re.search(
            rf'skipping {re.escape(topic)}: message type .* is not available', node.output
        )
    assert f'done: {total} messages' in node.output
    if bag.is_dir() and not (bag / 'metadata.yaml').is_file():
        assert 'has no metadata.yaml: reading its storage files directly' in node.output


# -- bag info ---------------------------------------------------------------------------------


@NO_SHARED
@pytest.mark.parametrize(
    'bag', BAGS or [Path('absent')], ids=[str(b.relative_to(ROSBAG2)) for b in BAGS] or None
)
def test_bag_info_of_every_real_bag_or_one_line_error(bag):
    from salience_ros.io.bags import bag_summary as bag_info
    from salience_ros.reporting.tables import format_bag_info

    try:
        reader = open_bag(bag, reindex=True)
    except BagError as error:
        with pytest.raises(BagError) as info:
            bag_info(bag)
        assert (
            str(info.value) == str(error)
            and '\n' not in str(info.value)
            and str(bag) in str(info.value)
        )
        return
    with reader:
        counts = {}
        for message in reader.messages():
            counts[message.topic] = counts.get(message.topic, 0) + 1
        stamps = [m.timestamp_ns for m in reader.messages()]
    info = bag_info(bag)
    assert info['storage'] in ('mcap', 'sqlite3')
    assert info['message_count'] == len(stamps) == sum(t['count'] for t in info['topics'].values())
    assert {t: v['count'] for t, v in info['topics'].items() if v['count']} == counts
    assert info['duration_ns'] == (stamps[-1] - stamps[0] if stamps else 0)
    text = format_bag_info(info)
    assert f'messages:   {len(stamps)}' in text and info['storage'] in text
    for topic, value in info['topics'].items():
        assert re.search(
            rf'{re.escape(topic)}\s+{re.escape(value["type"])}\s+{value["count"]} messages', text
        )


def test_bag_info_of_the_bundled_bag_and_errors(tmp_path):
    from salience_ros.cli import main
    from salience_ros.io.bags import bag_summary as bag_info
    from salience_ros.reporting.tables import format_bag_info

    info = bag_info(REPO_ROOT / 'bags' / 'demo_route')
    assert (
        info['storage'] == 'mcap'
        and info['files'] == ['demo_route.mcap']
        and not info['reindexed']
    )
    assert info['topics'] == {
        '/camera/image_raw': {'type': 'sensor_msgs/msg/Image', 'count': 600},
        '/ground_truth/pose': {'type': 'geometry_msgs/msg/PoseStamped', 'count': 600},
    }
    assert info['message_count'] == 1200 and info['duration_ns'] == 61_900_000_000
    text = format_bag_info(info)
    assert 'duration:   61.900 s' in text and '(1700000000.000000000)' in text
    for bad, cause in [
        (tmp_path / 'missing', 'no such file'),
        (tmp_path, 'no .mcap/.db3 storage file'),
    ]:
        with pytest.raises(BagError, match=cause):
            bag_info(bad)
    assert main(['bag', 'info', str(tmp_path / 'missing')]) == 2
