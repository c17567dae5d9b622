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
Docstring fixes for pydocstyle D205/D400/D401 (ament convention).

A one-line summary ending in a period; "Return ..." for a noun-phrase function docstring.

Usage: python docfix.py FILE...   (rewrites files in place; prints docstrings it left for a human)
"""

import ast
import re
import sys
import textwrap

WIDTH = 99
ARTICLES = {'a', 'an', 'the'}
# Noun-phrase openings pydocstyle refuses (D401b) that read right after "Return".
RETURNABLE = ARTICLES | {'true', 'false', 'whether', 'this', 'these', 'some', 'what'}
ABBREVIATIONS = ('e.g.', 'i.e.', 'etc.', 'vs.', 'cf.')


def docstring_nodes(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if (
                body
                and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)
            ):
                yield node, body[0].value


def returns_value(node):
    for child in ast.walk(node):
        if child is not node and isinstance(
            child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)
        ):
            continue
        if isinstance(child, ast.Return) and child.value is not None:
            return 'Return'
        if isinstance(child, (ast.Yield, ast.YieldFrom)):
            return 'Yield'
    return None


def split_point(text, room):
    """Index after the first sentence/clause end that fits in ``room`` characters, else None."""
    for pattern in (r'\.\s', r';\s', r':\s'):
        fitting = []
        for match in re.finditer(pattern, text + ' '):
            end = match.start()
            if end + 1 > room:
                break
            before = text[: end + 1]
            if pattern == r'\.\s' and (before.endswith(ABBREVIATIONS) or before.endswith('..')):
                continue
            if text[:end].count('``') % 2 or text[:end].count('(') != text[:end].count(')'):
                continue
            fitting.append(end)
        if fitting:
            # The first sentence or clause; the last colon that fits (not a leading label's).
            return fitting[-1] if pattern == r':\s' else fitting[0]
    return None


def fix(source, path):
    tree = ast.parse(source)
    lines = source.split('\n')
    edits = []
    left = []
    for node, constant in docstring_nodes(tree):
        start, end = constant.lineno - 1, constant.end_lineno - 1
        first = lines[start]
        indent = first[: len(first) - len(first.lstrip())]
        raw = '\n'.join(lines[start:end + 1]).strip()
        match = re.fullmatch(r'([rRuU]?)("""|\'\'\')(.*)\2', raw, re.DOTALL)
        if not match:
            left.append((path, constant.lineno, 'unusual docstring'))
            continue
        prefix, quote, body = match.groups()
        body_lines = body.split('\n')
        # The first paragraph, dedented.
        paragraph = []
        index = 0
        while index < len(body_lines) and body_lines[index].strip():
            paragraph.append(body_lines[index].strip())
            index += 1
        rest = body_lines[index:]
        if not paragraph:
            continue
        text = ' '.join(paragraph)
        is_function = isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        changed = False
        verb = returns_value(node) if is_function else None
        first_word = re.sub(r'\W', '', text.split()[0]).lower() if text.split() else ''
        is_test = is_function and node.name.startswith('test')
        if is_function and not is_test and first_word in RETURNABLE:
            if verb:
                word = text.split()[0]
                if first_word in ARTICLES or first_word in (
                    'this',
                    'these',
                    'some',
                    'what',
                    'whether',
                ):
                    word = word[0].lower() + word[1:]
                text = f'{verb} {word}' + text[len(text.split()[0]):]
                changed = True
            else:
                left.append((path, constant.lineno, 'D401 without a return value: ' + text[:60]))
        room = WIDTH - len(indent) - len(prefix) - 3
        one_line = len(paragraph) == 1 and not changed
        if one_line and text.endswith('.') and len(first.rstrip()) <= WIDTH:
            continue
        if len(text) + 1 <= room - (
            0 if any(r.strip() for r in rest) else 3
        ) and not text.endswith(('.', ':')):
            summary, remainder = text + '.', ''
        elif len(text) <= room - (0 if any(r.strip() for r in rest) else 3) and text.endswith('.'):
            summary, remainder = text, ''
        else:
            cut = split_point(text, room - 1)
            if cut is None:
                left.append((path, constant.lineno, 'no summary fits: ' + text[:70]))
                if not changed:
                    continue
                # Keep the verb change; the paragraph is re-wrapped as it was.
                summary, remainder = None, text
            else:
                summary = text[:cut].rstrip() + '.'
                remainder = text[cut + 1:].strip()
                if remainder and remainder[0].islower() and text[cut] in ';:':
                    remainder = remainder[0].upper() + remainder[1:]
        wrap = textwrap.TextWrapper(
            width=WIDTH,
            initial_indent=indent,
            subsequent_indent=indent,
            break_long_words=False,
            break_on_hyphens=False,
        )
        new = []
        if summary is None:
            wrap.initial_indent = indent + prefix + quote
            new.extend(wrap.fill(remainder).split('\n'))
        else:
            new.append(f'{indent}{prefix}{quote}{summary}')
            if remainder:
                new.append('')
                new.extend(wrap.fill(remainder).split('\n'))
        tail = list(rest)
        if tail:
            # Keep the remaining paragraphs as they were (their own indentation).
            new.extend(tail)
            if new[-1].strip() == '':
                new[-1] = indent + quote
            else:
                new[-1] = new[-1] + quote
        elif len(new) == 1:
            new[0] += quote
        else:
            new.append(indent + quote)
        # Closing quotes of a multi-line docstring on a line of their own (D209).
        if len(new) > 1 and new[-1].strip() != quote and new[-1].endswith(quote):
            new[-1] = new[-1][:-3].rstrip()
            new.append(indent + quote)
        edits.append((start, end, new))
    for start, end, new in sorted(edits, reverse=True):
        lines[start:end + 1] = new
    return '\n'.join(lines), left


def main(paths):
    for path in paths:
        with open(path) as handle:
            source = handle.read()
        new, left = fix(source, path)
        ast.parse(new)
        if new != source:
            with open(path, 'w') as handle:
                handle.write(new)
        for where in left:
            print('%s:%d: %s' % where)


if __name__ == '__main__':
    main(sys.argv[1:])
