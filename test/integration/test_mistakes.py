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
Mistakes a new user makes, through the real commands and nodes.

Subprocesses, real files and bags.

Every case asserts: exit 0 or 2 (never >= 128, never 1 from a traceback), no traceback, and for a
refusal exactly one error line that names the argument or file. The silent-nonsense cases (a 6 x 3
mask on the 3 x 6 grid, ground truth with impossible rows, a truncated JPEG, an unknown parameter,
``--mask ""``, ``--mask`` with ``--mask-file``, positions that do not cover the frames) are refused
now where they used to be scored or written; the output cases are refused before any work (an
unwritable ``--out`` is named even when a later input is bad too).

The command cases need no DDS; the node cases start rclpy (``ros``) on the test's own domain.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
import os
import re
import shutil
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest
from salience_ros.io.image_bags import bag_from_images
from support.images import place_images, revisit
from support.paths import REPO_ROOT

PLACES = 40
MASK18 = ','.join(['1'] * 18)


@pytest.fixture(scope='module')
def data(tmp_path_factory):
    """
    Make the files the mistakes use; the paths by name.

    Image folders (40 places, PNG and JPEG, some cut short), masks, ground-truth and parameter
    files, a bag, an unwritable folder.
    """
    root = tmp_path_factory.mktemp('mistakes')
    images = place_images(PLACES, seed=61, height=64, width=128)
    again = revisit(images, seed=62)
    paths = {'root': root}
    for name, stack, suffix in (
        ('ref', images, '.png'),
        ('qry', again, '.png'),
        ('qry_jpg', again, '.jpg'),
    ):
        folder = root / name
        folder.mkdir()
        for k, image in enumerate(stack):
            cv2.imwrite(str(folder / f'img-{k:04d}{suffix}'), image)
        paths[name] = folder
    for name, source, suffix in (('cut_png', 'qry', '.png'), ('cut_jpg', 'qry_jpg', '.jpg')):
        shutil.copytree(paths[source], root / name)
        victim = root / name / f'img-0020{suffix}'
        victim.write_bytes(victim.read_bytes()[: int(victim.stat().st_size * 0.9)])
        paths[name], paths[f'{name}_file'] = root / name, victim
    np.save(root / 'm63.npy', np.ones((6, 3)))
    np.save(root / 'm36.npy', np.ones((3, 6)))
    (root / 'm63.yaml').write_text('mask:\n' + ''.join('  - [1.0, 1.0, 1.0]\n' for _ in range(6)))
    texts = {
        'gt_negative.csv': 'query,reference\n0,0\n1,-3\n',
        'gt_beyond.csv': 'query,reference\n0,0\n1,40\n',
        'gt_twice.csv': 'query,reference\n3,3\n4,4\n3,5\n',
        'gt_empty.csv': 'query,reference\n',
        'gt_half.csv': 'query,reference\n' + ''.join(f'{k},{k}\n' for k in range(0, PLACES, 2)),
        'p_dss.yaml': 'seqslam_node:\n  ros__parameters:\n    dss: 5\n',
        'p_typo.yaml': 'seqslamnode:\n  ros__parameters:\n    ds: 5\n',
        'p_int.yaml': 'seqslam_node:\n  ros__parameters:\n    vmin: 1\n',
        'p_wild.yaml': '/**:\n  ros__parameters:\n    ds: 5\n    bogus: 1\n',
        'poses_empty.csv': 'index,x,y\n',
        'poses_nan.csv': 'index,x,y\n'
        + ''.join(f'{k},{"nan" if k == 7 else k},0\n' for k in range(PLACES)),
        'poses_missing.csv': 'index,x,y\n'
        + ''.join(f'{k},{k},0\n' for k in range(PLACES) if k not in (3, 9)),
    }
    for name, text in texts.items():
        (root / name).write_text(text)
    paths['bag'] = bag_from_images(paths['ref'], root / 'bag')
    (root / 'file').write_text('a file, not a folder')
    locked = root / 'locked'
    locked.mkdir()
    immutable = (
        os.geteuid() == 0
        and subprocess.run(['chattr', '+i', str(locked)], capture_output=True).returncode == 0
    )
    if os.geteuid() != 0:
        locked.chmod(0o555)
    paths['locked'] = locked if immutable or os.geteuid() != 0 else None
    yield paths
    if immutable:
        subprocess.run(['chattr', '-i', str(locked)], check=True)
    locked.chmod(0o755)


