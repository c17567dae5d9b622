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
``salience-ros topic|param|mask`` against a running graph.

From separate processes, over real DDS.

A seqslam_node runs on the test's domain (``ros_env``); the commands run as ``python -m
salience_ros.cli ...`` with the same environment, as a second ``scripts/venv-run`` shell with
the graph's ``ROS_DOMAIN_ID`` would run them. For the topic commands this test process is the
camera (``support.seqslam_route``: a 30-place route, so /place_match/candidates flows).
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys

import numpy as np
import pytest
from support.paths import REPO_ROOT
from support.seqslam_route import _frame, _send_route_map, _seqslam, start_seqslam
import yaml

pytestmark = [pytest.mark.ros, pytest.mark.slow]
CLI = [sys.executable, '-m', 'salience_ros.cli']
#: A valid 3 x 6 mask whose weights float32 holds exactly (the /salience/mask message is float32).
MASK = [0.0, 0.5, 1.0, 1.0, 0.5, 0.0, 0.25, 1.0, 2.0, 2.0, 1.0, 0.25, 0.0, 0.5, 1.0, 1.0, 0.5, 0.0]


def _cli(env, *argv: str, timeout: float = 30.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*CLI, *argv], env=env, cwd=REPO_ROOT, capture_output=True, text=True, timeout=timeout
    )


