"""ROS 2 nodes of salience_ros."""
