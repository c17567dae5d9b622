"""Bag input/output (rosbag2 mcap and sqlite3) for salience_ros."""
