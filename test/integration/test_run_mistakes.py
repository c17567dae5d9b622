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
`salience-ros run` against the mistakes a new user makes, through the real command.

Subprocesses, real bags cut from the demo route, real DDS.

Each mistake is refused before any node starts: exit 2, one line ``salience-ros run: error: ...``
naming the argument or file, no traceback, nothing left behind (no output folder). A parameter only
the node can judge is the node's one line, exit 2. Runs that must work (the same bag twice, a bag
folder without metadata.yaml) work; frames lost before the matcher are reported and never scored
wrongly; two runs on one domain never corrupt each other's counts.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
import re
import subprocess
import sys
import time

import numpy as np
import pytest
from salience_ros.io.bags import jazzy_typestore, open_bag
from salience_ros.io.ground_truth import frame_positions
from salience_ros.io.maps import load_map
from salience_ros.io.parameters import default_parameters
from support.paths import REPO_ROOT
from support.run_bags import demo_slice

pytestmark = [pytest.mark.ros]

FRAMES = 60


@pytest.fixture(scope='module')
def bags(tmp_path_factory) -> dict[str, Path]:
    """
    Cut the bags of the tests from the demo route, and the files to refuse.

    REF (frames 0-59 of the route's first traverse) and QRY (the first 60 of the foggy second one),
    with ground truth; SKIPPY (REF with 5 frames the camera skips); BARE (QRY without ground
    truth); NOMETA (BARE's mcap in a folder without metadata.yaml); POSES (QRY's poses only); files
    to refuse.
    """
    root = tmp_path_factory.mktemp('run_bags')
    made = {
        'ref': demo_slice(root / 'ref', 0, FRAMES),
        'qry': demo_slice(root / 'qry', 300, FRAMES),
        'skippy': demo_slice(root / 'skippy', 0, FRAMES, bogus=(10, 20, 30, 40, 50)),
        'bare': demo_slice(root / 'bare', 300, FRAMES, poses=False),
        'poses': demo_slice(root / 'poses', 300, FRAMES, images=False),
    }
    (root / 'nometa').mkdir()
    (root / 'nometa' / 'bare.mcap').write_bytes((made['bare'] / 'bare.mcap').read_bytes())
    made['nometa'] = root / 'nometa'
    (root / 'empty').mkdir()
    made['empty'] = root / 'empty'
    files = {
        'text': 'hello\n',
        'dss.yaml': 'seqslam_node:\n  ros__parameters:\n    dss: 3\n',
        'dsabc.yaml': 'seqslam_node:\n  ros__parameters:\n    ds: abc\n',
        'broken.yaml': 'seqslam_node: [\n',
        'foo.yaml': 'foo_node:\n  ros__parameters:\n    ds: 3\n',
        'flat.yaml': 'seqslam_node:\n  ds: 3\n',
        'owned.yaml': '/**:\n  ros__parameters:\n    frame_topic: frames\n',
        'good.yaml': 'seqslam_node:\n  ros__parameters:\n    ds: 10\n',
        'wild.yaml': '/**:\n  ros__parameters:\n    ds: 10\n    frame_width: 48\n',
        'nope.yaml': '/**:\n  ros__parameters:\n    ds: 10\n    nope: 3\n',
        'ns.yaml': '/robot/seqslam_node:\n  ros__parameters:\n    ds: 10\n',
    }
    for name, text in files.items():
        (root / name).write_text(text)
        made[name.replace('.', '_')] = root / name
    previous = root / 'previous'
    (previous / 'place_match').mkdir(parents=True)
    made['previous'] = previous
    return made


def _run(arguments, env, *, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, '-m', 'salience_ros.cli', 'run', '--quiet', *arguments],
        cwd=REPO_ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _refused(result, *naming: str) -> str:
    """
    Return the one error line of a refused run, checked.

    Exit 2, no traceback, naming each of ``naming``.
    """
    output = result.stdout + result.stderr
    assert result.returncode == 2, output
    assert 'Traceback' not in output and 'terminate called' not in output, output
    # the runner's own lines; "  [node] ..." are the nodes' log lines it shows
    errors = [
        line for line in result.stderr.splitlines() if line.strip() and not line.startswith('  [')
    ]
    assert len(errors) == 1 and errors[0].startswith('salience-ros run: error: '), output
    for name in naming:
        assert name in errors[0], (name, errors[0])
    return errors[0]


