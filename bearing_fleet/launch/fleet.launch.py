"""The fleet as a ros2 launch file: the same processes as the ``fleet`` executable.

    ros2 launch bearing_fleet fleet.launch.py fleet_file:=<fleet.yaml>

The same processes as the ``fleet`` executable, from the same fleet file (validated by
:func:`bearing_fleet.fleet_file.load_fleet`; docs/fleet.md): every node of every rig in its own
namespace with the parameters and remappings the launcher gives it.

UNTESTED HERE: ``launch`` / ``launch_ros`` are not installable with the ROS 2 wheels from PyPI,
so this file has never run on this project's machines; it is written for a ROS 2 Jazzy
installation. It has no status table and no ``on_failure`` policy: launch's own event handling
applies (a node that dies is logged; Ctrl-C stops all). The ``fleet`` executable is the tested way.
"""
import time

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from bearing_fleet.fleet_file import load_fleet, resolve_fleet_file


def _nodes(context, *args, **kwargs):
    fleet = load_fleet(resolve_fleet_file(LaunchConfiguration('fleet_file').perform(context)))
    env = {'ROS_DOMAIN_ID': str(fleet.domain_id)} if fleet.domain_id is not None else {}
    out = []
    for spec in fleet.nodes(time.strftime('%Y%m%d-%H%M%S')):
        out.append(Node(package=spec.package, executable=spec.executable, name=spec.node,
                        namespace=spec.rig or '/', parameters=[dict(spec.parameters)],
                        remappings=list(spec.remaps.items()), additional_env=env, output='screen'))
    return out


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('fleet_file', default_value='two_rigs',
                              description='fleet YAML file, or the name of a bundled one '
                                          '(two_rigs)'),
        OpaqueFunction(function=_nodes),
    ])
