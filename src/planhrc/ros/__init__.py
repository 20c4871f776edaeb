"""planhrc on ROS 2: message conversions, nodes and the loopback network setup (docs/ros.md).

Installed by the ``ros`` extra and never imported by the core. Import ``planhrc.ros.network``
and call ``configure`` before anything that loads rclpy.
"""
