"""The ROS 2 nodes: short adapters from messages to the core's stream rule and back."""
