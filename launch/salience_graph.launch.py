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
ROS 2 launch file for users with a full ROS 2 Jazzy install.

ros2 launch salience_ros salience_graph.launch.py

Starts the nodes of ``salience_ros.runner.graph`` (the description ``salience-ros run`` follows
too) with their parameter files and fixed parameters: camera and SeqSLAM always, the learner
with ``learn:=true``, the replay (publishing /clock) with ``bag:=PATH``; ``use_sim_time:=true``
makes the nodes follow that /clock (default false: wall time, for a live camera). Every name is
relative: ``ros2 launch ... --ros-args`` is not needed, push the launch into a namespace
(``PushRosNamespace``) and the whole graph, the replayed bag included, moves. Without a full ROS
install (no launch package on PyPI) use ``salience-ros run`` instead.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare
from salience_ros.runner import graph


def _condition(node: graph.GraphNode):
    if node.replay:
        return IfCondition(PythonExpression(["'", LaunchConfiguration('bag'), "' != ''"]))
    if node.learner_only:
        return IfCondition(LaunchConfiguration('learn'))
    return None


def generate_launch_description():
    config = PathJoinSubstitution([FindPackageShare(graph.PACKAGE), 'config'])
    actions = [
        DeclareLaunchArgument(name, default_value=default, description=description)
        for name, (default, description) in graph.LAUNCH_ARGUMENTS.items()
    ]
    for node in graph.NODES:
        parameters = [PathJoinSubstitution([config, node.params_file]), dict(node.fixed)]
        if node.launch_arguments:
            parameters.append(
                {
                    name: LaunchConfiguration(argument)
                    for name, argument in node.launch_arguments.items()
                }
            )
        actions.append(
            Node(
                package=graph.PACKAGE,
                executable=node.executable,
                name=node.name,
                output='screen',
                condition=_condition(node),
                parameters=parameters,
            )
        )
    return LaunchDescription(actions)
