"""Running the node graph: DDS confined to this machine, child processes, the ``run`` runner.

May import ``core``, ``io``, ``reporting`` and rclpy; never ``commands``.
"""
