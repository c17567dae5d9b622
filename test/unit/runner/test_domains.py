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
One ROS domain per checkout.

Claims kept in the venv and in the registry beside the lock files, never handed to a test;
ROS_DOMAIN_ID wins. The registry is a tmp folder here (``LOCK_DIR`` patched), but for the test on
this checkout's own claim.
"""

from __future__ import annotations

from pathlib import Path
import shutil
import subprocess
import sys

import pytest
from salience_ros.runner import dds, domains
from salience_ros.runner.dds import claim_holder, DOMAIN_FILE, release_domain_id, reserve_domain_id
from salience_ros.runner.domains import attach_lines, checkout_domain_id, command_domain
from support.paths import REPO_ROOT


@pytest.fixture
def registry(tmp_path, monkeypatch) -> Path:
    """
    Return a registry of its own, and ids 1..3 only (so a few claims fill it).

    None of its ids is held by this process (the session's own reservations are in the real one).
    """
    monkeypatch.setattr(dds, 'LOCK_DIR', tmp_path / 'registry')
    monkeypatch.setattr(dds, '_held_locks', {})
    monkeypatch.setattr(dds, 'RESERVED_DOMAIN_IDS', range(1, 4))
    monkeypatch.setattr(domains, 'RESERVED_DOMAIN_IDS', range(1, 4))
    return tmp_path / 'registry'


def _venv(root: Path, name: str) -> Path:
    (root / name).mkdir()
    return (root / name).resolve()


def test_each_checkout_keeps_one_id_and_two_checkouts_get_two(tmp_path, registry):
    first, second = _venv(tmp_path, 'a'), _venv(tmp_path, 'b')
    mine = checkout_domain_id(first)
    assert checkout_domain_id(first) == mine and (first / DOMAIN_FILE).read_text() == f'{mine}\n'
    theirs = checkout_domain_id(second)
    assert theirs != mine and claim_holder(mine) == first and claim_holder(theirs) == second
    # the registry cleared (a reboot): the venv's file keeps the id, claimed again
    shutil.rmtree(registry)
    assert checkout_domain_id(second) == theirs and claim_holder(theirs) == second
    # the venv made again in the same place: the registry gives its id back
    assert checkout_domain_id(first) == mine
    shutil.rmtree(first)
    first.mkdir()
    assert checkout_domain_id(first) == mine
    # a copied venv names an id another checkout claimed: it gets one of its own
    copy = _venv(tmp_path, 'copy')
    shutil.copy(second / DOMAIN_FILE, copy / DOMAIN_FILE)
    assert checkout_domain_id(copy) not in (mine, theirs)
    with pytest.raises(RuntimeError, match='no ROS domain id in 1..101 left .* set ROS_DOMAIN_ID'):
        checkout_domain_id(_venv(tmp_path, 'fourth'))
    # a deleted venv's claim is stale: its id is free again
    shutil.rmtree(copy)
    assert checkout_domain_id(tmp_path / 'fourth') not in (mine, theirs)


def test_reservations_skip_claimed_ids_and_claims_skip_held_ones(tmp_path, registry):
    held = reserve_domain_id(timeout=0.0)
    try:
        claimed = checkout_domain_id(_venv(tmp_path, 'a'))
        assert claimed != held  # a test holds it now
    finally:
        release_domain_id(held)
    other = checkout_domain_id(_venv(tmp_path, 'b'))
    free = ({1, 2, 3} - {claimed, other}).pop()
    reserved = reserve_domain_id(timeout=0.0)
    try:
        assert reserved == free
        with pytest.raises(RuntimeError, match='no free ROS domain id'):
            reserve_domain_id(timeout=0.0)
    finally:
        release_domain_id(reserved)


def test_this_checkouts_claim_is_never_reserved(monkeypatch):
    if sys.prefix == sys.base_prefix:
        pytest.skip('the tests run outside a venv: no checkout claim')
    mine = checkout_domain_id()
    assert claim_holder(mine) == Path(sys.prefix).resolve()
    monkeypatch.setattr(dds, 'RESERVED_DOMAIN_IDS', range(mine, mine + 1))
    with pytest.raises(RuntimeError, match='no free ROS domain id'):
        reserve_domain_id(timeout=0.0)


def test_ros_domain_id_wins_and_a_bad_one_is_named(registry):
    assert command_domain({'ROS_DOMAIN_ID': ' 7 '}) == (7, 'ROS_DOMAIN_ID')
    for text in ('abc', '500', '-1'):
        with pytest.raises(ValueError, match=f'^ROS_DOMAIN_ID={text}: ROS domain id must'):
            command_domain({'ROS_DOMAIN_ID': text})


def test_attach_lines_name_the_domain_and_the_commands():
    own = attach_lines(17, 'checkout', regions=18)
    assert "ROS domain 17 (this checkout's)" in own[0] and 'ROS_DOMAIN_ID=' not in own[1]
    assert 'salience-ros topic echo /place_match ' in own[1]
    assert 'salience-ros param set /seqslam_node mask "[w1, ..., w18]"' in own[1]
    given = attach_lines(42, 'ROS_DOMAIN_ID', regions=4, keep_alive=True)
    assert 'until Ctrl-C (--keep-alive)' in given[0]
    assert given[1].count('ROS_DOMAIN_ID=42 ') == 2 and '[w1, ..., w4]' in given[1]


def test_processes_reserving_at_once_get_distinct_ids_none_a_checkouts():
    hold = (
        'import sys\nfrom salience_ros.runner.dds import reserve_domain_id\n'
        'print(reserve_domain_id(), flush=True)\nsys.stdin.read()\n'
    )
    holders = [
        subprocess.Popen(
            [sys.executable, '-c', hold],
            cwd=REPO_ROOT,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        for _ in range(8)
    ]
    try:
        ids = [int(holder.stdout.readline()) for holder in holders]
    finally:
        for holder in holders:
            holder.stdin.close()
            holder.wait(timeout=30)
    assert len(set(ids)) == 8, sorted(ids)
    assert all(claim_holder(i) is None for i in ids)
