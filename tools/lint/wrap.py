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
Fix flake8's E501 (> 99 columns) and E203 (space before a slice colon) where it is mechanical.

* a string literal running past column 99: split at a space into adjacent literals (the same
  value; f-prefix only on halves with a replacement field), inside brackets or wrapped in ();
* a docstring paragraph of plain text with a long line: re-wrapped at 99;
* a block of full-line comments with a long line: re-wrapped at 99 (``#:`` kept);
* E203 ``x[a + 1 : b]``: the spaces around that colon removed.
Lines it cannot fix are printed for a human. Run ``ruff format`` after it.
Usage: python wrap.py REPORT   (REPORT: ament_flake8 output)
"""

import ast
import collections
import io
import re
import sys
import textwrap
import tokenize

WIDTH = 99
SPECIAL = re.compile(r'^\s*([-*+] |\d+[.)] |>>>|\.\. |:\w|\||=+\s|``\S+``\s*$)')


def report_lines(path):
    found = collections.defaultdict(lambda: collections.defaultdict(set))
    for line in open(path):
        match = re.match(r'^(\S+\.py):(\d+):(\d+): (E501|E203) ', line)
        if match:
            found[match.group(1)][int(match.group(2))].add((match.group(4), int(match.group(3))))
    return found


def fix_e203(line, column):
    """Remove the whitespace before the colon at ``column`` (1-based) and right after it."""
    index = column - 1
    end = index
    while end < len(line) and line[end] == ' ':
        end += 1
    if end >= len(line) or line[end] != ':':
        return None
    after = end + 1
    while (
        after < len(line) and line[after] == ' ' and line[after + 1:after + 2] not in (']', ',')
    ):
        after += 1
    return line[:index] + ':' + line[after:]


def docstring_spans(tree):
    spans = []
    for node in ast.walk(tree):
        body = getattr(node, 'body', None)
        if (
            isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            spans.append((body[0].value.lineno, body[0].value.end_lineno))
    return spans


def reflow_docstring(lines, number, span):
    """Re-wrap the plain paragraph around line ``number`` (1-based); its first line, or False."""
    first, last = span
    index = number - 1
    if SPECIAL.match(lines[index]) or lines[index].rstrip().endswith('::'):
        return False
    top = index
    while (
        top > first - 1
        and lines[top - 1].strip()
        and '"""' not in lines[top - 1]
        and not SPECIAL.match(lines[top - 1])
    ):
        top -= 1
    bottom = index
    while (
        bottom < last - 1
        and lines[bottom + 1].strip()
        and '"""' not in lines[bottom + 1]
        and not SPECIAL.match(lines[bottom + 1])
    ):
        bottom += 1
    block = lines[top:bottom + 1]
    indents = {re.match(r'\s*', b).group() for b in block}
    if len(indents) != 1 or any('"""' in b or "'''" in b for b in block):
        return False
    if any(b.rstrip().endswith('::') for b in block[:-1]):
        return False
    indent = indents.pop()
    text = ' '.join(b.strip() for b in block)
    wrapped = textwrap.fill(
        text,
        width=WIDTH,
        initial_indent=indent,
        subsequent_indent=indent,
        break_long_words=False,
        break_on_hyphens=False,
    ).split('\n')
    if any(len(w) > WIDTH for w in wrapped):
        return False
    lines[top:bottom + 1] = wrapped
    return top + 1


def reflow_comments(lines, number):
    index = number - 1
    match = re.match(r'(\s*)(#:?) ', lines[index])
    if not match or re.search(r'noqa|type:|pragma|http', lines[index]):
        return False
    indent, mark = match.groups()
    lead = f'{indent}{mark} '

    def same(i):
        return (
            0 <= i < len(lines)
            and lines[i].startswith(lead)
            and lines[i][len(lead):].strip()
            and not re.search(r'noqa|type:|pragma|http', lines[i])
            and not SPECIAL.match(lines[i][len(lead) - 1:])
        )

    top = index
    while same(top - 1):
        top -= 1
    bottom = index
    while same(bottom + 1):
        bottom += 1
    text = ' '.join(lines[i][len(lead):].strip() for i in range(top, bottom + 1))
    wrapped = textwrap.fill(
        text,
        width=WIDTH,
        initial_indent=lead,
        subsequent_indent=lead,
        break_long_words=False,
        break_on_hyphens=False,
    ).split('\n')
    if any(len(w) > WIDTH for w in wrapped):
        return False
    lines[top:bottom + 1] = wrapped
    return top + 1