def _resolve(data, argv):
    """``{name}`` in an argument is the fixture's path of that name."""
    return [re.sub(r'\{(\w+)\}', lambda m: str(data[m.group(1)]), a) for a in argv]


def _check(result, code: int, pattern: str, *, node: bool = False):
    output = result.stdout + result.stderr
    assert 'Traceback' not in output, output
    assert result.returncode in (0, 2) and result.returncode == code, (result.returncode, output)
    if code == 0:
        assert re.search(pattern, output), output
        return
    if node:  # a node logs as rclpy does; one [ERROR] line, nothing else but its log lines
        lines = [line for line in output.splitlines() if line.strip()]
        errors = [line for line in lines if '[ERROR]' in line]
        assert len(errors) == 1 and all(line.startswith('[') for line in lines), output
    else:
        errors = [line for line in result.stderr.splitlines() if line.strip()]
        assert len(errors) == 1 and re.match(r'salience-ros [\w-]+: error: ', errors[0]), output
    assert re.search(pattern, errors[0]), (pattern, errors[0])


def _command(argv, timeout=60.0):
    return subprocess.run(
        [sys.executable, '-m', 'salience_ros.cli', *argv],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=os.environ | {'MPLBACKEND': 'Agg'},
    )


EVALUATE = ['evaluate', '--reference', '{ref}', '--query', '{qry}', '--quiet']
EXPERIMENT = [
    'experiment',
    '--reference',
    '{ref}',
    '--query',
    '{qry}',
    '--quiet',
    '--out',
    '{root}/exp',
]
#: (id, argv, exit code, what the one error line (or the output, for exit 0) must say)
COMMANDS = [
    # item 7: sizes, grids, patch, ds against the nodes' ranges, before any image is read
    (
        'size-huge',
        EVALUATE + ['--size', '100000x100000'],
        2,
        r'--size: camera_node parameter frame_width = 100000 is outside 4\.\.1024',
    ),
    ('size-tiny', EVALUATE + ['--size', '2x2'], 2, r'--size: .*frame_width = 2 is outside'),
    ('size-text', EVALUATE + ['--size', 'wide'], 2, r'argument --size: expected WIDTHxHEIGHT'),
    (
        'ds-zero',
        EVALUATE + ['--ds', '0'],
        2,
        r'--ds: seqslam_node parameter ds = 0 is outside 1\.\.1000',
    ),
    ('patch-huge', EVALUATE + ['--patch-side', '999'], 2, r'--patch-side: .*patch_side = 999'),
    ('grid-zero', EVALUATE + ['--grid', '0x3'], 2, r'--grid: .*mask_cols = 0'),
    (
        'grid-huge',
        EVALUATE + ['--grid', '6x100'],
        2,
        r'--grid: .*mask_rows = 100 is outside 1\.\.64',
    ),
    (
        'search-radius-negative',
        EVALUATE + ['--search-radius', '-1'],
        2,
        r'--search-radius: .*search_radius = -1',
    ),
    (
        'tolerance-negative',
        EVALUATE + ['--tolerance', '-1'],
        2,
        r'argument --tolerance: must be >= 0 frames',
    ),
    # item 8: masks
    ('mask-empty', EVALUATE + ['--mask', ''], 2, r'argument --mask: expected numbers'),
    (
        'mask-and-mask-file',
        EVALUATE + ['--mask', MASK18, '--mask-file', '{root}/m36.npy'],
        2,
        r'argument --mask-file: not allowed with argument --mask',
    ),
    (
        'mask-file-6x3-npy',
        EVALUATE + ['--mask-file', '{root}/m63.npy'],
        2,
        r'm63\.npy: mask is a 6 x 3 table, the region grid is 3 rows x 6 cols',
    ),
    (
        'mask-file-6x3-yaml',
        EVALUATE + ['--mask-file', '{root}/m63.yaml'],
        2,
        r'm63\.yaml: mask is a 6 x 3 table',
    ),
    ('mask-short', EVALUATE + ['--mask', '1,2'], 2, r'--mask: mask has 2 weights, expected 18'),
    (
        'mask-file-missing',
        EVALUATE + ['--mask-file', '{root}/nope.npy'],
        2,
        r'nope\.npy: cannot read mask',
    ),
    # item 8: parameter files
    (
        'params-unknown-name',
        EVALUATE + ['--params-file', '{root}/p_dss.yaml'],
        2,
        r"--params-file .*p_dss\.yaml: section 'seqslam_node': dss is not a parameter of "
        r'seqslam_node \(did you mean '
        r'ds\?\)',
    ),
    (
        'params-no-section',
        EVALUATE + ['--params-file', '{root}/p_typo.yaml'],
        2,
        r'--params-file .*p_typo\.yaml: no section for camera_node or seqslam_node \(has: '
        r'seqslamnode\)',
    ),
    (
        'params-wrong-type',
        EVALUATE + ['--params-file', '{root}/p_int.yaml'],
        2,
        r"p_int\.yaml: section 'seqslam_node': seqslam_node parameter vmin must be a double",
    ),
    (
        'params-wildcard-unknown',
        EVALUATE + ['--params-file', '{root}/p_wild.yaml'],
        2,
        r"p_wild\.yaml: section '/\*\*': bogus is not a parameter of any node of the graph",
    ),
    (
        'params-missing',
        EVALUATE + ['--params-file', '{root}/missing.yaml'],
        2,
        r'--params-file .*missing\.yaml: cannot read parameter file: No such file',
    ),
    # item 8: ground truth
    (
        'truth-negative',
        EVALUATE + ['--ground-truth', '{root}/gt_negative.csv'],
        2,
        r'gt_negative\.csv:3: reference index -3 is negative',
    ),
    (
        'truth-beyond',
        EVALUATE + ['--ground-truth', '{root}/gt_beyond.csv'],
        2,
        r'gt_beyond\.csv:3: reference index 40 outside 0\.\.39',
    ),
    (
        'truth-twice',
        EVALUATE + ['--ground-truth', '{root}/gt_twice.csv'],
        2,
        r'gt_twice\.csv:4: query 3 is given twice \(also on line 2\)',
    ),
    (
        'truth-names-nothing',
        EVALUATE + ['--ground-truth', '{root}/gt_empty.csv'],
        2,
        r'gt_empty\.csv: names no query',
    ),
    (
        'truth-half',
        EVALUATE + ['--ground-truth', '{root}/gt_half.csv', '--ds', '5'],
        0,
        r'gt_half\.csv names 20 of the 40 query frames; '
        r'the other 20 count as having no true match',
    ),
    # item 8: images cut short (index = place: refused naming the file)
    (
        'png-cut-short',
        ['evaluate', '--reference', '{ref}', '--query', '{cut_png}', '--quiet'],
        2,
        r'cut_png/img-0020\.png: PNG cut short',
    ),
    (
        'jpeg-cut-short',
        ['evaluate', '--reference', '{ref}', '--query', '{cut_jpg}', '--quiet'],
        2,
        r'cut_jpg/img-0020\.jpg: JPEG cut short',
    ),
    (
        'reference-missing',
        ['evaluate', '--reference', '{root}/MISSING', '--query', '{qry}'],
        2,
        r'MISSING: no such folder',
    ),
    # item 9: outputs checked first (a later bad input is not reached)
    (
        'evaluate-out-through-a-file',
        [
            'evaluate',
            '--reference',
            '{ref}',
            '--query',
            '{cut_png}',
            '--quiet',
            '--out',
            '{root}/file/out',
        ],
        2,
        r'--out .*file/out: .*file is a file, not a folder',
    ),
    (
        'evaluate-json-onto-a-folder',
        EVALUATE + ['--json', '{root}'],
        2,
        r'--json .*: exists and is a folder',
    ),
    (
        'experiment-out-through-a-file',
        [
            'experiment',
            '--reference',
            '{ref}',
            '--query',
            '{cut_png}',
            '--quiet',
            '--out',
            '{root}/file/exp',
        ],
        2,
        r'--out .*file/exp: .*is a file',
    ),
    (
        'make-demo-bag-exists',
        ['make-demo-bag', '--out', '{bag}'],
        2,
        r'--out .*bag exists \(pass --overwrite',
    ),
    (
        'make-demo-bag-frames',
        ['make-demo-bag', '--out', '{root}/demo', '--frames', '1'],
        2,
        r'--frames must be >= 2',
    ),
    (
        'bag-from-images-exists',
        ['bag-from-images', '{ref}', '--out', '{bag}'],
        2,
        r'--out .*bag exists \(pass --overwrite to replace it\)',
    ),
    # item 10: messages that say what is wrong
    (
        'experiment-too-few-frames',
        EXPERIMENT + ['--folds', '4'],
        2,
        r'40 frames in 4 folds leave fold 0 10 test, 24 training and 3 x 2 validation frames; '
        r'test and each '
        r'validation stretch need more than ds=20',
    ),
    (
        'experiment-folds',
        EXPERIMENT + ['--folds', '1'],
        2,
        r'--folds must be an integer >= 2, got 1',
    ),
    (
        'experiment-seeds',
        EXPERIMENT + ['--seeds', '0'],
        2,
        r'--seeds must be an integer >= 1, got 0',
    ),
    (
        'experiment-fraction',
        EXPERIMENT + ['--validation-fraction', '1.5'],
        2,
        r'--validation-fraction must be in \(0, 1\)',
    ),
    ('experiment-epochs', EXPERIMENT + ['--epochs', '0'], 2, r'--epochs must be an integer >= 1'),
    (
        'bag-from-images-missing',
        ['bag-from-images', '{root}/MISSING', '--out', '{root}/b1'],
        2,
        r'MISSING: no such folder',
    ),
    (
        'bag-from-images-rate',
        ['bag-from-images', '{ref}', '--out', '{root}/b2', '--rate', '0'],
        2,
        r'--rate: rate must be',
    ),
    (
        'bag-from-images-no-poses',
        [
            'bag-from-images',
            '{ref}',
            '--out',
            '{root}/b3',
            '--ground-truth',
            '{root}/poses_empty.csv',
        ],
        2,
        r'poses_empty\.csv: no positions',
    ),
    (
        'bag-from-images-nan-pose',
        [
            'bag-from-images',
            '{ref}',
            '--out',
            '{root}/b4',
            '--ground-truth',
            '{root}/poses_nan.csv',
        ],
        2,
        r'poses_nan\.csv:9: x is nan, not a finite number',
    ),
    (
        'bag-from-images-poses-missing',
        [
            'bag-from-images',
            '{ref}',
            '--out',
            '{root}/b5',
            '--ground-truth',
            '{root}/poses_missing.csv',
        ],
        2,
        r'poses_missing\.csv: no position for 2 of the 40 frames \(index 3, 9\)',
    ),
    (
        'bag-from-images-cut-image',
        ['bag-from-images', '{cut_jpg}', '--out', '{root}/b6'],
        2,
        r'img-0020\.jpg: JPEG cut short',
    ),
    (
        'nordland-missing',
        ['nordland', '--nordland', '{root}/MISSING'],
        2,
        r'^salience-ros nordland: error: no Nordland',
    ),
    ('bag-info-missing', ['bag', 'info', '{root}/MISSING'], 2, r'MISSING.*no such file'),
    ('replay-rate-zero', ['replay', '{bag}', '--rate', '0'], 2, r'argument --rate: must be > 0'),
]


