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
The ``salience-ros`` subcommands, one module each.

They are registered in :data:`salience_ros.cli.COMMANDS`.

A command module has ``HELP`` (one line for ``salience-ros --help``), ``DESCRIPTION``,
``add_arguments(parser)`` and ``main(args) -> int`` (the exit code; ``args.ros_args`` holds what
followed a ``--ros-args``). A ValueError or OSError it raises becomes one error line and exit 2.
``options`` holds what several commands share, ``graph_client`` the short-lived client node of
``topic``, ``param`` and ``mask``.

May import ``core``, ``io``, ``reporting``, ``runner``, ``nodes`` and (``make-demo-bag`` only)
``demo``.
"""
