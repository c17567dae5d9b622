"""
salience_ros: online SeqSLAM place recognition with UCS-learned image-region salience.

Layers, each importing only those before it: ``core`` (algorithms, no ROS), ``io`` (bags,
messages, files), ``reporting`` (figures, tables, progress), ``nodes`` (the rclpy nodes),
``runner`` (DDS on this machine, processes, the graph run), ``commands`` (the ``salience-ros``
subcommands, registered by ``cli``). ``demo`` holds the synthetic route of the bundled bag.
"""

__version__ = '0.1.0'
