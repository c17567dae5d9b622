"""
The ROS 2 nodes, thin rclpy shells over the core.

``camera_node``, ``seqslam_node``, ``learner_node`` and ``replay_node``, built from one ``toolkit``
(QoS profiles, message builders, parameter declaration and validation, throttled warnings,
``main``).

May import ``core``, ``io`` and rclpy; never ``commands``, ``runner``, ``reporting`` or ``demo``.
"""
