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
Append ``# noqa: CODES`` to the lines flake8 reported with those codes (merging an existing noqa).

Usage: python noqa.py REPORT CODE...   (REPORT: ament_flake8 output; path:line:col: CODE ...)
"""

import collections
import re
import sys

report, codes = sys.argv[1], set(sys.argv[2:])
found = collections.defaultdict(lambda: collections.defaultdict(set))
for line in open(report):
    match = re.match(r'^(\S+\.py):(\d+):\d+: ([A-Z]\d+) ', line)
    if match and match.group(3) in codes:
        found[match.group(1)][int(match.group(2))].add(match.group(3))
for path, lines in found.items():
    text = open(path).read().split('\n')
    for number, wanted in lines.items():
        line = text[number - 1]
        noqa = re.search(r'# noqa: ?([A-Z]\d+(?:[,\s]+[A-Z]\d+)*)', line)
        if noqa:
            merged = sorted(set(re.split(r'[,\s]+', noqa.group(1))) | wanted)
            line = line[: noqa.start()] + '# noqa: ' + ', '.join(merged) + line[noqa.end() :]
        else:
            line = line.rstrip() + '  # noqa: ' + ', '.join(sorted(wanted))
        text[number - 1] = line
    open(path, 'w').write('\n'.join(text))
    print(path, len(lines))
