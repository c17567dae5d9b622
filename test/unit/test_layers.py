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
The package's layers.

Who may import whom, a docstring on every layer, modules that stay readable.

Read from the sources (ast), so a forbidden import fails here even on a path no other test runs.
"""

from __future__ import annotations

import ast

import pytest
from support.paths import REPO_ROOT

PACKAGE = REPO_ROOT / 'salience_ros'
LAYERS = ('core', 'io', 'nodes', 'commands', 'runner', 'reporting', 'demo')
#: layer -> layers of this package it must not import (rclpy: the ROS client library;
#: rclpy.parameter: its parameter-file parser, which io reads parameter files with).
FORBIDDEN = {
    'core': {'io', 'nodes', 'commands', 'runner', 'reporting', 'demo', 'rclpy', 'rclpy.parameter'},
    'io': {'nodes', 'commands', 'runner', 'reporting', 'demo', 'rclpy'},
    'reporting': {'io', 'nodes', 'commands', 'runner', 'demo', 'rclpy', 'rclpy.parameter'},
    'demo': {'nodes', 'commands', 'runner', 'reporting', 'rclpy', 'rclpy.parameter'},
    'nodes': {'commands', 'runner', 'reporting', 'demo'},
    'runner': {'commands', 'demo'},
    'commands': set(),
}
LINE_LIMIT = 400
#: Python modules: ruff format's 99-column layout (one argument a line once a call overflows)
#: spreads the same code over 1.1-2.3x the lines of the denser style the 400 was set for.
PYTHON_LINE_LIMIT = 600


def _imports(path) -> set[str]:
    """
    Return the package layers (or 'rclpy', 'rclpy.parameter') a module imports.

    Absolute or relative.
    """
    tree = ast.parse(path.read_text())
    depth = len(path.relative_to(PACKAGE).parts) - 1  # folders below salience_ros/
    found = set()
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                names = [node.module or '']
            elif node.level <= depth:
                parents = path.relative_to(PACKAGE).parts[: depth - node.level + 1]
                names = [
                    '.'.join(('salience_ros', *parents, *([node.module] if node.module else [])))
                ]
            else:  # from .. import x at the package root
                names = [f'salience_ros.{node.module or alias.name}' for alias in node.names]
        for name in names:
            parts = name.split('.')
            if parts[:2] == ['rclpy', 'parameter']:
                found.add('rclpy.parameter')
            elif parts[0] == 'rclpy':
                found.add('rclpy')
            elif parts[0] == 'salience_ros' and len(parts) > 1:
                found.add(parts[1])
    return found


def _modules(layer: str):
    return sorted((PACKAGE / layer).rglob('*.py'))


@pytest.mark.parametrize('layer', sorted(FORBIDDEN))
def test_a_layer_imports_only_what_it_may(layer):
    wrong = {
        str(path.relative_to(REPO_ROOT)): sorted((_imports(path) - {layer}) & FORBIDDEN[layer])
        for path in _modules(layer)
    }
    assert {k: v for k, v in wrong.items() if v} == {}


@pytest.mark.parametrize('layer', LAYERS)
def test_every_layer_says_what_it_holds_and_may_import(layer):
    docstring = ast.get_docstring(ast.parse((PACKAGE / layer / '__init__.py').read_text())) or ''
    assert len(docstring.split()) >= 10 and 'import' in docstring, (
        f'salience_ros/{layer}/__init__.py'
    )


def test_no_module_over_the_limit_without_a_reason_at_its_top():
    long = []
    for path in sorted(PACKAGE.rglob('*.py')) + sorted(PACKAGE.rglob('*.c')):
        text = path.read_text()
        limit = PYTHON_LINE_LIMIT if path.suffix == '.py' else LINE_LIMIT
        if text.count('\n') > limit and f'Over {limit} lines on purpose' not in text[:2000]:
            long.append(str(path.relative_to(REPO_ROOT)))
    assert long == []


def test_no_loose_modules_at_the_package_root():
    assert sorted(p.name for p in PACKAGE.glob('*.py')) == ['__init__.py', 'cli.py']
