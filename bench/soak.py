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
Soak test of the graph: a publisher process -> camera_node -> seqslam_node, for N minutes.

The publisher (a child process of this script) sends 640 x 480 rgb8 frames at 30 Hz: first one
pass over ``--places`` places (the seqslam node's ``reference_frames``, localise mode: a fixed
map, so the template store does not grow), then the same route again and again with a changing
brightness.  Each frame's ``header.stamp`` is the wall-clock time of its publication and its
``frame_id`` its index.  This process observes ``/place_match/candidates``; every query frame
must get exactly one candidate (none lost), and the latency is the candidate's arrival time
minus the frame's publication time (same machine clock).

Every ``--sample-period`` seconds (default 60) the resident memory (``VmRSS`` of
``/proc/PID/status``) of each node process is sampled and a table row printed.  At the end:
memory growth of each node after the warm-up (``--warmup`` s, default 60) must stay below
``--max-growth`` (default 5 %), no frame may be lost, and the latency p95 of the last period is
compared with the first period after warm-up.  Exit code 0 if all hold, 1 otherwise.

DDS stays on this machine: every process gets ``salience_ros.runner.dds.localhost_environment``
(the project's localhost Fast DDS profile) with a domain id of its own (``--domain-id``; by default
one reserved with ``salience_ros.runner.dds.reserve_domain_id``, as the tests and runs do).

    scripts/venv-run python bench/soak.py                 # 30 minutes
    scripts/venv-run python bench/soak.py --minutes 5 --json out/soak.json
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import tempfile
import time

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from salience_ros.reporting.outputs import write_json  # noqa: E402
from salience_ros.runner import graph  # noqa: E402
from salience_ros.runner.dds import (  # noqa: E402
    apply_localhost_environment,
    localhost_environment,  # noqa: E402
    release_domain_id,
    reserve_domain_id,
)
from salience_ros.runner.recorder import wait_for_nodes  # noqa: E402
from salience_ros.runner.supervisor import child_environment, ProcessManager  # noqa: E402

WIDTH, HEIGHT = 640, 480


# -- the publisher process ------------------------------------------------------------------------


def route_frame(places: np.ndarray, index: int) -> np.ndarray:
    """Frame ``index`` of the route: place ``index % P`` at 640 x 480, darker on later passes."""
    import cv2

    count = places.shape[0]
    image = cv2.resize(places[index % count], (WIDTH, HEIGHT), interpolation=cv2.INTER_LINEAR)
    lap = index // count
    if lap:
        image = cv2.convertScaleAbs(
            image, alpha=0.85 + 0.1 * ((lap % 3) / 2), beta=float(lap % 5) * 3
        )
    return image


