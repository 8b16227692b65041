"""magsat_ros: Magsat flight-software-in-the-loop emulator (physics core, ROS 2 nodes, bags, gap diagnosis)."""
__version__ = "0.1.0"
