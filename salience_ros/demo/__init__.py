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
Synthetic demo data: a seeded route world (pure numpy + OpenCV) and the bundled demo bag.

May import ``core`` and ``io``; nothing outside ``demo`` imports it but the
``make-demo-bag`` command and tests.
"""

from .world import Conditions, default_conditions, Frame, render_route, RouteTraverse, RouteWorld

__all__ = [
    'Conditions',
    'Frame',
    'RouteTraverse',
    'RouteWorld',
    'default_conditions',
    'render_route',
]
