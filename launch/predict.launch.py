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
Launch the predictor only (a lifecycle node), beside a live tracker; optionally RViz.

    ros2 launch motionte_ros predict.launch.py input_topic:=/tracker/bodies
    ros2 launch motionte_ros predict.launch.py namespace:=robot1 rviz:=true
    ros2 launch motionte_ros predict.launch.py autostart:=false   # a lifecycle manager drives it
    ros2 launch motionte_ros predict.launch.py --show-args

No replay and no evaluator: the demo graph is demo.launch.py.  With
autostart (default) this launch configures the predictor, activates it once
it is inactive, and fails (exit status 1) if the predictor ends up
unconfigured by a failed transition (bad model or parameter).  The predictor
is required: when its process ends the launch shuts down, with exit status
1 if it died (killed, crashed) rather than being stopped; Ctrl-C exits 0.
The plan (arguments, parameters, RViz config, the shutdown rules) is
motionte_ros/ros/launch_plan.py; the handlers motionte_ros/ros/launch_actions.py.
"""

from pathlib import Path
import tempfile

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from lifecycle_msgs.msg import Transition
from motionte_ros.ros import launch_actions, launch_plan as plan


def _action(node: plan.NodePlan):
    """Return the launch_ros action of a node plan."""
    kind = LifecycleNode if node.lifecycle else Node
    return kind(package=node.package, executable=node.executable, name=node.name,
                namespace=node.namespace, output='screen', parameters=list(node.parameters),
                arguments=list(node.arguments))


def _change_state(node, transition_id):
    return EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(node),
                                       transition_id=transition_id))


def predictor_actions(arg: dict, config_dir: Path, autostart: bool) -> list:
    """Return the predictor, its lifecycle handlers and the shutdown-when-it-exits handler."""
    predictor = _action(plan.predictor_plan(arg, config_dir))
    actions = [
        RegisterEventHandler(OnProcessExit(
            target_action=predictor,
            on_exit=launch_actions.on_required_exit(plan.PREDICTOR_NAME))),
        predictor,
    ]
    if autostart:
        actions += [
            RegisterEventHandler(OnStateTransition(
                target_lifecycle_node=predictor, start_state='configuring',
                goal_state='inactive',
                entities=[_change_state(predictor, Transition.TRANSITION_ACTIVATE)])),
            RegisterEventHandler(launch_actions.shutdown_when_unconfigured(predictor)),
            _change_state(predictor, Transition.TRANSITION_CONFIGURE),
        ]
    return actions


def _nodes(context):
    arg = {name: LaunchConfiguration(name).perform(context)
           for name, *_ in plan.PREDICT_ARGUMENTS}
    config_dir = Path(get_package_share_directory(plan.PACKAGE)) / 'config'
    actions = []
    if plan.is_true(arg['rviz']):  # checked first: a missing rviz2 starts no node at all
        rviz = plan.rviz_plan(arg, config_dir, Path(tempfile.mkdtemp(prefix='motionte_rviz_')),
                              get_package_prefix)
        actions.append(_action(rviz))
    return predictor_actions(arg, config_dir, plan.is_true(arg['autostart'])) + actions


def generate_launch_description():
    """Declare the arguments (--show-args); the nodes are made once their values are known."""
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=description,
                               **({'choices': list(choices)} if choices else {}))
         for name, default, description, choices in plan.PREDICT_ARGUMENTS]
        + [OpaqueFunction(function=_nodes)])
