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