def split_string(lines, number, tokens):
    """Split the string literal that crosses column 99 on line ``number``; True if done."""
    line = lines[number - 1]
    depth = 0
    for token in tokens:
        if token.start[0] > number:
            break
        if token.type == tokenize.OP and token.string in '([{':
            depth += 1
        elif token.type == tokenize.OP and token.string in ')]}':
            depth -= 1
        if token.type != tokenize.STRING or token.start[0] != number or token.end[0] != number:
            continue
        start, end = token.start[1], token.end[1]
        if end <= WIDTH:
            continue
        match = re.fullmatch(r'([rRbBfFuU]*)(\'|")(.*)\2', token.string, re.DOTALL)
        if not match or token.string.endswith(('"""', "'''")):
            return False
        prefix, quote, body = match.groups()
        if 'b' in prefix.lower():
            return False
        # The last space whose first half (with its closing quote) ends by column 99.
        room = WIDTH - start - len(prefix) - 2 - (0 if depth else 1)
        cut = None
        for position in range(min(room, len(body) - 1), 0, -1):
            if body[position - 1] != ' ':
                continue
            head = body[:position]
            if 'f' in prefix.lower():
                opened = len(re.findall(r'(?<!\{)\{(?!\{)', head.replace('{{', '')))
                closed = len(re.findall(r'\}', head.replace('}}', '')))
                if opened != closed:
                    continue
            if head.endswith('\\ ') or re.search(r'\\$', head[:-1]):
                continue
            cut = position
            break
        if cut is None or cut < 20:
            return False
        head, tail = body[:cut], body[cut:]

        def literal(text):
            own = prefix
            if 'f' in prefix.lower() and '{' not in text and '}' not in text:
                own = prefix.replace('f', '').replace('F', '')
            return f'{own}{quote}{text}{quote}'

        first = literal(head)
        second = literal(tail)
        before, after = line[:start], line[end:]
        if depth:
            pad = ' ' * start if before.strip() else before
            new = [before + first, pad + second + after]
        else:
            indent = re.match(r'\s*', line).group()
            new = [before + '(' + first, indent + '    ' + second + ')' + after]
        lines[number - 1:number] = new
        return True
    return False


def main(report):
    found = report_lines(report)
    for path, numbers in found.items():
        source = open(path).read()
        lines = source.split('\n')
        tree = ast.parse(source)
        spans = docstring_spans(tree)
        tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
        comments = {
            t.start[0]
            for t in tokens
            if t.type == tokenize.COMMENT and lines[t.start[0] - 1].strip().startswith('#')
        }
        # Bottom up, so the line numbers above stay valid; a re-wrapped block is done once.
        floor = len(lines) + 1
        for number in sorted(numbers, reverse=True):
            if number >= floor:
                continue
            codes = numbers[number]
            for code, column in sorted(codes, key=lambda c: -c[1]):
                if code == 'E203':
                    fixed = fix_e203(lines[number - 1], column)
                    if fixed is None:
                        print(f'{path}:{number}: E203 left')
                    else:
                        lines[number - 1] = fixed
            if not any(code == 'E501' for code, _ in codes):
                continue
            span = next((s for s in spans if s[0] <= number <= s[1]), None)
            if span and number != span[0]:
                done = reflow_docstring(lines, number, span)
                floor = done or floor
            elif number in comments:
                done = reflow_comments(lines, number)
                floor = done or floor
            else:
                done = split_string(lines, number, tokens)
            if not done:
                print(f'{path}:{number}: E501 left: {lines[number - 1].strip()[:70]}')
        new = '\n'.join(lines)
        ast.parse(new)
        open(path, 'w').write(new)


if __name__ == '__main__':
    main(sys.argv[1])