def make_places(count: int, seed: int = 7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (rng.random((count, 30, 40, 3)) * 200 + 20).astype(np.uint8)


def publisher_main(args) -> int:
    from builtin_interfaces.msg import Time
    import rclpy
    from salience_ros.nodes.toolkit import reliable
    from sensor_msgs.msg import Image

    rclpy.init()
    node = rclpy.create_node('soak_publisher')
    publisher = node.create_publisher(Image, '/camera/image_raw', reliable(30))
    places = make_places(args.places)
    print('publisher ready', flush=True)
    deadline = time.monotonic() + 60
    while publisher.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # the rest of the graph matches too
    period_ns = int(1e9 / args.hz)
    start = time.monotonic_ns()
    end = start + int(args.seconds * 1e9)
    index = 0
    message = Image(height=HEIGHT, width=WIDTH, encoding='rgb8', is_bigendian=0, step=WIDTH * 3)
    try:
        while True:
            target = start + index * period_ns
            if target >= end:
                break
            now = time.monotonic_ns()
            if target > now:
                time.sleep((target - now) / 1e9)
            message.data = route_frame(places, index).tobytes()
            stamp = time.time_ns()
            message.header.stamp = Time(sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000)
            message.header.frame_id = str(index)
            publisher.publish(message)
            index += 1
    except KeyboardInterrupt:
        pass
    print(f'published {index}', flush=True)
    time.sleep(1.0)  # let the last frames go out
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


# -- the observer (this process) ------------------------------------------------------------------


def rss_kb(pid: int) -> int | None:
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def percentile(values, q: float) -> float:
    return float(np.percentile(values, q)) if len(values) else float('nan')


def soak(args) -> dict:
    from geometry_msgs.msg import PointStamped
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from salience_ros.nodes.toolkit import reliable

    reserved = None
    domain = args.domain_id
    if domain is None:
        domain = reserved = reserve_domain_id()
    env = child_environment(localhost_environment(domain), pythonpath=[REPO])
    apply_localhost_environment(domain)
    log_dir = Path(args.log_dir or tempfile.mkdtemp(prefix='soak-'))
    log_dir.mkdir(parents=True, exist_ok=True)
    seconds = args.minutes * 60.0
    python = sys.executable
    processes = ProcessManager(env=env, cwd=REPO)
    children = {}

    def fixed(node) -> list[str]:
        return [text for name, value in node.fixed.items() for text in ('-p', f'{name}:={value}')]

    def start(name: str, cmd: list[str], **wait):
        children[name] = processes.start(cmd, name=name, log=log_dir / f'{name}.log', **wait)

    try:
        rclpy.init(domain_id=domain)
        node = rclpy.create_node('soak_observer')
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        start(
            'camera_node',
            [
                python,
                '-m',
                graph.CAMERA.module,
                '--ros-args',
                '--params-file',
                f'config/{graph.CAMERA.params_file}',
                '-p',
                'input_depth:=30',
                # As run starts it: its input topic, reliable (no frame lost).
                *fixed(graph.CAMERA),
                '-p',
                f'{graph.reliable_input(graph.IMAGE_TOPIC)}:=reliable',
            ],
        )
        start(
            'seqslam_node',
            [
                python,
                '-m',
                graph.SEQSLAM.module,
                '--ros-args',
                '--params-file',
                f'config/{graph.SEQSLAM.params_file}',
                '-p',
                'mode:=localise',
                '-p',
                f'reference_frames:={args.places}',
                *fixed(graph.SEQSLAM),  # as run starts it: the graph expects its pose subscription
            ],
        )
        wait_for_nodes(node, (graph.CAMERA, graph.SEQSLAM), children, timeout=60.0)
        arrivals: dict[int, int] = {}  # frame index -> latency ns
        duplicates = [0]
        period_latencies: list[int] = []

        def on_candidate(message) -> None:
            now = time.time_ns()
            stamp = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
            index = int(message.header.frame_id)
            if index in arrivals:
                duplicates[0] += 1
            arrivals[index] = now - stamp
            period_latencies.append(now - stamp)

        node.create_subscription(
            PointStamped, graph.CANDIDATES_TOPIC, on_candidate, reliable(1000)
        )
        deadline = time.monotonic() + 30
        while node.count_publishers(graph.CANDIDATES_TOPIC) < 1 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        start(
            'publisher',
            [
                python,
                str(Path(__file__).resolve()),
                '--publisher',
                '--hz',
                str(args.hz),
                '--places',
                str(args.places),
                '--seconds',
                str(seconds),
            ],
            ready='publisher ready',
            timeout=60.0,
        )
        started = time.monotonic()
        rows = []
        next_sample = started + args.sample_period
        print(
            f'soak: {args.minutes:g} min at {args.hz:g} Hz, {WIDTH}x{HEIGHT} rgb8, {args.places} '
            'reference '
            f'places (localise), domain {domain}, logs in {log_dir}',
            flush=True,
        )
        header = (
            f'{"t (s)":>6} {"frames":>7} {"answered":>8} {"camera RSS":>11} {"seqslam RSS":>12} '
            f'{"publisher RSS":>14} {"p50 ms":>7} {"p95 ms":>7} {"max ms":>7}'
        )
        print(header, flush=True)

        def sample(t: float) -> None:
            expected = max(0, int(min(t, seconds) * args.hz) - args.places)
            row = {
                't': round(t, 1),
                'answered': len(arrivals),
                'expected_about': expected,
                'rss_kb': {n: rss_kb(c.proc.pid) for n, c in children.items()},
                'p50_ms': percentile(period_latencies, 50) / 1e6,
                'p95_ms': percentile(period_latencies, 95) / 1e6,
                'max_ms': (max(period_latencies) / 1e6) if period_latencies else float('nan'),
                'latencies': len(period_latencies),
            }
            period_latencies.clear()
            rows.append(row)
            mb = {n: (v or 0) / 1024 for n, v in row['rss_kb'].items()}
            print(
                f'{row["t"]:>6.0f} {int(min(t, seconds) * args.hz):>7} {row["answered"]:>8} '
                f'{mb["camera_node"]:>8.1f} MB {mb["seqslam_node"]:>9.1f} MB '
                f'{mb["publisher"]:>11.1f} MB '
                f'{row["p50_ms"]:>7.1f} {row["p95_ms"]:>7.1f} {row["max_ms"]:>7.1f}',
                flush=True,
            )

        while children['publisher'].running():
            executor.spin_once(timeout_sec=0.02)
            now = time.monotonic()
            if now >= next_sample:
                sample(now - started)
                next_sample += args.sample_period
            for name in ('camera_node', 'seqslam_node'):
                if not children[name].running():
                    raise RuntimeError(f'{name} died:\n{children[name].output[-3000:]}')
        children['publisher'].wait(10)
        publisher_log = children['publisher'].output
        published = int(publisher_log.split('published ')[-1].split()[0])
        expected = set(range(args.places, published))
        drain = time.monotonic() + 10
        while time.monotonic() < drain and not expected <= set(arrivals):
            executor.spin_once(timeout_sec=0.02)
        if period_latencies or not rows:
            sample(time.monotonic() - started)
        lost = sorted(expected - set(arrivals))
        node.destroy_node()
        rclpy.try_shutdown()
    finally:
        processes.stop_all(timeout=10.0)
        if reserved is not None:
            release_domain_id(reserved)

    latencies = np.array([arrivals[i] for i in sorted(arrivals)], dtype=np.float64) / 1e6
    after = [r for r in rows if r['t'] > args.warmup + 1e-6] or rows[-1:]
    base = [r for r in rows if r['t'] <= args.warmup + 1e-6]
    base_row = base[-1] if base else rows[0]
    growth = {}
    for name in ('camera_node', 'seqslam_node'):
        start_kb = base_row['rss_kb'][name] or 1
        peak = max((r['rss_kb'][name] or 0) for r in after + [base_row])
        end_kb = rows[-1]['rss_kb'][name] or 0
        growth[name] = {
            'after_warmup_kb': start_kb,
            'end_kb': end_kb,
            'peak_kb': peak,
            'growth': (end_kb - start_kb) / start_kb,
            'peak_growth': (peak - start_kb) / start_kb,
        }
    p95_first = after[0]['p95_ms']
    p95_last = rows[-1]['p95_ms']
    result = {
        'minutes': args.minutes,
        'hz': args.hz,
        'places': args.places,
        'published': published,
        'queries': len(expected),
        'answered': len(expected & set(arrivals)),
        'lost': len(lost),
        'lost_first': lost[:10],
        'duplicates': duplicates[0],
        'latency_ms': {
            'p50': percentile(latencies, 50),
            'p95': percentile(latencies, 95),
            'p99': percentile(latencies, 99),
            'max': float(latencies.max()) if latencies.size else None,
        },
        'p95_first_after_warmup_ms': p95_first,
        'p95_last_ms': p95_last,
        'memory': growth,
        'rows': rows,
        'log_dir': str(log_dir),
    }
    result['ok'] = bool(not lost and all(g['growth'] < args.max_growth for g in growth.values()))
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--minutes', type=float, default=30.0, help='soak duration (default 30)')
    parser.add_argument('--hz', type=float, default=30.0, help='frame rate (default 30)')
    parser.add_argument(
        '--places', type=int, default=150, help='reference frames = map size (default 150)'
    )
    parser.add_argument(
        '--sample-period', type=float, default=60.0, help='seconds between memory samples'
    )
    parser.add_argument(
        '--warmup', type=float, default=60.0, help='seconds before the memory baseline'
    )
    parser.add_argument(
        '--max-growth', type=float, default=0.05, help='allowed RSS growth after warm-up'
    )
    parser.add_argument(
        '--domain-id', type=int, default=None, help='ROS domain id (default: a free one)'
    )
    parser.add_argument(
        '--log-dir', default=None, help='where the node logs go (default: a temp dir)'
    )
    parser.add_argument('--json', default=None, help='write the result here')
    parser.add_argument('--publisher', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--seconds', type=float, default=0.0, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.publisher:
        return publisher_main(args)
    result = soak(args)
    print(
        f'\n{result["published"]} frames published, {result["queries"]} query frames, '
        f'{result["answered"]} answered, '
        f'{result["lost"]} lost, {result["duplicates"]} duplicated'
    )
    lat = result['latency_ms']
    print(
        f'latency publication -> candidate: p50 {lat["p50"]:.1f} ms, p95 {lat["p95"]:.1f} ms, p99 '
        f'{lat["p99"]:.1f} ms, '
        f'max {lat["max"]:.1f} ms; p95 first period after warm-up '
        f'{result["p95_first_after_warmup_ms"]:.1f} ms, '
        f'last {result["p95_last_ms"]:.1f} ms'
    )
    for name, g in result['memory'].items():
        print(
            f'{name}: RSS {g["after_warmup_kb"] / 1024:.1f} MB after warm-up -> '
            f'{g["end_kb"] / 1024:.1f} MB at the end '
            f'({100 * g["growth"]:+.2f} %, peak {100 * g["peak_growth"]:+.2f} %)'
        )
    print('PASS' if result['ok'] else 'FAIL')
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        write_json(result, args.json)
    return 0 if result['ok'] else 1


if __name__ == '__main__':
    sys.exit(main())
