"""Data in and out: rosbag2 bags (``bags``, ``image_bags``), image messages <-> numpy
(``image_messages``), image folders (``images``), template maps (``maps``), ground truth
(``ground_truth``, ``positions``), parameter and mask files (``parameters``), the package's data
folders (``share``) and atomic writes (``files``).

May import ``core``, rosbags, mcap, yaml and message classes passed in by callers; never rclpy,
``nodes``, ``commands``, ``runner``, ``reporting`` or ``demo``.
"""
