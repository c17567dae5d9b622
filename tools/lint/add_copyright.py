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
Put the Apache-2.0 header ament_copyright recognises at the top of every source file given.

Usage: python add_copyright.py YEAR FILE...   (files that have a Copyright line already are left)
"""

import sys

HOLDER = 'The salience_ros authors'
NOTICE = """Licensed under the Apache License, Version 2.0 (the "License");
you may not use this file except in compliance with the License.
You may obtain a copy of the License at

    http://www.apache.org/licenses/LICENSE-2.0

Unless required by applicable law or agreed to in writing, software
distributed under the License is distributed on an "AS IS" BASIS,
WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
See the License for the specific language governing permissions and
limitations under the License."""


def header(year, comment):
    lines = [f'Copyright {year} {HOLDER}', ''] + NOTICE.split('\n')
    if comment == '#':
        return '\n'.join(('# ' + line).rstrip() for line in lines) + '\n\n'
    return '// ' + '\n// '.join(lines).replace('// \n', '//\n') + '\n\n'


year = sys.argv[1]
for path in sys.argv[2:]:
    text = open(path).read()
    if 'Copyright' in text.split('\n\n')[0][:300]:
        continue
    comment = '//' if path.endswith(('.c', '.h')) else '#'
    lines = text.split('\n')
    keep = 0
    while (
        keep < len(lines)
        and lines[keep].startswith('#')
        and (lines[keep].startswith('#!') or 'coding' in lines[keep])
    ):
        keep += 1
    head = '\n'.join(lines[:keep]) + '\n' if keep else ''
    rest = '\n'.join(lines[keep:])
    open(path, 'w').write(head + header(year, comment) + rest)
