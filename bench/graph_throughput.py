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
Throughput and latency of the node graph over DDS.

Separate processes, the localhost Fast DDS profile.

A. Nordland as two bags (2400 + 2400 frames, 64x32): replay -> camera -> seqslam at rising
   replay rates; for each, frames per second through the graph, the real-time factor against the
   10 Hz source and the frames lost. The fastest rate with nothing lost is what the graph keeps up
   with.
B. 640x480 rgb8 camera frames published by this process at 30 Hz (header stamp = wall clock at
   publication) into camera -> seqslam: frames lost, and latency from publication to the frame's
   /place_match/candidates message and, for the accepted matches, its /place_match message
   (median, p95).

    scripts/venv-run python bench/graph_throughput.py [--rates 20 40 60 80] [--repeats 1]
    [--frames-640 900]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import statistics
import sys
import tempfile
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from salience_ros.runner import graph  # noqa: E402
from salience_ros.runner.dds import (  # noqa: E402
    apply_localhost_environment,
    localhost_environment,
)
from salience_ros.runner.recorder import wait_for_nodes  # noqa: E402
from salience_ros.runner.run import run_graph  # noqa: E402
from salience_ros.runner.supervisor import (  # noqa: E402
    child_environment,
    ProcessManager,
    python_module,
)

NORDLAND = ROOT.parent / 'shared' / 'data' / 'nordland'


def nordland_rates(rates: list[float], work: Path, *, repeats: int = 1) -> None:
    from salience_ros.io.image_bags import bag_from_images

    if not (NORDLAND / 'summer').is_dir():
        print(f'A. skipped: no Nordland frames at {NORDLAND}')
        return
    bags = {
        season: bag_from_images(NORDLAND / season, work / season)
        for season in ('summer', 'winter')
    }
    print(
        'A. Nordland bags (2400 reference + 2400 query frames, 10 Hz source) through replay -> '
        'camera -> seqslam'
    )
    print(
        f'{"replay rate":>11} {"run":>4} {"replay s":>9} {"frames/s":>9} {"real-time x":>12} '
        f'{"lost":>6}'
    )
    clean: dict[float, int] = {}
    for rate in rates:
        for run in range(repeats):
            result = run_graph(
                bag=bags['winter'],
                reference_bag=bags['summer'],
                reference_frames=None,
                params_files=[],
                rate=rate,
                out_dir=work / f'rate{rate:g}-{run}',
                tolerance_m=2.0,
                progress=False,
            )
            lost = result.queries - result.received
            clean[rate] = clean.get(rate, 0) + (lost == 0)
            per_second = result.frames / result.replay_seconds
            print(
                f'{rate:>10g}x {run + 1:>4d} {result.replay_seconds:>9.1f} {per_second:>9.0f} '
                f'{per_second / 10.0:>11.1f}x {lost:>6d}',
                flush=True,
            )
    if repeats > 1:
        print(
            'runs with nothing lost: '
            + ', '.join(f'{rate:g}x {count}/{repeats}' for rate, count in clean.items())
        )


def camera_640(frames: int, hz: float) -> None:
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PointStamped
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from salience_ros.nodes.toolkit import reliable
    from sensor_msgs.msg import Image

    domain = int(
        os.environ.get('ROS_DOMAIN_ID', os.getpid() % 90 + 1)
    )  # scripts/venv-run sets one
    env = child_environment(localhost_environment(domain))
    apply_localhost_environment(domain)
    reference = min(100, frames // 3)
    config = ROOT / 'config'
    processes = ProcessManager(env=env)
    context = rclpy.Context()
    rclpy.init(
        context=context,
        domain_id=domain,
        signal_handler_options=rclpy.signals.SignalHandlerOptions.NO,
    )
    latencies: list[float] = []  # to /place_match/candidates (every query frame)
    accepted: list[float] = []  # to /place_match (the matches above the node's threshold)
    try:
        nodes = {
            node.name: processes.start(
                python_module(
                    node.module,
                    '--ros-args',
                    '--params-file',
                    str(config / node.params_file),
                    '-p',
                    parameter,
                ),
                name=node.label,
            )
            for node, parameter in (
                (graph.SEQSLAM, f'reference_frames:={reference}'),
                (graph.CAMERA, 'input_depth:=30'),
            )
        }
        probe = Node('bench_640', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(probe)
        wait_for_nodes(probe, (graph.SEQSLAM, graph.CAMERA), nodes, timeout=60.0)
        publisher = probe.create_publisher(Image, '/camera/image_raw', reliable(30))

        def receiver(into: list[float]):
            def received(message: PointStamped) -> None:
                into.append(
                    time.time() - (message.header.stamp.sec + message.header.stamp.nanosec * 1e-9)
                )

            return received

        for topic, into in (('/place_match/candidates', latencies), ('/place_match', accepted)):
            probe.create_subscription(PointStamped, topic, receiver(into), reliable(1000))
        deadline = time.monotonic() + 30
        while (
            publisher.get_subscription_count() < 1
            or probe.count_publishers('/place_match/candidates') < 1
        ) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        rng = np.random.default_rng(0)
        scenes = rng.integers(0, 256, (reference, 480, 640, 3), dtype=np.uint8)
        message = Image(height=480, width=640, encoding='rgb8', step=640 * 3)
        start = time.monotonic()
        for k in range(frames):
            target = start + k / hz
            while (now := time.monotonic()) < target:
                executor.spin_once(timeout_sec=min(target - now, 0.005))
            message.data = scenes[k % reference].tobytes()
            wall = time.time()
            message.header.stamp = Time(sec=int(wall), nanosec=int((wall % 1) * 1e9))
            publisher.publish(message)
        end = time.monotonic() + 10
        while len(latencies) < frames - reference and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        elapsed = time.monotonic() - start
    finally:
        processes.stop_all(timeout=10.0)
        rclpy.try_shutdown(context=context)
    queries = frames - reference
    print(
        f'\nB. 640x480 rgb8 at {hz:g} Hz: {frames} frames ({reference} reference) in '
        f'{elapsed:.1f} s; latency '
        'from publication'
    )
    print(
        f'{"topic":<24} {"queries":>8} {"messages":>9} {"lost":>5} {"median ms":>10} {"p95 ms":>8}'
    )
    for topic, values in (('/place_match/candidates', latencies), ('/place_match', accepted)):
        ms = sorted(1000.0 * v for v in values)
        median = statistics.median(ms) if ms else float('nan')
        p95 = ms[int(0.95 * (len(ms) - 1))] if ms else float('nan')
        lost = f'{queries - len(ms):>5}' if topic.endswith('candidates') else f'{"":>5}'
        print(f'{topic:<24} {queries:>8} {len(ms):>9} {lost} {median:>10.1f} {p95:>8.1f}')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--rates', type=float, nargs='+', default=[20.0, 40.0, 60.0, 80.0])
    parser.add_argument(
        '--frames-640',
        type=int,
        default=900,
        help='640x480 frames to publish (default 900 = 30 s)',
    )
    parser.add_argument('--hz', type=float, default=30.0)
    parser.add_argument(
        '--repeats', type=int, default=1, help='runs at each replay rate (default 1)'
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        nordland_rates(args.rates, Path(work), repeats=args.repeats)
    camera_640(args.frames_640, args.hz)


if __name__ == '__main__':
    main()
