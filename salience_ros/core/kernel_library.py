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
Loading a package's C kernels with ctypes: the shared object ``pip install`` built beside it.

The SeqSLAM and UCS kernels are optional setuptools extensions with no Python API
(``_kernels*.so`` in their package folder). :class:`KernelLibrary` loads the first that has
every function of its signatures (a stale build from older sources has not), once, thread-safe,
and says why when none does.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
import threading

__all__ = ['KernelLibrary']


class KernelLibrary:
    """The ``_kernels*.so`` of ``folder``, with ``signatures``: name -> (argtypes, restype)."""

    def __init__(self, folder: Path, signatures: dict) -> None:
        self.folder = Path(folder)
        self.signatures = dict(signatures)
        self._loaded: tuple[ctypes.CDLL | None, str] | None = None
        self._lock = threading.Lock()

    def _load(self) -> tuple[ctypes.CDLL | None, str]:
        reasons = []
        for path in sorted(self.folder.glob('_kernels*.so')):
            try:
                library = ctypes.CDLL(str(path))
            except OSError as error:
                reasons.append(f'{path.name} does not load ({error})')
                continue
            try:
                for name, (arguments, result) in self.signatures.items():
                    function = getattr(library, name)
                    function.argtypes, function.restype = arguments, result
            except AttributeError as error:  # a stale build from an older source
                reasons.append(f'{path.name} is a stale build ({error})')
                continue
            return library, ''
        if not reasons:
            reasons.append(
                f'no _kernels*.so in {self.folder} (not built: pip install needs a C compiler)'
            )
        return None, '; '.join(reasons)

    def library(self) -> ctypes.CDLL | None:
        """Return the loaded kernels (loaded on first use), or None when they are missing."""
        if self._loaded is None:
            with self._lock:
                if self._loaded is None:
                    self._loaded = self._load()
        return self._loaded[0]

    def load_error(self) -> str:
        """Why :meth:`library` is None ("" when it loaded)."""
        self.library()
        return self._loaded[1]
