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
The C kernels' plain C paths, which every processor but x86-64 runs (an ARM robot's computer).

Built here with ``-DSALIENCE_PORTABLE`` (no AVX2 at all: checked in the machine code) into a copy
of the package, then the kernels' differential tests run on that copy in a child process: the
portable SeqSLAM kernels against the numpy/OpenCV path, the portable UCS and salience steps
against their numpy twins, to the bit.
"""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import subprocess
import sys
import sysconfig

import pytest

ROOT = Path(__file__).resolve().parents[3]
PACKAGE = ROOT / 'salience_ros'
#: Each shared object and its C sources (as setup.py builds them).
LIBRARIES = {
    'core/seqslam': ['_kernels.c'],
    'core/ucs': ['_kernels.c', '_matching.c', '_salience_steps.c', '_frame_terms.c'],
}
TESTS = ['test/unit/core/test_kernels.py', 'test/unit/core/test_ucs_kernels.py']

pytestmark = pytest.mark.slow


def _built(folder: Path) -> Path | None:
    found = sorted(folder.glob('_kernels*.so'))
    return found[0] if found else None


@pytest.mark.skipif(shutil.which('gcc') is None, reason='no gcc to build the portable kernels')
def test_the_portable_c_paths_pass_the_kernels_differential_tests(tmp_path):
    if any(_built(PACKAGE / folder) is None for folder in LIBRARIES):
        pytest.skip('the C kernels are not built in this checkout (pip install builds them)')
    copy = tmp_path / 'copy'
    shutil.copytree(PACKAGE, copy / 'salience_ros', ignore=shutil.ignore_patterns('__pycache__'))
    shutil.copytree(ROOT / 'test' / 'support', copy / 'test' / 'support')
    for test in TESTS:
        shutil.copy(ROOT / test, copy / 'test' / Path(test).name)
    for folder, sources in LIBRARIES.items():
        target = copy / 'salience_ros' / folder / _built(PACKAGE / folder).name
        subprocess.run(
            ['gcc', '-shared', '-fPIC', '-O3', '-ffp-contract=off', '-fno-math-errno',
             '-DSALIENCE_PORTABLE', '-DSALIENCE_PYTHON_MODULE=1',
             f'-I{sysconfig.get_paths()["include"]}',
             *(str(PACKAGE / folder / source) for source in sources), '-lm', '-o', str(target)],
            check=True, capture_output=True, text=True,
        )
        code = subprocess.run(['objdump', '-d', str(target)], capture_output=True, text=True)
        if code.returncode == 0:
            assert '%ymm' not in code.stdout, f'{target.name} of {folder} uses AVX registers'
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join([str(copy), str(copy / 'test')])}
    probe = subprocess.run(
        [sys.executable, '-c',
         'import salience_ros.core.ucs as u, salience_ros.core.seqslam._binding as k; '
         'print(u.__file__); print(repr(u.kernels_available())); print(k.__file__); '
         'print(repr(k.load_error() if k.library() is None else ""))'],
        cwd=copy, env=env, capture_output=True, text=True,
    )
    assert probe.returncode == 0, probe.stderr
    ucs_file, ucs_error, seqslam_file, seqslam_error = probe.stdout.splitlines()
    assert ucs_file.startswith(str(copy)) and seqslam_file.startswith(str(copy)), probe.stdout
    assert (ucs_error, seqslam_error) == ("''", "''"), f'a portable build did not load: {probe}'
    tests = subprocess.run(
        [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
         *(f'test/{Path(test).name}' for test in TESTS)],
        cwd=copy, env=env, capture_output=True, text=True, timeout=600,
    )
    assert tests.returncode == 0, tests.stdout[-4000:] + tests.stderr[-2000:]
    assert ' passed' in tests.stdout and 'skipped' not in tests.stdout, tests.stdout[-2000:]
