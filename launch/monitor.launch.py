"""Launch the G25 monitor: the simulator and fatigue nodes in one process (``monitor``).

    ros2 launch g25_monitor monitor.launch.py [namespace:=NS] [params_file:=FILE]
        [use_sim_time:=true]

``params_file`` defaults to the installed ``config/monitor.yaml`` (the nodes' defaults; its
``/**/simulator_node`` and ``/**/fatigue_node`` keys apply under any namespace); ``namespace``
pushes both nodes, their topics and ``~/`` names into ``NS`` (``/diagnostics`` stays global).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of both nodes (empty: the root)'),
        DeclareLaunchArgument(
            'params_file', description='ROS 2 params file of simulator_node and fatigue_node',
            default_value=PathJoinSubstitution([FindPackageShare('g25_monitor'), 'config',
                                                'monitor.yaml'])),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='take time from /clock (bag replay)'),
        Node(package='g25_monitor', executable='monitor', output='screen', emulate_tty=True,
             namespace=LaunchConfiguration('namespace'),
             parameters=[LaunchConfiguration('params_file'),
                         {'use_sim_time': ParameterValue(LaunchConfiguration('use_sim_time'),
                                                         value_type=bool)}]),
    ])