@pytest.fixture(scope='module')
def command_results(data):
    """Every case of :data:`COMMANDS` run once, a few at a time (each is a process of its own)."""
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        results = pool.map(lambda case: (case[0], _command(_resolve(data, case[1]))), COMMANDS)
        return dict(results)


@pytest.mark.parametrize(
    'case, code, pattern', [(c[0], *c[2:]) for c in COMMANDS], ids=[c[0] for c in COMMANDS]
)
def test_a_command_mistake_is_one_line_naming_it(command_results, case, code, pattern):
    _check(command_results[case], code, pattern)


def test_nothing_is_written_when_a_bag_cannot_be_made(data, command_results):
    assert not any(
        (data['root'] / name).exists()
        for name in ('b1', 'b2', 'b3', 'b4', 'b5', 'b6', 'demo', 'exp')
    )


def test_an_unwritable_out_folder_is_refused_before_training_or_matching(data):
    if data['locked'] is None:
        pytest.skip('root without chattr +i: no folder root cannot write in')
    for argv in (
        [
            'experiment',
            '--reference',
            '{ref}',
            '--query',
            '{cut_png}',
            '--quiet',
            '--out',
            '{locked}/exp',
        ],
        [
            'evaluate',
            '--reference',
            '{ref}',
            '--query',
            '{cut_png}',
            '--quiet',
            '--out',
            '{locked}/ev',
        ],
        [
            'evaluate',
            '--reference',
            '{ref}',
            '--query',
            '{qry}',
            '--quiet',
            '--json',
            '{locked}/f.json',
        ],
    ):
        start = time.monotonic()
        result = _command(_resolve(data, argv))
        _check(result, 2, r'(--out|--json) .*locked/\S+: cannot write in .*locked \(')
        assert time.monotonic() - start < 30


