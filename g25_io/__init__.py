"""Reading and writing bags, the contract's topic table, offline replay and synthetic sea trials.

No rclpy here: this layer sits between the physics (``g25_dynamics``, ``g25_fatigue``) and the
ROS shell (``g25_monitor``).
"""
