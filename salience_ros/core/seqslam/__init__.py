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
Online SeqSLAM, split along its seams (pure numpy/OpenCV and optional C kernels; no ROS).

* :mod:`.scoring`: the numpy reference scoring (contrast enhancement, the sequence
  search, the distinctiveness margin), which defines the values.
* :mod:`.store`: :class:`TemplateStore`, the templates in their byte layout and their
  (region) differences to a query frame.
* :mod:`.backends`: one interface for the heavy steps, :class:`NumpyBackend` or
  :class:`KernelBackend`, chosen once with :func:`select_backend`.
* :mod:`._binding`: the ctypes binding of ``_kernels.c`` alone.
* :mod:`.matcher`: :class:`SeqSLAMMatcher` on top of a store and a backend,
  :class:`SeqSLAMOptions`, :class:`Match`.

Differences are in patch standard deviations (lower is more similar); the match score
is a distinctiveness margin >= 0 (higher is better), NaN for a partial sequence (fewer than
ds frames of evidence: never accepted). See :mod:`.matcher`.
"""

from .backends import Backend, KernelBackend, kernels_available, NumpyBackend, select_backend
from .matcher import Match, SeqSLAMMatcher, SeqSLAMOptions
from .scoring import (
    distinctiveness,
    enhance_contrast,
    path_scores,
    sequence_scores,
    velocity_offsets,
)
from .store import TemplateStore

__all__ = [
    'Backend',
    'KernelBackend',
    'Match',
    'NumpyBackend',
    'SeqSLAMMatcher',
    'SeqSLAMOptions',
    'TemplateStore',
    'distinctiveness',
    'enhance_contrast',
    'kernels_available',
    'path_scores',
    'select_backend',
    'sequence_scores',
    'velocity_offsets',
]