NODE = [sys.executable, '-m']
#: (id, node module, --ros-args ..., what the one [ERROR] line must say)
NODES = [
    (
        'ds-not-an-integer',
        'seqslam_node',
        ['-p', 'ds:=abc'],
        r'cannot start: parameter ds must be an integer',
    ),
    (
        'p-garbage',
        'seqslam_node',
        ['-p', 'garbage'],
        r'cannot start: -p garbage: expected NAME:=VALUE',
    ),
    (
        'params-file-missing',
        'camera_node',
        ['--params-file', '{root}/missing.yaml'],
        r'cannot start: --params-file .*missing\.yaml: cannot read parameter file: No such file',
    ),
    (
        'unknown-parameter',
        'seqslam_node',
        ['-p', 'no_such_param:=3'],
        r'cannot start: no_such_param is not a parameter of seqslam_node',
    ),
    (
        'unknown-in-params-file',
        'seqslam_node',
        ['--params-file', '{root}/p_dss.yaml'],
        r"cannot start: --params-file .*p_dss\.yaml: section 'seqslam_node': dss is not a "
        r'parameter of seqslam_node '
        r'\(did you mean ds\?\)',
    ),
    (
        'camera-unknown',
        'camera_node',
        ['-p', 'frame_widht:=48'],
        r'frame_widht is not a parameter of camera_node',
    ),
    (
        'frame-width-range',
        'camera_node',
        ['-p', 'frame_width:=100000'],
        r'parameter frame_width: .*out of range',
    ),
    (
        'mask-file-6x3',
        'seqslam_node',
        ['-p', 'mask_file:={root}/m63.npy'],
        r'parameter mask_file: mask rejected: .*m63\.npy: mask is a 6 x 3 table',
    ),
    ('ds-zero', 'seqslam_node', ['-p', 'ds:=0'], r'parameter ds: Parameter ds out of range'),
    (
        'replay-missing-bag',
        'replay_node',
        ['-p', 'bag_path:={root}/MISSING'],
        r"MISSING'?: no such file",
    ),
    (
        'replay-unknown',
        'replay_node',
        ['-p', 'bag_path:={bag}', '-p', 'rat:=2.0'],
        r'rat is not a parameter of replay_node \(did you mean rate\?\)',
    ),
    (
        'learner-type',
        'learner_node',
        ['-p', 'ground_truth_type:=gps'],
        r'ground_truth_type must be one of',
    ),
    (
        'learner-supervision',
        'learner_node',
        ['-p', 'supervision:=loop-closure'],
        r"supervision must be one of ground_truth, loop_closure, got 'loop-closure'",
    ),
    ('bad-node-name', 'camera_node', ['-r', '__node:=1bad'], r'cannot start: .*__node:=1bad'),
]


