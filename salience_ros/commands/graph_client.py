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
What the graph commands (``topic``, ``param``, ``mask``) share: a short-lived client node.

:class:`ClientNode` joins the ROS graph of this shell: the project's DDS setup (the localhost
Fast DDS profile, ``ROS_DOMAIN_ID`` of the environment as ``scripts/venv-run`` sets it, ROS's
default 0 when unset), an rclpy context of its own with rclpy's signal handling off (Ctrl-C is a
plain KeyboardInterrupt here), a hidden node (``_salience_ros_cli_<pid>``, no parameter
services). It waits a bounded time for a node or topic to appear and calls services with a
deadline; what the graph does not give is a :class:`GraphError`, one line and exit 1
(:func:`graph_command`), as ``ros2`` exits 1 on "Node not found".
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import time

from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from ..runner.dds import apply_localhost_environment, restore_environment, validate_domain_id

#: Seconds to wait for a node's parameter service to answer.
SERVICE_TIMEOUT_S = 10.0


class GraphError(Exception):
    """
    The graph does not have what was asked for: one line, exit 1.

    A node, a topic, an answer.
    """


def graph_command(main):
    """
    Wrap a command's ``main(args)``.

    A :class:`GraphError` is ``salience-ros CMD VERB: reason`` on stderr and exit 1.
    """

    @functools.wraps(main)
    def wrapper(args) -> int:
        try:
            return main(args)
        except GraphError as error:
            verb = getattr(args, 'verb', '')
            print(
                f'salience-ros {args.command}{" " + verb if verb else ""}: {error}',
                file=sys.stderr,
            )
            return 1

    return wrapper


def domain_id() -> int:
    """
    Return the ROS domain of this shell.

    ``ROS_DOMAIN_ID`` (0..101), 0 when unset (ValueError when invalid).
    """
    text = os.environ.get('ROS_DOMAIN_ID', '').strip()
    try:
        return validate_domain_id(text) if text else 0
    except ValueError as error:
        raise ValueError(f'ROS_DOMAIN_ID={text}: {error}') from None


def absolute_node_name(name: str) -> str:
    """``seqslam_node`` -> ``/seqslam_node`` (as ``ros2`` reads a node argument)."""
    return name if name.startswith('/') else '/' + name


def add_spin_time(parser, default: float, what: str) -> None:
    """Add the ``--spin-time SEC`` option of the graph commands (``ros2``'s discovery wait)."""
    parser.add_argument(
        '--spin-time',
        type=seconds_argument,
        default=default,
        metavar='SEC',
        help=f'wait up to SEC s for {what} to be discovered (default {default:g})',
    )