def _refuse(constant):
    raise ValueError(f'not strict JSON: {constant}')


def _answered(stdout: str) -> tuple[int, int]:
    answered, queries = re.search(r'(\d+)/(\d+) query frames answered', stdout).groups()
    return int(answered), int(queries)


def _figures(stdout: str, name: str) -> list[float]:
    row = next(line for line in stdout.splitlines() if line.startswith(name + ' '))
    return [float(v) for v in row.split()[1:4]]


# -- refused before any node starts
# -----------------------------------------------------------------

# (id, arguments with {bag} placeholders, what the error line must name)
BEFORE_START = [
    ('rate-zero', ['--rate', '0'], ['--rate']),
    ('rate-negative', ['--rate', '-3'], ['--rate']),
    ('rate-nan', ['--rate', 'nan'], ['--rate']),
    ('rate-inf', ['--rate', 'inf'], ['--rate']),
    (
        'reference-frames-negative',
        ['--reference-frames=-5', '--bag', '{qry}'],
        ['--reference-frames'],
    ),
    (
        'reference-frames-all',
        ['--reference-frames', '60', '--bag', '{qry}'],
        ['--reference-frames', 'nothing to match'],
    ),
    (
        'reference-frames-and-bag-disagree',
        ['--reference-frames', '10', '--reference-bag', '{ref}', '--bag', '{qry}'],
        ['--reference-frames', '--reference-bag'],
    ),
    ('tolerance-negative', ['--tolerance-m', '-1'], ['--tolerance-m']),
    ('tolerance-nan', ['--tolerance-m', 'nan'], ['--tolerance-m']),
    ('learn-negative', ['--learn', '-1'], ['--learn']),
    (
        'learn-without-ground-truth',
        ['--learn', '2', '--bag', '{bare}'],
        ['--bag', '/ground_truth/pose'],
    ),
    ('bag-missing', ['--bag', '{root}/missing'], ['--bag', 'missing', 'no such bag']),
    (
        'reference-bag-missing',
        ['--reference-bag', '{root}/missing'],
        ['--reference-bag', 'missing'],
    ),
    ('bag-empty-folder', ['--bag', '{empty}'], ['--bag', 'empty']),
    ('bag-text-file', ['--bag', '{text}'], ['--bag', 'text']),
    ('bag-without-images', ['--bag', '{poses}'], ['--bag', '/camera/image_raw']),
    ('no-reference-pass', ['--bag', '{nometa}'], ['--reference-frames']),
    ('p-out-of-range', ['-p', 'ds:=0'], ['-p ds:=0', '1..1000']),
    ('p-wrong-type', ['-p', 'ds:=abc'], ['-p ds:=abc', 'integer']),
    ('p-int-for-double', ['-p', 'vmin:=1'], ['-p vmin:=1', 'double']),
    ('p-int-array-for-doubles', ['-p', 'mask:=[1,1,1]'], ['mask', 'double array']),
    ('p-garbage', ['-p', 'garbage'], ['-p garbage', 'NAME:=VALUE']),
    ('p-unknown', ['-p', 'no_such_param:=3'], ['no_such_param']),
    ('p-threshold-negative', ['-p', 'match_threshold:=-1.0'], ['match_threshold']),
    ('p-map-path', ['-p', 'map_path:=/tmp/m.npz'], ['map_path']),
    (
        'p-reference-frames',
        ['-p', 'reference_frames:=5'],
        ['reference_frames', '--reference-frames'],
    ),
    ('p-mode-unknown', ['-p', 'mode:=mapping'], ['mode', 'localise, map']),
    (
        'params-file-missing',
        ['--params-file', '{root}/missing.yaml'],
        ['--params-file', 'missing.yaml'],
    ),
    ('params-file-unknown-parameter', ['--params-file', '{dss_yaml}'], ['dss.yaml', 'dss']),
    ('params-file-wrong-type', ['--params-file', '{dsabc_yaml}'], ['dsabc.yaml', 'ds', 'integer']),
    ('params-file-broken-yaml', ['--params-file', '{broken_yaml}'], ['broken.yaml']),
    ('params-file-unknown-node', ['--params-file', '{foo_yaml}'], ['foo.yaml', 'foo_node']),
    ('params-file-no-ros-parameters', ['--params-file', '{flat_yaml}'], ['flat.yaml']),
    ('params-file-run-owned', ['--params-file', '{owned_yaml}'], ['owned.yaml', 'frame_topic']),
    (
        'params-file-wildcard-unknown',
        ['--params-file', '{nope_yaml}'],
        ["nope.yaml: section '/**': nope is not a parameter of any node of the run"],
    ),
    (
        'params-file-namespaced',
        ['--params-file', '{ns_yaml}'],
        [
            "ns.yaml: section '/robot/seqslam_node' names no node of the run (seqslam_node, "
            'camera_node)'
        ],
    ),
    ('out-is-a-file', ['--out', '{text}'], ['--out', 'not a folder']),
    ('out-below-a-file', ['--out', '{text}/run'], ['--out', 'not a folder']),
    ('out-holds-a-recording', ['--out', '{previous}'], ['--out', 'previous recording']),
    ('ros-args', ['--ros-args', '-p', 'ds:=3'], ['--ros-args']),
    ('json-is-a-folder', ['--json', '{root}'], ['--json', 'is a folder']),
    ('json-below-a-file', ['--json', '{text}/run.json'], ['--json', 'not a folder']),
    (
        'json-is-a-run-output',
        ['--json', '{out}/place_match'],
        ['--json', "one of the run's own outputs"],
    ),
]


