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
Compare every .py file's AST between a git revision and the work tree, docstrings blanked.

Usage: python same_ast.py REV   (prints the files whose code differs)
"""

import ast
import subprocess
import sys


def normalised(source):
    tree = ast.parse(source)
    for node in ast.walk(tree):
        body = getattr(node, 'body', None)
        if (
            isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            body[0].value.value = '<docstring>'
    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr):
            merged = []
            for value in node.values:
                if (
                    merged
                    and isinstance(value, ast.Constant)
                    and isinstance(merged[-1], ast.Constant)
                ):
                    merged[-1] = ast.Constant(merged[-1].value + value.value)
                else:
                    merged.append(value)
            node.values = merged
        body = getattr(node, 'body', None)
        if isinstance(body, list):
            # Runs of import statements compared as sets (import order is isort's).
            out, run = [], []
            for statement in body + [None]:
                if isinstance(statement, (ast.Import, ast.ImportFrom)):
                    for alias in statement.names:
                        one = (
                            ast.ImportFrom(
                                getattr(statement, 'module', None),
                                [alias],
                                getattr(statement, 'level', 0),
                            )
                            if isinstance(statement, ast.ImportFrom)
                            else ast.Import([alias])
                        )
                        run.append(one)
                    continue
                out.extend(sorted(run, key=ast.dump))
                run = []
                if statement is not None:
                    out.append(statement)
            node.body = out
    return ast.dump(tree)


rev = sys.argv[1]
files = subprocess.run(['git', 'ls-files', '*.py'], capture_output=True, text=True).stdout.split()
for path in files:
    old = subprocess.run(['git', 'show', f'{rev}:{path}'], capture_output=True, text=True)
    if old.returncode:
        print('new file:', path)
        continue
    if normalised(old.stdout) != normalised(open(path).read()):
        print('differs:', path)
