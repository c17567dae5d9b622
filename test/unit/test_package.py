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
package.xml declares every dependency the code and the launch file import.

What rosdep installs; pip installs the rest (requirements.txt), and every declared dependency is
used; LICENSE is package.xml's.
"""

from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ElementTree

from support.paths import REPO_ROOT

#: Imported top-level modules that are ROS packages of that name (message/service packages end in
#: _msgs/_srvs).
ROS_PACKAGES = {'rclpy', 'rcl_interfaces', 'launch', 'launch_ros', 'ament_index_python'}
#: Imported module -> its rosdep key.
ROSDEP_KEYS = {
    'numpy': 'python3-numpy',
    'cv2': 'python3-opencv',
    'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib',
    'tqdm': 'python3-tqdm',
}
#: Imported module -> the PyPI distribution pip installs (no rosdep key).
PIP_ONLY = {'rosbags': 'rosbags', 'mcap': 'mcap', 'backports': 'backports.zstd'}
#: Standard library of a later Python, imported first with a fallback (compression.zstd: Python
#: 3.14).
LATER_STDLIB = {'compression'}


def _imports() -> dict[str, set[str]]:
    """Top-level modules imported outside the standard library -> the files importing them."""
    found: dict[str, set[str]] = {}
    for path in [
        *(REPO_ROOT / 'salience_ros').rglob('*.py'),
        *(REPO_ROOT / 'launch').glob('*.py'),
    ]:
        for node in ast.walk(ast.parse(path.read_text())):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or '']
                if isinstance(node, ast.ImportFrom) and node.level == 0
                else []
            )
            for name in names:
                top = name.split('.')[0]
                if top not in sys.stdlib_module_names and top not in (
                    'salience_ros',
                    '',
                    *LATER_STDLIB,
                ):
                    found.setdefault(top, set()).add(str(path.relative_to(REPO_ROOT)))
    return found


def _declared(*tags: str) -> set[str]:
    return {
        e.text for e in ElementTree.parse(REPO_ROOT / 'package.xml').getroot() if e.tag in tags
    }


def _dependency(module: str) -> str | None:
    if module in ROS_PACKAGES or module.endswith(('_msgs', '_srvs')):
        return module
    return ROSDEP_KEYS.get(module)


def test_package_xml_declares_every_imported_module_and_only_those():
    imported = _imports()
    unknown = {
        m: sorted(files)
        for m, files in imported.items()
        if _dependency(m) is None and m not in PIP_ONLY
    }
    assert unknown == {}, (
        'map each to its rosdep key (ROSDEP_KEYS) or its PyPI distribution (PIP_ONLY)'
    )
    needed = {_dependency(m) for m in imported} - {None}
    declared = _declared('depend', 'exec_depend')
    assert needed - declared == set(), 'imported, not declared in package.xml'
    assert declared - needed == set(), 'declared in package.xml, imported nowhere'


def test_pip_installs_what_rosdep_cannot():
    pinned = {
        re.split(r'[=<>\[ ]', line)[0].lower()
        for name in ('requirements.txt', 'constraints.txt')
        for line in (REPO_ROOT / name).read_text().splitlines()
        if line and not line.startswith('#')
    }
    assert {PIP_ONLY[m].lower() for m in _imports() if m in PIP_ONLY} <= pinned


def test_the_ament_python_templates_test_dependencies_are_declared():
    assert {'ament_copyright', 'ament_flake8', 'ament_pep257', 'python3-pytest'} <= _declared(
        'test_depend'
    )


def test_the_license_file_is_the_one_package_xml_and_setup_py_name():
    license_name = ElementTree.parse(REPO_ROOT / 'package.xml').getroot().findtext('license')
    assert (
        license_name == 'Apache-2.0'
        and "license='Apache-2.0'" in (REPO_ROOT / 'setup.py').read_text()
    )
    text = (REPO_ROOT / 'LICENSE').read_text()
    assert 'Apache License' in text[:200] and 'Version 2.0, January 2004' in text[:300]