@pytest.mark.parametrize(
    'arguments, naming', [case[1:] for case in BEFORE_START], ids=[c[0] for c in BEFORE_START]
)
def test_a_mistake_is_one_line_and_exit_2_before_any_node_starts(
    bags, tmp_path, ros_env, arguments, naming
):
    out = tmp_path / 'out'
    values = {name: str(path) for name, path in bags.items()} | {
        'root': str(bags['ref'].parent),
        'out': str(out),
    }
    arguments = [a.format(**values) for a in arguments]
    extra = (
        []
        if {'--bag', '--reference-bag'} & set(arguments)
        else ['--reference-bag', str(bags['ref']), '--bag', str(bags['qry'])]
    )
    extra += [] if '--rate' in arguments else ['--rate', '5']
    extra += [] if '--out' in arguments else ['--out', str(out)]
    result = _run(extra + arguments, ros_env)
    line = _refused(result, *naming)
    assert 'graph on ROS domain' not in result.stdout, line  # no node started
    assert not out.exists(), line  # nothing left behind


@pytest.mark.parametrize(
    'env_value, naming', [('abc', 'ROS_DOMAIN_ID=abc'), ('500', 'ROS_DOMAIN_ID=500')]
)
def test_a_wrong_ros_domain_id_is_refused(bags, tmp_path, ros_env, env_value, naming):
    result = _run(
        [
            '--reference-bag',
            str(bags['ref']),
            '--bag',
            str(bags['qry']),
            '--out',
            str(tmp_path / 'out'),
        ],
        ros_env | {'ROS_DOMAIN_ID': env_value},
    )
    _refused(result, naming)
    assert not (tmp_path / 'out').exists()


@pytest.mark.slow
@pytest.mark.parametrize(
    'overrides, naming',
    [
        (['-p', 'vmin:=2.0', '-p', 'vmax:=1.0'], 'vmin 2.0 must not exceed vmax'),
        (['-p', 'mask:=[1.0, 1.0]'], 'mask'),
    ],
    ids=['vmin-above-vmax', 'mask-of-two-regions'],
)
def test_a_parameter_only_the_node_can_judge_is_its_one_line_and_exit_2(
    bags, tmp_path, ros_env, overrides, naming
):
    out = tmp_path / 'out'
    result = _run(
        [
            '--reference-bag',
            str(bags['ref']),
            '--bag',
            str(bags['qry']),
            '--out',
            str(out),
            *overrides,
        ],
        ros_env,
    )
    line = _refused(result, 'seqslam_node refused to start', naming)
    assert not out.exists(), line


# -- runs that must work
# ------------------------------------------------------------------------------