def _start_cli(env, *argv: str) -> subprocess.Popen:
    """
    Return a command in the background.

    SIGINT at its default (a shell's background job would ignore it).
    """
    return subprocess.Popen(
        [*CLI, *argv],
        env=env,
        cwd=REPO_ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def _one_error_line(result, *words: str) -> str:
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in result.stderr, result.stderr
    assert all(word in lines[0] for word in words), lines[0]
    return lines[0]


def _yaml_messages(output: str) -> list[dict]:
    """``ros2 topic echo`` output: YAML documents, each ended by a ``---`` line."""
    assert output.endswith('---\n'), output[-200:]
    return [yaml.safe_load(text) for text in output[: -len('---\n')].split('\n---\n')]


def test_topic_echo_and_list_see_the_running_graph(processes, ros_env, rclpy_context):
    _seqslam(processes, ros_env)
    mapped = _send_route_map(rclpy_context)
    probe = mapped.probe
    echo = _start_cli(ros_env, 'topic', 'echo', '/place_match/candidates', '--count', '3')
    assert probe.spin_until(
        lambda: probe.node.count_subscribers('/place_match/candidates') >= 2, 20.0
    ), echo.stderr.read() if echo.poll() is not None else 'echo did not subscribe'
    probe.publish_all(mapped.publisher, [_frame(q, 200 + k) for k, q in enumerate(mapped.queries)])
    out, err = echo.communicate(timeout=30)
    assert echo.returncode == 0, err
    messages = _yaml_messages(out)
    assert len(messages) == 3
    # the ros2 topic echo layout: fields in message order, nested by two spaces
    first = messages[0]
    assert out.startswith(
        f'header:\n  stamp:\n    sec: {first["header"]["stamp"]["sec"]}\n    nanosec: 0\n'
        f'  frame_id: cam\npoint:\n  x: {first["point"]["x"]!r}\n  y: '
    )
    assert probe.spin_until(lambda: len(mapped.candidates) >= len(mapped.queries), 20.0)

    def score(value):  # a partial sequence's score is NaN (never equal to itself)
        return 'nan' if math.isnan(value) else value

    seen = {
        (c.header.stamp.sec, c.point.x, score(c.point.y), c.point.z) for c in mapped.candidates
    }
    echoed = [
        (m['header']['stamp']['sec'], m['point']['x'], score(m['point']['y']), m['point']['z'])
        for m in messages
    ]
    assert set(echoed) <= seen and [e[3] for e in echoed] == sorted({e[3] for e in echoed})

    listed = _cli(ros_env, 'topic', 'list')
    names = listed.stdout.split()
    assert listed.returncode == 0 and names == sorted(names)
    assert {'/place_match', '/place_match/candidates', '/salience/mask', '/salience/frame'} <= set(
        names
    )
    typed = _cli(ros_env, 'topic', 'list', '-t').stdout.splitlines()
    assert '/place_match/candidates [geometry_msgs/msg/PointStamped]' in typed
    assert '/salience/mask [std_msgs/msg/Float32MultiArray]' in typed

    missing = _cli(ros_env, 'topic', 'echo', '/no_such_topic', '--spin-time', '1')
    assert missing.returncode == 1 and missing.stdout == ''
    _one_error_line(missing, '/no_such_topic', 'not found')

    # Ctrl-C ends an echo that is waiting for messages: exit 0, nothing printed, no traceback
    idle = _start_cli(ros_env, 'topic', 'echo', '/salience/frame')
    assert probe.spin_until(lambda: probe.node.count_subscribers('/salience/frame') >= 2, 20.0)
    idle.send_signal(signal.SIGINT)
    out, err = idle.communicate(timeout=10)
    assert (idle.returncode, out) == (0, '') and 'Traceback' not in err, err


def test_param_and_mask_commands_set_and_read_the_mask(processes, ros_env, tmp_path):
    start_seqslam(processes, ros_env)
    listed = _cli(ros_env, 'param', 'list', '/seqslam_node')
    lines = listed.stdout.splitlines()
    assert listed.returncode == 0 and '  mask' in lines and '  mask_rows' in lines
    assert all(
        line.startswith('  ') and not line.startswith('   ') for line in lines
    ) and lines == sorted(lines)

    text = '[' + ', '.join(repr(w) for w in MASK) + ']'
    accepted = _cli(ros_env, 'param', 'set', '/seqslam_node', 'mask', text)
    assert (accepted.returncode, accepted.stdout) == (0, 'Set parameter successful\n'), (
        accepted.stderr
    )
    got = _cli(ros_env, 'param', 'get', '/seqslam_node', 'mask')
    assert got.stdout == f"Double values are: array('d', {MASK!r})\n"
    assert (
        _cli(ros_env, 'param', 'get', '/seqslam_node', 'mask_rows').stdout
        == 'Integer value is: 3\n'
    )
    # the latched mask topic shows the mask in force
    latched = _cli(ros_env, 'topic', 'echo', '/salience/mask', '--once')
    assert latched.returncode == 0, latched.stderr
    (message,) = _yaml_messages(latched.stdout)
    assert message['data'] == MASK
    assert message['layout']['dim'] == [
        {'label': 'rows', 'size': 3, 'stride': 18},
        {'label': 'cols', 'size': 6, 'stride': 6},
    ]

    nan = [float('nan')] + MASK[1:]
    for value, reason in [
        ('[1.0, 2.0]', 'mask has 2 weights, expected 18'),
        ('[' + ', '.join('.nan' if w != w else repr(w) for w in nan) + ']', 'NaN'),
        ('[' + ', '.join(repr(w) for w in [-0.5] + MASK[1:]) + ']', '>= 0'),
        ('[' + ', '.join(['1'] * 18) + ']', 'DOUBLE_ARRAY'),
    ]:  # YAML ints: an integer array
        refused = _cli(ros_env, 'param', 'set', '/seqslam_node', 'mask', value)
        assert (refused.returncode, refused.stdout) == (1, ''), value
        _one_error_line(refused, 'Setting parameter failed: ', reason)

    shown = _cli(ros_env, 'mask', 'get', '/seqslam_node')
    assert shown.returncode == 0 and yaml.safe_load(shown.stdout) == [
        MASK[0:6],
        MASK[6:12],
        MASK[12:18],
    ]
    (tmp_path / 'saved.yaml').write_text(shown.stdout)
    other = np.arange(18, dtype=np.float64).reshape(3, 6) / 4
    np.save(tmp_path / 'other.npy', other)
    assert (
        _cli(
            ros_env, 'mask', 'set', '/seqslam_node', '--file', str(tmp_path / 'other.npy')
        ).returncode
        == 0
    )
    assert yaml.safe_load(_cli(ros_env, 'mask', 'get', '/seqslam_node').stdout) == other.tolist()
    # integers on the command line go out as doubles (param set would send an integer array)
    ints = _cli(ros_env, 'mask', 'set', '/seqslam_node', ','.join(['1'] * 17 + ['2']))
    assert (ints.returncode, ints.stdout) == (0, 'Set parameter successful\n'), ints.stderr
    short = _cli(ros_env, 'mask', 'set', '/seqslam_node', '1,2')
    assert short.returncode == 1
    _one_error_line(short, 'Setting parameter failed: ', 'expected 18')
    restored = _cli(
        ros_env, 'mask', 'set', '/seqslam_node', '--file', str(tmp_path / 'saved.yaml')
    )
    assert restored.returncode == 0, restored.stderr
    assert _cli(ros_env, 'param', 'get', '/seqslam_node', 'mask').stdout == got.stdout

    absent = _cli(ros_env, 'param', 'get', '/no_such_node', 'mask', '--timeout', '0.5')
    assert absent.returncode == 1 and absent.stdout == ''
    _one_error_line(absent, 'Node not found', '/no_such_node')
    unreadable = _cli(
        ros_env, 'mask', 'set', '/seqslam_node', '--file', str(tmp_path / 'missing.npy')
    )
    assert unreadable.returncode == 2
    _one_error_line(unreadable, 'missing.npy')
