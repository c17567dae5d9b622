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
``runner/checks.py``.

Run arguments refused before anything starts, ``-p`` values typed as rcl types them, parameter
files and ``-p`` held to the run's nodes by io's one checker (no DDS), and the domain locks of
``runner/dds.py``.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from salience_ros.io.parameter_files import value_from_text
from salience_ros.runner import dds
from salience_ros.runner.checks import (
    check_number,
    check_output_folder,
    check_overrides,
    check_run_parameters,
    RunArgumentError,
)
from salience_ros.runner.dds import (
    DomainBusyError,
    lock_run_domain,
    release_domain_id,
    reserve_domain_id,
)
from support.paths import REPO_ROOT


@pytest.mark.parametrize(
    'text, typed',
    [
        ('10', 10),
        ('0x10', 16),
        ('-3', -3),
        ('1e3', 1000.0),
        ('2.5', 2.5),
        ('true', True),
        ('yes', True),
        ('Off', False),
        ('abc', 'abc'),
        ("'10'", '10'),
        ('[1.0, 2.0]', [1.0, 2.0]),
        ('[1, 2]', [1, 2]),
        ("['/a']", ['/a']),
    ],
)
def test_values_are_typed_as_rcl_types_them(text, typed):
    value = value_from_text(text)
    assert value == typed and type(value) is type(typed)


def test_overrides_are_checked_against_the_nodes_parameters():
    assert [
        (s.name, s.value)
        for s in check_overrides(['ds:=10', 'match_threshold:=0.5', 'offsets_deg:=[0.0, 180.0]'])
    ] == [('ds', 10), ('match_threshold', 0.5), ('offsets_deg', [0.0, 180.0])]
    for text, reason in [
        ('ds:=0', '1..1000'),
        ('ds:=abc', "must be an integer, got 'abc'"),
        ('vmin:=1', 'must be a double'),
        ('garbage', 'NAME:=VALUE'),
        ('dss:=3', r'dss is not a parameter of seqslam_node \(did you mean ds\?\)'),
        ('map_path:=m.npz', 'OUT/'),
        ('mask:=[1, 1]', 'double array'),
        ('contrast_std_floor:=nan', '0..100'),
        ('map_load_failure:=x', 'must be one of refuse, empty'),
        ('camera_node:frame_width:=48', 'passes -p to seqslam_node only'),
        ('mask:=[1, 2.0]', 'mixes types'),
    ]:
        with pytest.raises(RunArgumentError, match=reason):
            check_overrides([text])


RUN = ['seqslam_node', 'camera_node']


def test_a_runs_parameter_files_are_held_to_its_nodes(tmp_path):
    good = tmp_path / 'good.yaml'
    good.write_text(
        '/**:\n  ros__parameters:\n    use_sim_time: true\n    ds: 8\nseqslam_node:\n  '
        'ros__parameters:\n'
        '    vmax: 1e0\ncamera_node:\n  ros__parameters:\n    frame_width: 48\n'
    )
    later = tmp_path / 'later.yaml'
    later.write_text('/*:\n  ros__parameters:\n    template_learning: true\n')
    seqslam = check_run_parameters([good, later], ['ds:=12'], RUN)
    assert (seqslam['ds'], seqslam['vmax'], seqslam['template_learning']) == (12, 1.0, True)
    assert seqslam['vmin'] == 0.8  # the shipped value
    empty = tmp_path / 'empty.yaml'
    empty.write_text('')
    assert check_run_parameters([empty], [], RUN)['ds'] == 20
    for text, reason in [
        (
            'seqslam_node:\n  ros__parameters:\n    dss: 3\n',
            "section 'seqslam_node': dss is not a parameter",
        ),
        ('seqslam_node:\n  ds: 3\n', "section 'seqslam_node' has no ros__parameters mapping"),
        (
            'learner_node:\n  ros__parameters:\n    seed: 3\n',
            r"section 'learner_node' names no node of the run \(seqslam_node, camera_node\): "
            r'learner_node runs '
            r'with --learn$',
        ),
        (
            '/robot/seqslam_node:\n  ros__parameters:\n    ds: 3\n',
            "section '/robot/seqslam_node' names no node",
        ),
        (
            '/**:\n  ros__parameters:\n    nope: 3\n',
            'nope is not a parameter of any node of the run',
        ),
        (
            '/**:\n  ros__parameters:\n    rate: 3.0\n',
            'rate is not a parameter of any node of the run',
        ),
        ('camera_node:\n  ros__parameters:\n    frame_width: 2\n', r'4\.\.1024'),
        ('/**:\n  ros__parameters:\n    mode: mapping\n', 'mode must be one of localise, map'),
        (
            '/*:\n  ros__parameters:\n    use_sim_time: false\n',
            'use_sim_time: run replays with /clock',
        ),
        ('- a\n', 'sections'),
    ]:
        bad = tmp_path / 'bad.yaml'
        bad.write_text(text)
        with pytest.raises(RunArgumentError, match=reason) as error:
            check_run_parameters([bad], [], RUN)
        assert str(error.value).startswith(f'--params-file {bad}: ')
    with pytest.raises(
        RunArgumentError,
        match=r'--params-file .*missing\.yaml: cannot read parameter file: No such',
    ):
        check_run_parameters([tmp_path / 'missing.yaml'], [], RUN)


