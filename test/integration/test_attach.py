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
A running graph reached from another shell, as a user does it.

``run --keep-alive`` started from the installed command in a folder outside the checkout with a
plain environment, then ``scripts/venv-run salience-ros topic|param`` in a second process; one ROS
domain per checkout.

The keep-alive graph runs on a private reserved domain (its ``ROS_DOMAIN_ID`` passed to both
sides), so a user's graph on this checkout's domain is never disturbed. The checkout-domain path
(no ``ROS_DOMAIN_ID`` at all) runs from a throwaway venv of its own: another checkout, as far as
the claims go.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys

import pytest
from salience_ros.io.bags import jazzy_typestore, open_bag
from salience_ros.runner.dds import claim_holder, DOMAIN_FILE, read_domain_file
from support.paths import REPO_ROOT
from support.run_bags import demo_slice

VENV_RUN = REPO_ROOT / 'scripts' / 'venv-run'
IN_VENV = sys.prefix != sys.base_prefix
needs_venv = pytest.mark.skipif(
    not IN_VENV, reason='the tests run outside a venv (scripts/venv-run makes one)'
)
#: A valid 3 x 6 mask whose weights float32 holds exactly (the recorded /salience/mask message is
#: float32).
MASK = [0.0, 0.5, 1.0, 1.0, 0.5, 0.0, 0.25, 1.0, 2.0, 2.0, 1.0, 0.25, 0.0, 0.5, 1.0, 1.0, 0.5, 0.0]


def _plain_env(**extra: str) -> dict[str, str]:
    """
    Return a login shell's environment: none of venv-run's or the tests' DDS variables.

    The venv these tests run in.
    """
    env = {
        'PATH': '/usr/bin:/bin',
        'HOME': os.environ.get('HOME', '/tmp'),
        'SALIENCE_VENV': sys.prefix,
    }
    env |= {name: os.environ[name] for name in ('TMPDIR', 'LANG') if name in os.environ}
    return env | extra


def _venv_run(env, *argv: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(VENV_RUN), *argv], env=env, cwd='/', capture_output=True, text=True, timeout=timeout
    )