@pytest.mark.slow
def test_the_same_bag_as_reference_and_query(bags, tmp_path, ros_env):
    """
    Also a ``--params-file`` of one ``/**`` section for the whole graph.

    Ds 10 (not the shipped 20) in seqslam_node, frame_width 48 in camera_node, each node taking the
    names it has.
    """
    assert default_parameters('seqslam_node')['ds'] == 20
    result = _run(
        [
            '--reference-bag',
            str(bags['qry']),
            '--bag',
            str(bags['qry']),
            '--rate',
            '5',
            '--out',
            str(tmp_path / 'out'),
            '--params-file',
            str(bags['wild_yaml']),
        ],
        ros_env,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert _answered(result.stdout) == (FRAMES, FRAMES)
    assert 'ds 10,' in result.stderr and '-> /salience/frame 48x' in result.stderr, result.stderr
    recall_at_100p, auc, recall_at_1 = _figures(result.stdout, 'qry')
    # each frame finds itself once its sequence is whole: the first ds - 1 are partial (no score, a
    # miss)
    whole = (FRAMES - (10 - 1)) / FRAMES
    assert 0.9 * whole < recall_at_1 <= whole and recall_at_100p <= 1.0


@pytest.mark.slow
def test_a_bag_folder_without_metadata_yaml_and_without_ground_truth(bags, tmp_path, ros_env):
    """
    Item 6: an mcap copied into a folder of its own is replayed and counted.

    Its frames have no ground truth while REF's have: said so, no figures (not recall 0.000 from
    query frames without positions).
    """
    result = _run(
        [
            '--reference-bag',
            str(bags['ref']),
            '--bag',
            str(bags['nometa']),
            '--rate',
            '5',
            '--out',
            str(tmp_path / 'out'),
            '--json',
            str(tmp_path / 'run.json'),
        ],
        ros_env,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert _answered(result.stdout) == (FRAMES, FRAMES)
    assert (
        'no ground truth for the query frames' in result.stdout and 'recall@' not in result.stdout
    ), result.stdout
    document = json.loads((tmp_path / 'run.json').read_text(), parse_constant=_refuse)  # strict
    assert [document[k] for k in ('recall_at_100p', 'auc', 'recall_at_1')] == [None, None, None], (
        document
    )
    assert (document['queries'], document['answered'], document['exit_status']) == (
        FRAMES,
        FRAMES,
        0,
    )
    assert document['unscored'].startswith('no ground truth for the query frames')


@pytest.mark.slow
def test_no_query_frame_answered_says_so(bags, tmp_path, ros_env):
    """
    Item 10.

    Not "no ground truth in the bag" when the bag has ground truth but nothing was answered.
    """
    result = _run(
        [
            '--bag',
            str(bags['qry']),
            '--reference-frames',
            '0',
            '--rate',
            '5',
            '--out',
            str(tmp_path / 'out'),
        ],
        ros_env,
    )
    assert result.returncode == 1, result.stdout + result.stderr  # query frames without an answer
    assert '0/60 query frames answered' in result.stdout
    assert (
        'no query frame was answered' in result.stdout and 'no ground truth' not in result.stdout
    )


# -- frames lost before the matcher
# -------------------------------------------------------------------


def _honest_figures(
    out: Path, reference: Path, query: Path, tolerance_m: float
) -> tuple[float, int]:
    """
    recall@1 and the answered count recomputed from the recording alone.

    Each candidate's template by the stamps seqslam_node saved, positions by stamp; a template from
    the query pass is never correct, nor a partial sequence (NaN score).
    """
    store = jazzy_typestore()
    with open_bag(out / 'place_match') as bag:
        candidates = [
            store.deserialize_cdr(raw, t)
            for _, t, _, raw in bag.messages(['/place_match/candidates'])
        ]
    template_stamps = load_map(out / 'templates.npz').stamps_ns
    ref, qry = frame_positions(reference), frame_positions(query)
    where = {int(s): p for s, p in zip(ref.stamps_ns, ref.positions)}
    query_at = {int(s): p for s, p in zip(qry.stamps_ns, qry.positions)}
    templates_xy = np.array([where.get(int(s), [np.nan] * 3) for s in template_stamps])
    correct = 0
    for candidate in candidates:
        if math.isnan(candidate.point.y):
            continue  # a partial sequence: never accepted, a miss
        stamp = candidate.header.stamp.sec * 1_000_000_000 + candidate.header.stamp.nanosec
        distance = np.linalg.norm(templates_xy[int(candidate.point.x), :2] - query_at[stamp][:2])
        correct += bool(distance <= tolerance_m)
    reachable = [
        np.nanmin(np.linalg.norm(templates_xy[:, :2] - p[:2], axis=1)) <= tolerance_m
        for p in qry.positions
    ]
    return correct / max(sum(reachable), 1), len(candidates)


@pytest.mark.slow
def test_reference_frames_lost_before_the_matcher_are_reported_and_scores_stay_honest(
    bags, tmp_path, ros_env
):
    """
    Item 4.

    5 reference frames the camera skips make 5 query frames templates (the matcher stores the first
    60 frames it gets): said in one line, and scored by the templates' true places.
    """
    out = tmp_path / 'out'
    result = _run(
        [
            '--reference-bag',
            str(bags['skippy']),
            '--bag',
            str(bags['qry']),
            '--rate',
            '5',
            '--out',
            str(out),
        ],
        ros_env,
    )
    output = result.stdout + result.stderr
    assert result.returncode == 1, output  # 5 query frames were never matched
    assert (
        '5 reference frames were lost before the matcher (templates: 55 of 60' in result.stdout
    ), output
    assert '5 query frames became templates' in result.stdout, output
    assert _answered(result.stdout) == (55, 60)
    recall_at_1 = _figures(result.stdout, 'qry')[2]
    honest, candidates = _honest_figures(out, bags['skippy'], bags['qry'], 5.0)
    assert candidates == 55
    assert recall_at_1 == pytest.approx(honest, abs=0.0015), (recall_at_1, honest)


# -- two runs, one domain
# -----------------------------------------------------------------------------


def _start(arguments, env) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, '-m', 'salience_ros.cli', 'run', '--quiet', *arguments],
        cwd=REPO_ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def _correct_counts(returncode: int, stdout: str, name: str = 'qry') -> None:
    """
    Check the counts a run of QRY after REF can have.

    Every query frame answered at most once (a frame the loaded machine's best-effort camera input
    dropped is reported, exit 1), figures within 0..1.
    """
    answered, queries = _answered(stdout)
    assert queries == FRAMES and FRAMES - 5 <= answered <= FRAMES, stdout
    assert returncode == (0 if answered == queries else 1), stdout
    assert all(0.0 <= v <= 1.0 for v in _figures(stdout, name)), stdout


@pytest.mark.slow
def test_two_runs_on_one_exported_domain_never_corrupt_each_other(bags, tmp_path, ros_env):
    arguments = ['--reference-bag', str(bags['ref']), '--bag', str(bags['qry']), '--rate', '5']
    first = _start(arguments + ['--out', str(tmp_path / 'first')], ros_env)
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / 'first' / 'place_match').exists() and time.monotonic() < deadline:
            time.sleep(0.1)  # the first graph is up and recording
        second = _run(arguments + ['--out', str(tmp_path / 'second')], ros_env)
        line = _refused(second, f'ROS domain {ros_env["ROS_DOMAIN_ID"]}')
        assert 'another salience-ros run' in line or 'already has nodes' in line, line
        assert '[seqslam]' not in second.stderr and not (tmp_path / 'second').exists()
    finally:
        stdout, stderr = first.communicate(timeout=120)
    assert 'Traceback' not in stdout + stderr, stdout + stderr
    _correct_counts(first.returncode, stdout)


@pytest.mark.slow
def test_a_domain_where_other_nodes_are_is_refused_naming_them(bags, tmp_path, ros_env, processes):
    processes.start(
        [
            sys.executable,
            '-m',
            'salience_ros.nodes.camera_node',
            '--ros-args',
            '-r',
            '__node:=intruder',
        ],
        env=ros_env,
        ready='ready:',
        timeout=60,
        name='intruder',
    )
    result = _run(
        [
            '--reference-bag',
            str(bags['ref']),
            '--bag',
            str(bags['qry']),
            '--out',
            str(tmp_path / 'out'),
        ],
        ros_env,
    )
    line = _refused(result, 'already has nodes', '/intruder')
    assert '[seqslam]' not in result.stderr and not (tmp_path / 'out').exists(), line
