# Copyright 2026 motionte_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Launch the replay node alone with config/replay.yaml.

    ros2 launch motionte_ros replay.launch.py
    ros2 launch motionte_ros replay.launch.py recording:=/data/07_05.amc topic:=/people
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'motionte_ros'
ARGUMENTS = (
    ('recording', '', 'motion file or rosbag2 folder; empty: the files of replay.yaml'),
    ('topic', '', 'Skeleton topic; empty: the topic of replay.yaml (skeletons)'),
    ('namespace', '', 'namespace of the node'),
)


def _nodes(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name, _, _ in ARGUMENTS}
    overrides = {}
    if arg['recording']:
        overrides['files'] = [arg['recording']]
    if arg['topic']:
        overrides['topic'] = arg['topic']
    config = os.path.join(get_package_share_directory(PACKAGE), 'config', 'replay.yaml')
    return [Node(package=PACKAGE, executable='replay_node', name='motionte_replay',
                 namespace=arg['namespace'], output='screen',
                 parameters=[config] + ([overrides] if overrides else []))]


def generate_launch_description():
    """Declare the arguments; the node is made once their values are known."""
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=description)
         for name, default, description in ARGUMENTS]
        + [OpaqueFunction(function=_nodes)])
