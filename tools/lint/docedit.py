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
Replace the first paragraph of the docstrings named in a spec file (hand-written summaries).

Spec: blocks of ``@@ path:line`` (the docstring's first line), the summary line, optionally ``--``
and the rest of the first paragraph (re-wrapped at 99 columns).
Usage: python docedit.py SPEC
"""

import ast
import collections
import re
import sys
import textwrap

WIDTH = 99
spec = collections.defaultdict(dict)
for block in open(sys.argv[1]).read().split('@@ ')[1:]:
    head, _, body = block.partition('\n')
    path, line = head.strip().rsplit(':', 1)
    summary, _, rest = body.strip('\n').partition('\n--\n')
    spec[path][int(line)] = (summary.strip(), ' '.join(rest.split()))
bad = 0
for path, entries in spec.items():
    source = open(path).read()
    lines = source.split('\n')
    tree = ast.parse(source)
    found = {}
    for node in ast.walk(tree):
        body = getattr(node, 'body', None)
        if (
            isinstance(body, list)
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            found[body[0].value.lineno] = body[0].value
    for line in sorted(entries, reverse=True):
        if line not in found:
            print(f'{path}:{line}: no docstring starts here')
            bad += 1
            continue
        constant = found[line]
        start, end = constant.lineno - 1, constant.end_lineno - 1
        indent = re.match(r'\s*', lines[start]).group()
        raw = '\n'.join(lines[start:end + 1]).strip()
        prefix, quote, text = re.fullmatch(r'([rR]?)("""|\'\'\')(.*)\2', raw, re.DOTALL).groups()
        body_lines = text.split('\n')
        index = 0
        while index < len(body_lines) and body_lines[index].strip():
            index += 1
        tail = body_lines[index:]
        summary, rest = entries[line]
        wrap = textwrap.TextWrapper(
            width=WIDTH,
            initial_indent=indent,
            subsequent_indent=indent,
            break_long_words=False,
            break_on_hyphens=False,
        )
        new = [f'{indent}{prefix}{quote}{summary}']
        if rest:
            new += [''] + wrap.fill(rest).split('\n')
        has_more = rest or any(t.strip() for t in tail)
        if has_more:
            new += list(tail)
            if new[-1].strip():
                new.append(indent + quote)
            else:
                new[-1] = indent + quote
        else:
            new[0] += quote
        if len(new[0]) > WIDTH or not summary.endswith('.'):
            print(f'{path}:{line}: summary {len(new[0])} columns or no period: {summary}')
            bad += 1
        lines[start:end + 1] = new
    open(path, 'w').write('\n'.join(lines))
print('errors:', bad)
