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
reporting.progress.

Tqdm's bar on a terminal, plain periodic lines elsewhere, nothing when quiet.
"""

from __future__ import annotations

import io
import re

import pytest
from salience_ros.reporting.progress import Progress


class Terminal(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def test_without_a_terminal_plain_lines_come_every_interval_and_at_the_end():
    stream = io.StringIO()
    with Progress(4, label='matching', stream=stream, interval=0.0) as bar:
        bar.stage('fold 1/2')
        for _ in range(4):
            bar.update()
    lines = stream.getvalue().splitlines()
    assert '\r' not in stream.getvalue() and len(lines) == 5
    assert re.fullmatch(r'matching:  25%\s*1/4 \[.* frames/s, fold 1/2\]', lines[0]), lines[0]
    assert (
        re.fullmatch(r'matching: 100%\s*4/4 \[.* frames/s\]', lines[-1])
        and 'fold' not in lines[-1]
    ), lines[-1]
    quiet = io.StringIO()
    bar = Progress(10, label='matching', stream=quiet, interval=5.0)
    bar.update(3)  # within the interval: no line yet
    assert quiet.getvalue() == ''
    bar.close()
    bar.close()
    assert (
        quiet.getvalue().splitlines() == [quiet.getvalue().strip()] and '3/10' in quiet.getvalue()
    )


def test_on_a_terminal_tqdm_redraws_one_line_and_leaves_it():
    stream = Terminal()
    with Progress(3, label='reading summer', unit='images', stream=stream) as bar:
        for _ in range(3):
            bar.update()
    text = stream.getvalue()
    assert text.startswith('\r') and text.endswith('\n') and text.count('\n') == 1
    assert 'reading summer: 100%' in text and '3/3' in text and 'images/s' in text


def test_quiet_prints_nothing_and_a_bad_total_is_refused():
    for stream in (io.StringIO(), Terminal()):
        with Progress(3, label='x', stream=stream, interval=0.0, enabled=False) as bar:
            bar.update(3)
        assert stream.getvalue() == ''
    with pytest.raises(ValueError, match='total must be a whole number >= 0'):
        Progress(-1, label='x')
