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
Progress of the commands' long steps on stderr, drawn by tqdm.

On a terminal tqdm redraws its bar in place (at most every 0.5 s) and leaves it when done.
Elsewhere (a log file, a pipe, CI, a terminal of no width) tqdm's bar is off, since its
carriage-return redraws would pile up in one line: a plain line in tqdm's format is printed every
``interval`` seconds (5 by default) and one at the end. ``enabled=False`` (the commands'
``--quiet``) prints nothing.
"""

from __future__ import annotations

import os
import sys
import time

from tqdm import tqdm


def _terminal(stream) -> bool:
    """
    Return a terminal tqdm can draw on.

    A pseudo-terminal of 0 columns is none: tqdm would trim its bar away.
    """
    if not getattr(stream, 'isatty', lambda: False)():
        return False
    try:
        return os.get_terminal_size(stream.fileno()).columns > 0
    except (OSError, ValueError):  # no file descriptor (a wrapper that says it is a terminal)
        return True


class Progress:
    """
    Counts ``total`` work items under ``label``.

    ``update(count)`` per item, ``stage(text)`` to say what is being done (shown after the counts),
    ``close()`` at the end (or use it as a context).
    """

    def __init__(
        self,
        total: int,
        *,
        label: str,
        unit: str = 'frames',
        stream=None,
        interval: float = 5.0,
        enabled: bool = True,
    ):
        if int(total) != total or total < 0:
            raise ValueError(f'total must be a whole number >= 0, got {total!r}')
        self.total = int(total)
        self.label = label
        self.unit = unit
        self.stream = stream or sys.stderr
        self.done = 0
        self._stage = ''
        tty = _terminal(self.stream)
        self._plain = enabled and not tty
        self._interval = interval
        self._start = self._last = time.monotonic()
        self._bar = tqdm(
            total=self.total,
            desc=label,
            unit=f' {unit}',
            file=self.stream,
            mininterval=0.5,
            dynamic_ncols=True,
            leave=True,
            disable=not (enabled and tty),
        )
        self._closed = False

    def update(self, count: int = 1) -> None:
        self.done += count
        if self._plain:
            now = time.monotonic()
            if now - self._last >= self._interval:
                self._last = now
                self._line(now)
        else:
            self._bar.update(count)

    def stage(self, text: str) -> None:
        """Show what the work is at now (e.g. ``fold 1/2, seed 0: learning``)."""
        self._stage = text
        self._bar.set_postfix_str(text, refresh=False)

    def _line(self, now: float) -> None:
        text = tqdm.format_meter(
            self.done,
            self.total,
            now - self._start,
            ncols=0,
            prefix=self.label,
            unit=f' {self.unit}',
            postfix=self._stage or None,
        )
        self.stream.write(text + '\n')
        self.stream.flush()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._stage = ''
        if self._plain:
            self._line(time.monotonic())
        self._bar.set_postfix_str('', refresh=False)
        self._bar.close()

    def __enter__(self) -> 'Progress':
        return self

    def __exit__(self, *exc) -> None:
        self.close()