@contextmanager
def _sigint_reaches_children():
    """
    Start children with SIGINT at its default while inside.

    Also when pytest inherited it ignored (a background job).
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@needs_venv
def test_venv_run_shells_of_one_checkout_share_a_domain_and_ros_domain_id_wins():
    env = _plain_env()
    first, second = (_venv_run(env, 'printenv', 'ROS_DOMAIN_ID') for _ in range(2))
    assert first.returncode == 0 and second.returncode == 0, first.stderr + second.stderr
    domain = int(first.stdout)
    assert (
        second.stdout == first.stdout
        and read_domain_file(Path(sys.prefix) / DOMAIN_FILE) == domain
    )
    assert claim_holder(domain) == Path(sys.prefix).resolve()
    given = _venv_run(env | {'ROS_DOMAIN_ID': '7'}, 'printenv', 'ROS_DOMAIN_ID')
    assert given.stdout == '7\n'


@needs_venv
@pytest.mark.ros
@pytest.mark.slow
def test_a_kept_alive_graph_is_reached_from_another_shell(tmp_path, ros_domain_id, processes):
    """
    One graph for all.

    Echo, param set/get, a refused value, the mask update shown, Ctrl-C ends it, exit 0.
    """
    salience_ros = Path(sys.prefix) / 'bin' / 'salience-ros'
    shell = _plain_env(ROS_DOMAIN_ID=str(ros_domain_id))
    with _sigint_reaches_children():
        run = processes.start(
            [str(salience_ros), 'run', '--keep-alive', '--rate', '8', '--quiet'],
            env=shell,
            cwd=tmp_path,
            name='run',
        )
    line = run.wait_for_line(r'^graph on ROS domain', timeout=60)
    assert f'graph on ROS domain {ros_domain_id} (ROS_DOMAIN_ID)' in line
    assert (
        f'{sys.prefix}/share/salience_ros/config/fastdds_localhost.xml' in line
    )  # the installed profile
    run.wait_for_line(r'^attach from another shell until Ctrl-C', timeout=60)
    hint = run.wait_for_line(r'topic echo /place_match ', timeout=5)
    assert f'ROS_DOMAIN_ID={ros_domain_id} ' in hint and 'param set /seqslam_node mask' in hint

    echo = _venv_run(
        shell, 'salience-ros', 'topic', 'echo', '/place_match/candidates', '--count', '3'
    )
    assert echo.returncode == 0, echo.stderr
    assert echo.stdout.count('\n---\n') == 3 and echo.stdout.startswith('header:\n'), echo.stdout
    run.wait_for_line(r'^the bag is done; the nodes stay up', timeout=60)
    assert re.search(r'^300/300 query frames answered over DDS', run.output, re.M), run.output
    written = run.wait_for_line(r'^wrote .*pr_curve.png', timeout=5)
    folder = tmp_path / Path(written.split()[-1]).parent
    assert folder.parent == tmp_path / 'out' and folder.name.startswith(
        'run-'
    )  # the default, in the cwd

    text = '[' + ', '.join(repr(w) for w in MASK) + ']'
    accepted = _venv_run(shell, 'salience-ros', 'param', 'set', '/seqslam_node', 'mask', text)
    assert (accepted.returncode, accepted.stdout) == (0, 'Set parameter successful\n'), (
        accepted.stderr
    )
    run.wait_for_line(r'\[seqslam\].*mask updated from mask: \[0\.0, 0\.5, 1\.0', timeout=10)
    got = _venv_run(shell, 'salience-ros', 'param', 'get', '/seqslam_node', 'mask')
    assert got.stdout == f"Double values are: array('d', {MASK!r})\n", got.stderr
    refused = _venv_run(
        shell, 'salience-ros', 'param', 'set', '/seqslam_node', 'mask', '[1.0, 2.0]'
    )
    assert (refused.returncode, refused.stdout) == (1, '')
    assert refused.stderr.strip() == (
        'Setting parameter failed: mask rejected, old mask kept: mask has 2 weights, '
        'expected 18 (one per region)'
    ), refused.stderr

    run.signal(signal.SIGINT)  # Ctrl-C: to the run's process group
    assert run.wait(timeout=60) == 0, run.output
    assert (
        'SIGINT: the nodes are stopped; recording finalised' in run.output
        and 'Traceback' not in run.output
    )
    with open_bag(folder / 'place_match') as bag:
        store = jazzy_typestore()
        masks = [
            list(store.deserialize_cdr(raw, kind).data)
            for _, kind, _, raw in bag.messages(['/salience/mask'])
        ]
        assert bag.topics['/place_match/candidates'].count == 300
    assert masks[0] == [1.0] * 18 and masks[-1] == MASK  # recorded on while kept alive
    assert (folder / 'templates.npz').is_file()


@pytest.fixture
def other_checkout(tmp_path) -> Iterator[Path]:
    """
    Yield a throwaway venv running this checkout's code.

    A checkout of its own as far as domain claims go (removed afterwards, so its claim is stale at
    once).
    """
    venv = tmp_path / 'venv'
    subprocess.run(
        [sys.executable, '-m', 'venv', '--without-pip', str(venv)], check=True, timeout=60
    )
    site = next(venv.glob('lib/python*/site-packages'))
    (site / 'salience_ros_tests.pth').write_text(
        ''.join(f'{p}\n' for p in sys.path if p.endswith('site-packages'))
    )
    try:
        yield venv
    finally:
        shutil.rmtree(venv)


@needs_venv
@pytest.mark.ros
@pytest.mark.slow
def test_without_ros_domain_id_a_run_is_on_its_checkouts_domain(
    tmp_path, other_checkout, ros_env, processes
):
    """
    Its own id, not this checkout's.

    A second shell of it attaches, a second run there is refused.
    """
    python = str(other_checkout / 'bin' / 'python')
    env = {k: v for k, v in ros_env.items() if k != 'ROS_DOMAIN_ID'}
    bag = demo_slice(tmp_path / 'bag', 0, 40, poses=False)
    arguments = ['run', '--bag', str(bag), '--reference-frames', '20', '--quiet']
    with _sigint_reaches_children():
        run = processes.start(
            [
                python,
                '-m',
                'salience_ros.cli',
                *arguments,
                '--keep-alive',
                '--out',
                str(tmp_path / 'first'),
            ],
            env=env,
            cwd=REPO_ROOT,
            name='run',
        )
    line = run.wait_for_line(r'^graph on ROS domain', timeout=60)
    domain = read_domain_file(other_checkout / DOMAIN_FILE)
    assert f"graph on ROS domain {domain} (this checkout's)" in line
    assert domain != read_domain_file(Path(sys.prefix) / DOMAIN_FILE)
    assert claim_holder(domain) == other_checkout.resolve()
    hint = run.wait_for_line(r'topic echo /place_match ', timeout=60)
    assert 'ROS_DOMAIN_ID=' not in hint
    run.wait_for_line(r'^the bag is done', timeout=60)

    def cli(*argv):
        return subprocess.run(
            [python, '-m', 'salience_ros.cli', *argv],
            env=env,
            cwd=REPO_ROOT,
            capture_output=True,
            text=True,
            timeout=60,
        )

    # --timeout 10: discovery takes longer than ros2cli's 2 s on a loaded machine
    got = cli('param', 'get', '/seqslam_node', 'mask_rows', '--timeout', '10')
    assert got.stdout == 'Integer value is: 3\n', got.stdout + got.stderr
    second = cli(*arguments, '--out', str(tmp_path / 'second'))
    assert second.returncode == 2 and not (tmp_path / 'second').exists(), (
        second.stdout + second.stderr
    )
    assert second.stderr.startswith(
        f"salience-ros run: error: ROS domain {domain} (this checkout's) is in use by "
        f'another salience-ros run (pid {run.pid})'
    ), second.stderr
    run.signal(signal.SIGINT)
    assert run.wait(timeout=60) in (0, 1), (
        run.output
    )  # no ground truth: unscored, exit 0 (1: frames lost)