@pytest.mark.ros
@pytest.mark.parametrize(
    'module, arguments, pattern', [c[1:] for c in NODES], ids=[c[0] for c in NODES]
)
def test_a_node_mistake_is_one_line_naming_it(data, ros_env, module, arguments, pattern):
    result = subprocess.run(
        [*NODE, f'salience_ros.nodes.{module}', '--ros-args', *_resolve(data, arguments)],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        timeout=30,
        env=ros_env,
    )
    _check(result, 2, pattern, node=True)


@pytest.mark.ros
def test_a_wildcard_section_for_the_whole_graph_starts_every_node(ros_env, processes, tmp_path):
    """
    ``/**`` addresses every node.

    A name one node lacks is another's, not a mistake (the runner gives every node the user's
    files).
    """
    shared = tmp_path / 'graph.yaml'
    shared.write_text(
        '/**:\n  ros__parameters:\n    use_sim_time: true\n    ds: 5\n    frame_width: 48\n'
    )
    for module, says in (('camera_node', '48x32'), ('seqslam_node', 'ds 5')):
        node = processes.start(
            [*NODE, f'salience_ros.nodes.{module}', '--ros-args', '--params-file', str(shared)],
            env=ros_env,
            ready='ready:',
            timeout=30,
            name=module,
        )
        assert says in node.output
        assert node.stop() == 0 and 'Traceback' not in node.output