def seconds_argument(text: str) -> float:
    """Argparse type: a finite number of seconds >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'invalid number of seconds: {text!r}') from None
    if not 0 <= value < float('inf'):
        raise argparse.ArgumentTypeError(f'must be a finite number of seconds >= 0, got {text}')
    return value


class ClientNode:
    """
    A hidden node on this shell's domain, torn down on exit.

    ``with ClientNode(args) as client:``.
    """

    def __init__(self, args=None) -> None:
        self.domain = domain_id()
        self._ros_args = list(getattr(args, 'ros_args', None) or [])
        self._previous_environment = None
        self.context = self.node = self.executor = None

    def __enter__(self) -> ClientNode:
        self._previous_environment = apply_localhost_environment(self.domain)
        try:
            self.context = rclpy.Context()
            argv = (
                ['salience-ros', '--ros-args', *self._ros_args]
                if self._ros_args
                else ['salience-ros']
            )
            try:
                rclpy.init(
                    args=argv,
                    context=self.context,
                    domain_id=self.domain,
                    signal_handler_options=SignalHandlerOptions.NO,
                )
            except Exception as error:  # noqa: BLE001 - malformed --ros-args: one line, exit 2
                raise ValueError(
                    f'--ros-args {" ".join(self._ros_args)}: rclpy refuses them: '
                    f'{" ".join(str(error).split())}'
                ) from None
            self.node = Node(
                f'_salience_ros_cli_{os.getpid()}',
                context=self.context,
                start_parameter_services=False,
            )
            self.executor = SingleThreadedExecutor(context=self.context)
            self.executor.add_node(self.node)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *_exc) -> None:
        if self.executor is not None:
            self.executor.shutdown(timeout_sec=1.0)
        if self.node is not None:
            self.node.destroy_node()
        if self.context is not None:
            rclpy.try_shutdown(context=self.context)
        if self._previous_environment is not None:
            restore_environment(self._previous_environment)
        self.context = self.node = self.executor = self._previous_environment = None

    # -- waiting ---------------------------------------------------------
    def spin_until(self, condition, timeout: float | None, *, period: float = 0.05) -> bool:
        """
        Serve callbacks until ``condition()`` holds or ``timeout`` s pass (None: no end).

        Returns whether it holds.

        Each wait is at most ``period`` s, so a Ctrl-C is seen within that time.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        while not condition():
            if deadline is not None and time.monotonic() >= deadline:
                return bool(condition())
            self.executor.spin_once(timeout_sec=period)
        return True

    def node_names(self) -> set[str]:
        """Full names of the visible (not hidden) nodes of the graph."""
        return {
            namespace.rstrip('/') + '/' + name
            for name, namespace in self.node.get_node_names_and_namespaces()
            if name and not name.startswith('_')
        }

    def wait_for_node(self, name: str, timeout: float) -> str:
        """
        Return the full name of node ``name`` once it is discovered.

        GraphError naming it after ``timeout`` s.
        """
        full = absolute_node_name(name)
        if not self.spin_until(lambda: full in self.node_names(), timeout):
            raise GraphError(
                f'Node not found: {full} (ROS domain {self.domain}; a graph of another shell is '
                f'reached with its ROS_DOMAIN_ID)'
            )
        return full

    # -- services --------------------------------------------------------
    def call(self, service_type, service: str, request, *, timeout: float = SERVICE_TIMEOUT_S):
        """
        Return the response of ``service`` to ``request``.

        GraphError when it is not there or does not answer.
        """
        client = self.node.create_client(service_type, service)
        try:
            if not self.spin_until(client.service_is_ready, 5.0):
                raise GraphError(f'service {service} not available')
            future = client.call_async(request)
            if not self.spin_until(future.done, timeout):
                raise GraphError(f'{service} did not answer within {timeout:g} s')
            response = future.result()
            if response is None:
                raise GraphError(f'{service} failed: {future.exception()}')
            return response
        finally:
            self.node.destroy_client(client)

    def list_parameters(self, node: str) -> list[str]:
        """Sorted parameter names of ``node`` (full name)."""
        response = self.call(ListParameters, f'{node}/list_parameters', ListParameters.Request())
        return sorted(response.result.names)

    def get_parameters(self, node: str, names: list[str]) -> list:
        """
        Return the ``ParameterValue``s of ``names`` on ``node``.

        GraphError naming the first that is not set.
        """
        response = self.call(
            GetParameters, f'{node}/get_parameters', GetParameters.Request(names=names)
        )
        if len(response.values) != len(
            names
        ):  # rclpy answers nothing when one of them is not declared
            which = repr(names[0]) if len(names) == 1 else 'one of ' + ', '.join(names)
            raise GraphError(f'Parameter not set: {node} has no parameter {which}')
        return list(response.values)

    def set_parameter(self, node: str, name: str, value):
        """
        Set ``name`` to ``value`` (a ``ParameterValue``) on ``node``.

        Returns the node's ``SetParametersResult``.
        """
        request = SetParameters.Request(parameters=[ParameterMsg(name=name, value=value)])
        response = self.call(SetParameters, f'{node}/set_parameters', request)
        if len(response.results) != 1:
            raise GraphError(
                f'{node}/set_parameters answered {len(response.results)} results for one parameter'
            )
        return response.results[0]
