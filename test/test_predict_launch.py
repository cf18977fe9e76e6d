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
launch_testing: demo.launch.py (which includes predict.launch.py) under a namespace.

The launch drives the predictor's lifecycle (configure, then activate once
inactive); forecasts, action labels and live errors must arrive under the
namespace, the predictor must report the active state over ~/get_state, and
every process must exit with 0 when the launch shuts down.  Needs a ROS 2
distro (launch, launch_ros, launch_testing, launch_testing_ros); skips where
they are not installed.
Run with `launch_test test/test_predict_launch.py` or through colcon test.
"""

import os
from pathlib import Path
import tempfile
import time
import unittest

import pytest

launch_testing = pytest.importorskip(
    'launch_testing', reason='launch_testing is not installed (it comes with a ROS 2 distro)')
pytest.importorskip('launch_ros', reason='launch_ros is not installed')
pytest.importorskip('launch_testing_ros', reason='launch_testing_ros is not installed')

from ament_index_python.packages import get_package_share_directory  # noqa: E402, I100
import launch  # noqa: E402
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
import launch_testing.actions  # noqa: E402
import launch_testing.asserts  # noqa: E402
import launch_testing.markers  # noqa: E402
from launch_testing_ros import WaitForTopics  # noqa: E402
from lifecycle_msgs.msg import State  # noqa: E402
from lifecycle_msgs.srv import GetState  # noqa: E402
from motionte_ros.msg import ActionEstimate, ForecastError, MotionForecast  # noqa: E402
import rclpy  # noqa: E402

TIMEOUT_S = 120.0   # model loading and torch import take a while on a small CPU
NAMESPACE = 'robot1'


def _model() -> str:
    """Return the shipped model, else a tiny synthetic checkpoint made for this test."""
    folder = Path(get_package_share_directory('motionte_ros')) / 'models'
    shipped = sorted(folder.glob('*.pt'))
    if shipped:
        return ''   # predict.yaml's model_path (the shipped model)
    from motionte_ros.training.tiny import make_tiny_checkpoint
    return str(make_tiny_checkpoint(Path(tempfile.mkdtemp()) / 'tiny.pt'))


@pytest.mark.launch_test
@launch_testing.markers.keep_alive
def generate_test_description():
    """Include demo.launch.py: replay (the shipped clip), predictor and evaluator."""
    launch_file = os.path.join(get_package_share_directory('motionte_ros'), 'launch',
                               'demo.launch.py')
    included = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(launch_file),
        launch_arguments={'model': _model(), 'namespace': NAMESPACE, 'evaluate': 'true',
                          'autostart': 'true', 'log_level': 'info', 'use_sim_time': 'false',
                          'rviz': 'false'}.items())
    return launch.LaunchDescription([included, launch_testing.actions.ReadyToTest()])


class TestGraphRuns(unittest.TestCase):
    """While the graph runs: its outputs arrive over DDS."""

    def test_forecasts_and_action_labels_arrive(self):
        topics = [(f'/{NAMESPACE}/motion_predictor/forecast', MotionForecast),
                  (f'/{NAMESPACE}/motion_predictor/action', ActionEstimate)]
        with WaitForTopics(topics, timeout=TIMEOUT_S) as wait:
            self.assertEqual(wait.topics_received(), {name for name, _ in topics})

    def test_the_evaluator_scores_the_forecasts(self):
        topics = [(f'/{NAMESPACE}/motionte_evaluator/error', ForecastError)]
        with WaitForTopics(topics, timeout=TIMEOUT_S) as wait:
            self.assertEqual(wait.topics_received(), {f'/{NAMESPACE}/motionte_evaluator/error'})

    def test_the_launch_activated_the_predictor(self):
        rclpy.init()
        node = rclpy.create_node('launch_test_lifecycle_client')
        try:
            client = node.create_client(GetState, f'/{NAMESPACE}/motion_predictor/get_state')
            self.assertTrue(client.wait_for_service(timeout_sec=TIMEOUT_S))
            deadline = time.monotonic() + TIMEOUT_S
            state = None
            while time.monotonic() < deadline and state != State.PRIMARY_STATE_ACTIVE:
                future = client.call_async(GetState.Request())
                rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
                state = future.result().current_state.id if future.done() else None
                time.sleep(0.5)
            self.assertEqual(state, State.PRIMARY_STATE_ACTIVE)
        finally:
            node.destroy_node()
            rclpy.shutdown()


@launch_testing.post_shutdown_test()
class TestShutdown(unittest.TestCase):
    """After shutdown: every node stopped cleanly."""

    def test_every_process_exits_with_zero(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)
