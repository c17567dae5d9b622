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
The ament_python template's copyright test, written here: ament_copyright is not on PyPI.

Every source file starts (after a shebang or coding line) with the copyright line and the
Apache-2.0 notice that ament_copyright recognises for the license package.xml names; LICENSE is
the Apache License 2.0 text.
"""

from pathlib import Path
import re
import xml.etree.ElementTree as ElementTree

import pytest
from support.paths import REPO_ROOT

HOLDER = 'The salience_ros authors'
#: Sources ament_copyright would check (its extensions) in the folders we ship or test with.
FOLDERS = ['salience_ros', 'test', 'launch', 'bench', 'scripts']
EXTENSIONS = {'.py', '.c', '.h'}
NOTICE = [
    'Licensed under the Apache License, Version 2.0 (the "License");',
    'you may not use this file except in compliance with the License.',
    'You may obtain a copy of the License at',
    '',
    '    http://www.apache.org/licenses/LICENSE-2.0',
    '',
    'Unless required by applicable law or agreed to in writing, software',
    'distributed under the License is distributed on an "AS IS" BASIS,',
    'WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.',
    'See the License for the specific language governing permissions and',
    'limitations under the License.',
]


def sources() -> list[Path]:
    found = [REPO_ROOT / 'setup.py']
    for folder in FOLDERS:
        for path in sorted((REPO_ROOT / folder).rglob('*')):
            parts = path.relative_to(REPO_ROOT).parts
            if path.suffix in EXTENSIONS and not any(p.startswith(('.', '__')) for p in parts):
                found.append(path)
    return found


def header_problem(path: Path) -> str | None:
    """Return what is wrong with the first comment block of ``path``, None when it is right."""
    lines = path.read_text(encoding='utf-8').splitlines()
    while (
        lines and lines[0].startswith('#') and (lines[0].startswith('#!') or 'coding' in lines[0])
    ):
        lines.pop(0)
    token = '//' if path.suffix in ('.c', '.h') else '#'
    block = []
    for line in lines:
        if not line.startswith(token):
            break
        block.append(
            line[len(token) + 1:] if line.startswith(token + ' ') else line[len(token):]
        )
    if not block or not re.fullmatch(rf'Copyright \d{{4}}(-\d{{4}})? {HOLDER}', block[0]):
        return f'no "{token} Copyright YEAR {HOLDER}" first line'
    if block[1:2] != [''] or block[2:2 + len(NOTICE)] != NOTICE:
        return 'the Apache-2.0 notice does not follow the copyright line'
    return None


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    root = ElementTree.parse(REPO_ROOT / 'package.xml').getroot()
    assert root.findtext('license') == 'Apache-2.0'
    license_text = (REPO_ROOT / 'LICENSE').read_text()
    assert 'Apache License' in license_text[:200] and 'Version 2.0, January 2004' in license_text
    checked = sources()
    problems = [
        f'{p.relative_to(REPO_ROOT)}: {header_problem(p)}' for p in checked if header_problem(p)
    ]
    assert len(checked) > 100 and problems == [], '\n'.join(problems)


def test_the_check_refuses_a_file_without_the_notice(tmp_path):
    bare = tmp_path / 'bare.py'
    bare.write_text('"""No header."""\n')
    assert header_problem(bare).startswith('no "# Copyright YEAR')
    partial = tmp_path / 'partial.py'
    partial.write_text(f'# Copyright 2026 {HOLDER}\n\n# Licensed under the MIT License.\n')
    assert header_problem(partial) == 'the Apache-2.0 notice does not follow the copyright line'
