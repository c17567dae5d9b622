"""ROS 2 launch file for users with a full ROS 2 Jazzy install (ros2 launch salience_ros salience_graph.launch.py).

Starts the camera and SeqSLAM nodes with the shipped parameter files and sim time; with
``bag:=PATH`` it also plays the bag through the replay node (publishing /clock). Without a
full ROS install (no launch package on PyPI) use ``salience-ros run`` instead.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    config = PathJoinSubstitution([FindPackageShare("salience_ros"), "config"])
    bag = LaunchConfiguration("bag")
    sim_time = {"use_sim_time": True}
    return LaunchDescription([
        DeclareLaunchArgument("bag", default_value="", description="rosbag2 bag to replay (empty: none)"),
        DeclareLaunchArgument("reference_frames", default_value="0",
                              description="the first N frames become the map (localise mode)"),
        DeclareLaunchArgument("rate", default_value="1.0", description="replay speed factor"),
        DeclareLaunchArgument("learn", default_value="false", description="also run the UCS learner node"),
        Node(package="salience_ros", executable="camera_node", name="camera_node", output="screen",
             parameters=[PathJoinSubstitution([config, "camera_node.yaml"]), sim_time]),
        Node(package="salience_ros", executable="seqslam_node", name="seqslam_node", output="screen",
             parameters=[PathJoinSubstitution([config, "seqslam_node.yaml"]), sim_time,
                         {"reference_frames": LaunchConfiguration("reference_frames")}]),
        Node(package="salience_ros", executable="learner_node", name="learner_node", output="screen",
             condition=IfCondition(LaunchConfiguration("learn")),
             parameters=[PathJoinSubstitution([config, "learner_node.yaml"]), sim_time,
                         {"reference_frames": LaunchConfiguration("reference_frames")}]),
        Node(package="salience_ros", executable="replay_node", name="replay_node", output="screen",
             condition=IfCondition(PythonExpression(["'", bag, "' != ''"])),
             parameters=[PathJoinSubstitution([config, "replay_node.yaml"]),
                         {"bag_path": bag, "rate": LaunchConfiguration("rate"),
                          "wait_for_subscribers": 30.0}]),
    ])
