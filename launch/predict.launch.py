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
Launch the predictor (config/predict.yaml), optionally with replay, evaluator and RViz.

    ros2 launch motionte_ros predict.launch.py                     # replay the shipped clip
    ros2 launch motionte_ros predict.launch.py use_replay:=false input_topic:=/tracker/bodies
    ros2 launch motionte_ros predict.launch.py recording:=/data/walk.bvh rviz:=true

Parameters come from config/predict.yaml, config/replay.yaml and
config/evaluator.yaml, the files scripts/demo.sh uses; a launch argument
left empty keeps the file's value.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'motionte_ros'
ARGUMENTS = (
    ('model', '', 'checkpoint (.pt); empty: the model_path of predict.yaml (the shipped model)'),
    ('input_topic', '', 'Skeleton topic; empty: the topics in the config files (skeletons)'),
    ('namespace', '', 'namespace of every node'),
    ('use_replay', 'true', 'also start the replay node (and the evaluator)'),
    ('recording', '', 'motion file or rosbag2 folder to replay; empty: replay.yaml files'),
    ('evaluate', 'true', 'with use_replay: score the forecasts live (evaluator node)'),
    ('rviz', 'false', 'start rviz2 with config/predict.rviz'),
)


def _true(value: str) -> bool:
    return value.strip().lower() in ('true', '1', 'yes', 'on')


def _config(name: str):
    path = os.path.join(get_package_share_directory(PACKAGE), 'config', name)
    return [path] if os.path.isfile(path) else []


def _nodes(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name, _, _ in ARGUMENTS}
    namespace = arg['namespace']
    topic = arg['input_topic']
    predictor = {}
    if arg['model']:
        predictor['model_path'] = arg['model']
    if topic:
        predictor['input_topic'] = topic
    nodes = [Node(package=PACKAGE, executable='predictor_node', name='motion_predictor',
                  namespace=namespace, output='screen',
                  parameters=_config('predict.yaml') + ([predictor] if predictor else []))]
    if _true(arg['use_replay']):
        replay = {}
        if arg['recording']:
            replay['files'] = [arg['recording']]
        if topic:
            replay['topic'] = topic
        nodes.append(Node(package=PACKAGE, executable='replay_node', name='motionte_replay',
                          namespace=namespace, output='screen',
                          parameters=_config('replay.yaml') + ([replay] if replay else [])))
        if _true(arg['evaluate']):
            evaluator = {'skeleton_topic': topic} if topic else {}
            nodes.append(Node(package=PACKAGE, executable='evaluator_node',
                              name='motionte_evaluator', namespace=namespace, output='screen',
                              parameters=_config('evaluator.yaml')
                              + ([evaluator] if evaluator else [])))
    if _true(arg['rviz']):
        rviz_config = os.path.join(get_package_share_directory(PACKAGE), 'config',
                                   'predict.rviz')
        nodes.append(Node(package='rviz2', executable='rviz2', namespace=namespace,
                          arguments=['-d', rviz_config], output='screen'))
    return nodes


def generate_launch_description():
    """Declare the arguments; the nodes are made once their values are known."""
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=description)
         for name, default, description in ARGUMENTS]
        + [OpaqueFunction(function=_nodes)])
