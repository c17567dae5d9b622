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
Data in and out.

Rosbag2 bags (``bags``, ``image_bags``), image messages <-> numpy (``image_messages``), image
folders (``images``), template maps (``maps``), ground truth (``ground_truth``, ``positions``),
parameter files as rcl reads them (``parameter_files``), the nodes' parameters, their checker and
mask files (``parameters``), the package's data folders (``share``) and atomic writes (``files``).

May import ``core``, rosbags, mcap, yaml, rclpy's parameter-file parser (``rclpy.parameter``) and
message classes passed in by callers; never the rest of rclpy, ``nodes``, ``commands``, ``runner``,
``reporting`` or ``demo``.
"""
