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
The ``salience-ros`` command line.

Registers the commands of :mod:`salience_ros.commands` and dispatches.

A command is a module ``salience_ros.commands.<module>`` with ``HELP`` (one line),
``DESCRIPTION``, ``add_arguments(parser)`` and ``main(args) -> int``. A trailing
``--ros-args ...`` is split off before parsing and handed over as ``args.ros_args`` (list of
str, possibly empty). A command of :data:`ROS_COMMANDS` gets the project's DDS setup first, also
when ``scripts/venv-run`` did not set it (an activated venv, any working directory): the
localhost Fast DDS profile from the installed share folder and ``ROS_DOMAIN_ID`` as given, else
the checkout's (:func:`salience_ros.runner.domains.apply_command_environment`). ValueError and
OSError are one ``salience-ros CMD: error: ...`` line and exit 2; Ctrl-C is exit 130.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: command name -> module of salience_ros.commands, in the order of ``--help``.
COMMANDS = {
    'evaluate': 'evaluate',
    'run': 'run',
    'replay': 'replay',
    'make-demo-bag': 'make_demo_bag',
    'bag-from-images': 'bag_from_images',
    'experiment': 'experiment',
    'advise-fov': 'advise_fov',
    'bag': 'bag',
    'demo': 'demo',
    'nordland': 'nordland',
    'topic': 'topic',
    'param': 'param',
    'mask': 'mask',
}
#: Commands that start or join a ROS graph (they get the DDS environment before they run).
ROS_COMMANDS = {'run', 'replay', 'demo', 'topic', 'param', 'mask'}


def command_module(name: str):
    """Return the module implementing command ``name``."""
    return importlib.import_module(f'{__package__}.commands.{COMMANDS[name]}')


class _Parser(argparse.ArgumentParser):
    """An argument mistake is one line (``PROG: error: ...``), not the usage block too."""

    def error(self, message: str):
        self.exit(2, f'{self.prog}: error: {message} (see {self.prog} --help)\n')


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog='salience-ros',
        description='Online SeqSLAM place recognition with learned image-region salience (ROS 2 '
        'Jazzy).',
        epilog="Run 'salience-ros COMMAND --help' for a command's options.",
    )
    commands = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for name in COMMANDS:
        module = command_module(name)
        command = commands.add_parser(name, help=module.HELP, description=module.DESCRIPTION)
        module.add_arguments(command)
        command.set_defaults(handler=module.main)
    return parser


def split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """``argv`` before a ``--ros-args`` and the ROS arguments after it (empty without one)."""
    if '--ros-args' not in argv:
        return argv, []
    cut = argv.index('--ros-args')
    return argv[:cut], argv[cut + 1:]


def _ros_environment() -> None:
    from .runner.domains import apply_command_environment

    try:
        apply_command_environment()
    except RuntimeError as error:  # no domain id left to claim
        raise ValueError(str(error)) from None


def main(argv: list[str] | None = None) -> int:
    argv, ros_args = split_ros_args(sys.argv[1:] if argv is None else list(argv))
    args = build_parser().parse_args(argv)
    args.ros_args = ros_args
    try:
        if args.command in ROS_COMMANDS:
            _ros_environment()
        return args.handler(args)
    except (ValueError, OSError) as error:
        print(f'salience-ros {args.command}: error: {error}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'salience-ros {args.command}: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
