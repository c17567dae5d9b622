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
UCS: the supervised, accuracy-based Michigan learning classifier system.

Implemented from the descriptions in

* [BG03] E. Bernadó-Mansilla and J. M. Garrell-Guiu, "Accuracy-based learning
  classifier systems: models, analysis and applications to classification
  tasks", Evolutionary Computation 11(3), 2003;
* [OB08] A. Orriols-Puig and E. Bernadó-Mansilla, "Revisiting UCS: description,
  fitness sharing, and comparison with XCS", IWLCS 2007 (LNAI 4998), 2008;
* [BW01] M. V. Butz and S. W. Wilson, "An algorithmic description of XCS",
  Soft Computing 6, 2002 (deletion, subsumption, niche mutation, N for the
  multiplexers); [BSG03] Butz, Sastry and Goldberg, "Tournament selection in
  XCS", GECCO 2003 (tournament of a fraction tau of the set);
* the salience paper's section 2.5 (eq. 3-6) and Algorithm 1.

One training iteration (:meth:`UCS.train`): build the match set [M] of every
classifier whose condition matches the input; [C] = those of [M] predicting the
true class; cover when [C] is empty; update experience, accuracy (eq. 3), the
correct-set size estimate and the shared fitness (eq. 4-6) of [M]; correct-set
subsumption; the GA on [C] when the numerosity-weighted mean time since its last
GA exceeds theta_GA; finally delete until the numerosity sum is <= N.

The population is a struct of arrays, fixed capacity N + 3 (one covering
classifier and two children can exceed N until the deletions at the end of the
iteration). Conditions are ternary strings over binary inputs packed into
``uint64`` words: ``care`` (1 = the bit is specified) and ``value`` (the
specified bit, 0 where not cared). Matching is ``((x ^ value) & care) == 0`` for
all classifiers in one numpy step.

The same machinery (:class:`ClassifierPopulation`) serves the region-salience
learner (:mod:`salience_ros.core.salience`), which supplies its own matching and
covering and uses the care bits as "region used" flags.

Two backends give identical populations (test/unit/core/test_ucs_kernels.py): ``numpy``, the
reference (:mod:`.population`, :mod:`.classifier`), and ``c``, the same steps fused in
``_kernels.c`` (loaded with ctypes, :mod:`._binding`; a whole :meth:`UCS.fit` runs in one call).
Both draw every random decision from one stream of uniforms in [0, 1), the generator's
``random()`` in order, so a seed means the same run on either. ``backend="auto"`` (the default)
takes ``c`` when the kernels are built.
"""

from .classifier import multiplexer, multiplexer_labels, UCS
from .population import (
    BACKENDS,
    ClassifierPopulation,
    kernels_available,
    pack_bits,
    PopulationArrays,
    UCSParameters,
    unpack_bits,
)

__all__ = [
    'BACKENDS',
    'UCSParameters',
    'UCS',
    'ClassifierPopulation',
    'PopulationArrays',
    'kernels_available',
    'pack_bits',
    'unpack_bits',
    'multiplexer',
    'multiplexer_labels',
]
