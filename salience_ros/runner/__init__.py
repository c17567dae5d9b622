"""
Running the node graph.

Its description (``graph``), DDS confined to this machine (``dds``), child processes in process
groups (``supervisor``), the recorder node (``recorder``) and ``run``.

May import ``core``, ``io``, ``reporting``, ``nodes.toolkit`` (QoS profiles) and rclpy; never
``commands`` or ``demo``. ``graph`` and ``supervisor`` import neither rclpy nor launch.
"""
