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
Bags cut short or with flipped bytes.

A clear one-line error or a clean partial replay, never a traceback or a hang.

Copies of the bundled ``bags/demo_route`` and of real rosbag2 bags (../shared, when present) are
truncated at many offsets and get random bytes flipped (fixed seeds, bounded counts).

* Reader (``open_bag(reindex=True)``, full iteration, ``bag_summary``): run in a worker subprocess
  with a timeout (a hang fails the test instead of blocking it); every case must end in a result
  or a :class:`BagError` whose text is one line naming the bag.
* Replay node (real child process, ``ros_env``): a few damaged copies are replayed; the node
  either exits 0 after delivering every message the reader yields, or exits 2 with exactly one
  ``[ERROR]`` line naming the bag, no traceback, after delivering exactly the messages the reader
  yields before the damage (a clean partial replay).

Note on timing: a flipped timestamp can stretch a bag's span (sqlite stores them as plain
integers).  Replay honours recorded timing by contract, so such a bag takes span / rate to play;
``bag info`` shows the span up-front.  The replay cases here use ``--rate 1000`` and bound the
wait by the damaged bag's own span.
"""

from __future__ import annotations

import json
from pathlib import Path
import random
import shutil
import subprocess
import sys

import pytest

if __name__ == '__main__':  # worker mode: python test/integration/test_corrupt_bags.py CASES.json
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the support package

# First: it puts this checkout on sys.path.
from support.paths import REPO_ROOT as REPO, shared_data  # noqa: E402

# isort: split
from salience_ros.io.bags import BagError, open_bag  # noqa: E402, I100

ROSBAG2 = shared_data('rosbag2')
DEMO = REPO / 'bags' / 'demo_route'
REAL = [
    'rosbag2_py/test/resources/mcap/talker',
    'rosbag2_py/test/resources/sqlite3/talker',
    'rosbag2_py/test/resources/mcap/wbag',
    'rosbag2_py/test/resources/sqlite3/wbag',
    'rosbag2_py/test/resources/sqlite3/reindex_test_bags/multiple_files',
    'rosbag2_py/test/resources/mcap/reindex_test_bags/multiple_files',
    'rosbag2_tests/resources/sqlite3/cdr_test',
    'ros2bag/test/resources/empty_bag',
]
TRUNCATIONS = 12  # offsets per bag: evenly spread, plus a few bytes in from each end
FLIPS = 14  # flipped-byte variants per bag
#: ``salience-ros replay``: its options become the replay node's parameters
REPLAY = [sys.executable, '-m', 'salience_ros.cli', 'replay']


def _sources() -> list[Path]:
    sources = [DEMO]
    if ROSBAG2.is_dir():
        sources += [ROSBAG2 / name for name in REAL if (ROSBAG2 / name).is_dir()]
    return sources


def _copy(source: Path, target: Path) -> Path:
    shutil.copytree(source, target)
    for path in target.rglob('*'):
        path.chmod(0o755 if path.is_dir() else 0o644)  # ../shared is read-only
    return target


def _storage_files(bag: Path) -> list[Path]:
    return sorted(p for p in bag.iterdir() if p.suffix in ('.mcap', '.db3'))


def make_cases(sources: list[Path], root: Path, seed: int) -> list[tuple[Path, str]]:
    """Damaged copies of each source under ``root``: ``[(bag path, what was done)]``."""
    rng = random.Random(seed)
    cases = []
    for k, source in enumerate(sources):
        storage = _storage_files(source)
        victims = storage + (
            [source / 'metadata.yaml'] if (source / 'metadata.yaml').is_file() else []
        )
        largest = max(storage, key=lambda p: p.stat().st_size)
        size = largest.stat().st_size
        offsets = sorted(
            {int(size * (j + 1) / (TRUNCATIONS - 3)) for j in range(TRUNCATIONS - 4)}
            | {0, 9, size - 37, size - 1}
        )
        for j, offset in enumerate(o for o in offsets if 0 <= o < size):
            bag = _copy(source, root / f'b{k}_t{j}')
            target = bag / largest.name
            target.write_bytes(target.read_bytes()[:offset])
            cases.append((bag, f'{source.name}: {largest.name} cut at {offset} of {size} bytes'))
        for j in range(FLIPS):
            bag = _copy(source, root / f'b{k}_f{j}')
            victim = bag / rng.choice(victims).name
            data = bytearray(victim.read_bytes())
            positions = sorted(rng.randrange(len(data)) for _ in range(rng.randint(1, 12)))
            for position in positions:
                data[position] ^= 1 << rng.randrange(8)
            victim.write_bytes(bytes(data))
            cases.append((bag, f'{source.name}: {victim.name} bytes flipped at {positions}'))
    return cases


def read_case(bag: Path) -> dict:
    """Return what the reader makes of ``bag``: messages read (and the error, if any)."""
    from salience_ros.io.bags import bag_summary as bag_info

    result: dict = {'bag': str(bag), 'messages': 0, 'error': None}
    try:
        with open_bag(bag, reindex=True) as reader:
            for _ in reader.messages():
                result['messages'] += 1
        info = bag_info(bag)
        result['info_count'] = info['message_count']
    except BagError as error:
        result['error'] = str(error)
    return result


def _worker(cases_file: str) -> int:
    for bag in json.loads(Path(cases_file).read_text()):
        try:
            result = read_case(Path(bag))
        except BaseException as error:  # the failure this test exists to catch
            import traceback

            result = {
                'bag': bag,
                'crash': f'{type(error).__name__}: {error}',
                'traceback': traceback.format_exc(),
            }
        print(json.dumps(result), flush=True)
    return 0


def test_reader_survives_truncation_and_flipped_bytes(tmp_path):
    cases = make_cases(_sources(), tmp_path, seed=4242)
    assert len(cases) >= 150 if ROSBAG2.is_dir() else len(cases) >= 20
    listing = tmp_path / 'cases.json'
    listing.write_text(json.dumps([str(bag) for bag, _ in cases]))
    done = subprocess.run(
        [sys.executable, __file__, str(listing)],
        capture_output=True,
        text=True,
        timeout=150,
        cwd=REPO,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    results = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(results) == len(cases), done.stderr[-3000:]  # a hang would have hit the timeout
    what = {str(bag): text for bag, text in cases}
    crashes = [
        f'{what[r["bag"]]}: {r["crash"]}\n{r["traceback"]}' for r in results if 'crash' in r
    ]
    assert not crashes, '\n'.join(crashes[:3])
    for result in results:
        if result['error']:
            text = result['error']
            assert text.startswith(f"bag '{result['bag']}'") and '\n' not in text, (
                what[result['bag']],
                text,
            )
    refused = sum(1 for r in results if r['error'])
    assert (
        0 < refused < len(results)
    )  # both outcomes occur: damage is detected, harmless flips read


def _expected_prefix(bag: Path) -> tuple[dict[str, list[bytes]], str | None, int]:
    """Per-topic payloads the reader yields before any error, the error, and the bag span (s)."""
    from support.ros import dds_padded

    messages: dict[str, list[bytes]] = {}
    try:
        reader = open_bag(bag, reindex=True, recover=True)  # as the replay node opens bags
    except BagError as error:
        return {}, str(error), 0
    with reader:
        span = reader.duration_ns / 1e9
        messages = {t: [] for t in reader.topics}
        try:
            for message in reader.messages():
                messages[message.topic].append(dds_padded(message.rawdata))
        except BagError as error:
            return messages, str(error), span
    return messages, None, span


def _replay_cases(root: Path) -> list[tuple[Path, str]]:
    """
    Return a bounded set of damaged bags with every outcome.

    Refused at open, partial, complete.
    """
    cases = []
    size = (DEMO / 'demo_route.mcap').stat().st_size
    for fraction in (0.3, 0.75):  # a flipped byte inside a zstd chunk: partial replay
        bag = _copy(DEMO, root / f'demo_flip_{fraction}')
        target = bag / 'demo_route.mcap'
        data = bytearray(target.read_bytes())
        data[int(size * fraction)] ^= 0xFF
        target.write_bytes(bytes(data))
        cases.append((bag, f'demo_route with a byte flipped at {fraction:.0%}'))
    bag = _copy(DEMO, root / 'demo_cut')  # a killed recording: replayed up to the cut
    (bag / 'demo_route.mcap').write_bytes((DEMO / 'demo_route.mcap').read_bytes()[: size // 2])
    cases.append((bag, 'demo_route cut in half'))
    bag = _copy(DEMO, root / 'demo_stub')  # cut before its first complete message: refused
    (bag / 'demo_route.mcap').write_bytes((DEMO / 'demo_route.mcap').read_bytes()[:200])
    cases.append((bag, 'demo_route cut to its first 200 bytes'))
    if ROSBAG2.is_dir():
        rng = random.Random(77)
        for name in (
            'rosbag2_py/test/resources/sqlite3/talker',
            'rosbag2_py/test/resources/mcap/wbag',
        ):
            for j in range(2):
                bag = _copy(ROSBAG2 / name, root / f'{name.replace("/", "_")}_{j}')
                victim = rng.choice(_storage_files(bag))
                data = bytearray(victim.read_bytes())
                for _ in range(4):
                    data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
                victim.write_bytes(bytes(data))
                cases.append((bag, f'{name} with 4 bits flipped in {victim.name}'))
    return cases


@pytest.mark.ros
@pytest.mark.slow
def test_replay_of_damaged_bags_is_an_error_line_or_a_clean_partial_replay(
    tmp_path, processes, ros_env, rclpy_context
):
    from salience_ros.nodes.replay_node import import_message_class, ReplayError
    from support.ros import error_lines, RawCollector

    outcomes = []
    for k, (bag, what) in enumerate(_replay_cases(tmp_path)):
        expected, error, span = _expected_prefix(bag)
        classes = {}
        for topic in expected:
            with open_bag(bag, reindex=True, recover=True) as reader:
                try:
                    classes[topic] = import_message_class(reader.topics[topic].msgtype)
                except ReplayError:
                    pass
        namespace = f'/damaged{k}'
        collector = RawCollector(
            rclpy_context, {namespace + '/' + t.lstrip('/'): c for t, c in classes.items()}
        )
        try:
            remaps = [f'{t}:={namespace}/{t.lstrip("/")}' for t in classes]
            node = processes.start(
                REPLAY
                + [
                    str(bag),
                    '--rate',
                    '1000',
                    '--no-clock',
                    '--qos-depth',
                    '10000',
                    *(['--wait-for-subscribers', '20', '--remap', *remaps] if remaps else []),
                ],
                env=ros_env,
                name=f'replay{k}',
            )
            want = sum(len(expected[t]) for t in classes)
            collector.spin_until(
                lambda: (
                    node.returncode is not None
                    and sum(map(len, collector.received.values())) >= want
                ),
                30 + span / 1000,
            )
            code = node.wait(10)
        finally:
            collector.close()
        output = node.output
        assert 'Traceback' not in output, f'{what}:\n{output}'
        for topic in classes:
            got = collector.received[namespace + '/' + topic.lstrip('/')]
            assert got == expected[topic], (
                f'{what}: {topic}: {len(got)} of {len(expected[topic])} delivered'
            )
        if error is None:
            assert code == 0, f'{what}:\n{output}'
            outcomes.append('complete')
        else:
            assert code == 2, f'{what}:\n{output}'
            errors = error_lines(output)
            assert len(errors) == 1 and str(bag) in errors[0], f'{what}:\n{output}'
            outcomes.append('partial' if 'stopped by a read error after' in output else 'refused')
    assert {'partial', 'refused'} <= set(outcomes), outcomes


if __name__ == '__main__':
    sys.exit(_worker(sys.argv[1]))
