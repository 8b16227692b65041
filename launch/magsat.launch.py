"""ROS-native launch file (``ros2 launch magsat_ros magsat.launch.py days:=1.0 lockstep:=true``).

For users with a full ROS 2 Jazzy install (``ros2 launch`` is not on PyPI, so the project's own launcher,
``magsat launch``, is the main way to start the graph and the one the tests exercise). Same nodes, same
parameter file, use_sim_time on; set ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST in the shell.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    config = os.path.join(get_package_share_directory("magsat_ros"), "config", "magsat.yaml")
    days = LaunchConfiguration("days")
    lockstep = LaunchConfiguration("lockstep")
    rate = LaunchConfiguration("real_time_factor")
    common = [config, {"use_sim_time": True}]
    nodes = [Node(package="magsat_ros", executable=name, name=name, parameters=common, output="screen")
             for name in ("ir_scanner", "gyro", "fsw")]
    nodes.append(Node(package="magsat_ros", executable="plant", name="plant", output="screen",
                      parameters=common + [{"days": days, "lockstep": lockstep, "real_time_factor": rate}]))
    return LaunchDescription([
        DeclareLaunchArgument("days", default_value="1.0", description="simulated days"),
        DeclareLaunchArgument("lockstep", default_value="true", description="deterministic lockstep clock"),
        DeclareLaunchArgument("real_time_factor", default_value="1.0", description="free-running speed"),
        *nodes,
    ])
