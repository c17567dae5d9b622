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
salience_ros: online SeqSLAM place recognition with UCS-learned image-region salience.

Layers, each importing only those before it: ``core`` (algorithms, no ROS), ``io`` (bags,
messages, files), ``reporting`` (figures, tables, progress), ``nodes`` (the rclpy nodes),
``runner`` (DDS on this machine, processes, the graph run), ``commands`` (the ``salience-ros``
subcommands, registered by ``cli``). ``demo`` holds the synthetic route of the bundled bag.
"""

__version__ = '0.1.0'
