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
The algorithms, pure numpy/OpenCV (and the matcher's optional C kernels).

Preprocessing (``preprocess``), regions and masks (``regions``), SeqSLAM (``seqslam``), UCS
(``ucs``), the salience learner (``salience``) and evaluation (``evaluation``).

Functions validate their input and raise ValueError with the reason; options are keyword-only;
docstrings give units and the direction of every score. May import numpy, OpenCV and the
standard library only: never rclpy, message types or another layer of this package.
"""
