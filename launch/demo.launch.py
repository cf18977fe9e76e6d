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
Launch the demo graph: replay -> predictor -> evaluator (the launch form of scripts/demo.sh).

    ros2 launch motionte_ros demo.launch.py                       # the shipped CMU clip
    ros2 launch motionte_ros demo.launch.py recording:=/data/walk.bvh rviz:=true
    ros2 launch motionte_ros demo.launch.py namespace:=robot1 replay_topic:=demo/skeletons
    ros2 launch motionte_ros demo.launch.py loop:=false           # play once, then exit 0
    ros2 launch motionte_ros demo.launch.py --show-args

The predictor comes from predict.launch.py (same arguments, lifecycle and
shutdown rules), reading `replay_topic`, which is the only topic the replay
publishes on; `input_topic` (a live tracker topic) is refused.  The replay
is required too: with `loop:=false` it exits 0 once the recording has played
(its exit_when_done) and the demo shuts down with exit status 0; a replay
that dies fails the launch (exit status 1).
"""

from pathlib import Path

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, IncludeLaunchDescription, OpaqueFunction,
                            RegisterEventHandler)
from launch.event_handlers import OnProcessExit
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from motionte_ros.ros import launch_actions, launch_plan as plan


def _nodes(context):
    arg = {name: LaunchConfiguration(name).perform(context)
           for name, *_ in plan.DEMO_ARGUMENTS}
    share = Path(get_package_share_directory(plan.PACKAGE))
    predictor_arg, plans = plan.demo_plans(arg, share / 'config')  # refuses input_topic
    if plan.is_true(arg['rviz']):
        plan.check_rviz(get_package_prefix)  # before any node of the demo starts
    predictor = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(str(share / 'launch' / 'predict.launch.py')),
        launch_arguments=predictor_arg.items())
    nodes = [Node(package=p.package, executable=p.executable, name=p.name,
                  namespace=p.namespace, output='screen', parameters=list(p.parameters),
                  arguments=list(p.arguments)) for p in plans]
    replay = nodes[0]
    done = 'exited' if plan.is_true(arg['loop']) else 'finished'
    return [predictor, RegisterEventHandler(OnProcessExit(
        target_action=replay,
        on_exit=launch_actions.on_required_exit(plan.REPLAY_NAME, done)))] + nodes


def generate_launch_description():
    """Declare the arguments (--show-args); the nodes are made once their values are known."""
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=description,
                               **({'choices': list(choices)} if choices else {}))
         for name, default, description, choices in plan.DEMO_ARGUMENTS]
        + [OpaqueFunction(function=_nodes)])
