"""Everything that imports rclpy: the runtime (node base, fast loop, wire codec, conversions, QoS, interface
table), the nodes, the launch supervisor and tools such as FSW substitution."""