def test_numbers_and_the_output_folder(tmp_path):
    check_number('--rate', 0.5, strict=True)
    for value in (0.0, -1.0, float('nan'), float('inf')):
        with pytest.raises(RunArgumentError, match='--rate must be a finite number > 0'):
            check_number('--rate', value, strict=True)
    check_output_folder(tmp_path / 'new' / 'deeper')
    (tmp_path / 'old' / 'templates.npz').parent.mkdir()
    (tmp_path / 'old' / 'templates.npz').write_bytes(b'')
    with pytest.raises(RunArgumentError, match='previous recording'):
        check_output_folder(tmp_path / 'old')
    (tmp_path / 'file').write_text('')
    with pytest.raises(RunArgumentError, match='not a folder'):
        check_output_folder(tmp_path / 'file' / 'out')


def test_a_domain_another_run_holds_is_refused_naming_it_and_skipped_by_reservations(monkeypatch):
    domain = reserve_domain_id(run=True)
    release_domain_id(domain)  # free now: another process takes it for its run
    holder = subprocess.Popen(
        [
            sys.executable,
            '-c',
            f'from salience_ros.runner.dds import lock_run_domain\n'
            f"lock_run_domain({domain}); print('held', flush=True); input()",
        ],
        cwd=REPO_ROOT,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == 'held'
        with pytest.raises(
            DomainBusyError,
            match=f'ROS domain {domain} is in use by another salience-ros run '
            f'\\(pid {holder.pid}\\)',
        ):
            lock_run_domain(domain)
        with (
            monkeypatch.context() as patch
        ):  # the held id as the only candidate: a run's reservation skips it
            patch.setattr(dds, 'RESERVED_DOMAIN_IDS', range(domain, domain + 1))
            with pytest.raises(RuntimeError, match='no free ROS domain id'):
                reserve_domain_id(timeout=0.0, run=True)
            assert (
                reserve_domain_id(timeout=0.0) == domain
            )  # a test's reservation (no graph) may have it
            release_domain_id(domain)
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    assert lock_run_domain(domain) == domain
    release_domain_id(domain)


def test_a_released_id_rests_while_another_is_free_and_is_taken_when_none_is(monkeypatch):
    first = reserve_domain_id()
    release_domain_id(first)
    second = reserve_domain_id()
    try:
        with monkeypatch.context() as patch:
            others = [i for i in range(1, 102) if i not in (first, second)][:5]
            patch.setattr(dds, 'RESERVED_DOMAIN_IDS', [first, *others])
            other = reserve_domain_id(timeout=0.0)
            assert other != first  # just released: it rests while another id is free
            release_domain_id(other)
            patch.setattr(dds, 'RESERVED_DOMAIN_IDS', [first])
            assert reserve_domain_id(timeout=0.0) == first  # the only free id is handed out
            release_domain_id(first)
    finally:
        release_domain_id(second)
