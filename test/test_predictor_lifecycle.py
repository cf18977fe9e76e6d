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

"""The predictor's lifecycle, driven from this process through its services over DDS."""

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402, I100
from lifecycle_msgs.msg import State, Transition  # noqa: E402
from lifecycle_msgs.srv import ChangeState, GetState  # noqa: E402
from motionte_ros.body import skeleton  # noqa: E402
from motionte_ros.msg import MotionForecast, Skeleton  # noqa: E402
from motionte_ros.ros import conversions as conv  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, QoSReliabilityPolicy  # noqa: E402
from ros_helpers import node_process, ros_context, spin_until  # noqa: E402

NODE = ['-m', 'motionte_ros.ros.predictor_node']
RELIABLE = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
TOPIC = '/lifecycle_test/skeletons'
PERIOD_NS = 16_666_667


class _Manager:
    """A lifecycle manager and test graph: change_state, get_state, set_parameters, I/O."""

    def __init__(self, context, name='motion_predictor'):
        self.node = rclpy.create_node('lifecycle_test_manager', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.name = name
        self.change = self.node.create_client(ChangeState, f'/{name}/change_state')
        self.get = self.node.create_client(GetState, f'/{name}/get_state')
        self.set_params = self.node.create_client(SetParameters, f'/{name}/set_parameters')
        self.pub = self.node.create_publisher(Skeleton, TOPIC, RELIABLE)
        self.forecasts = []
        self.diagnostics = []
        self.node.create_subscription(MotionForecast, f'/{name}/forecast',
                                      self.forecasts.append, RELIABLE)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics,
                                      RELIABLE)

    def _on_diagnostics(self, msg):
        self.diagnostics += [s for s in msg.status if s.name == f'{self.name}: predictor']

    def call(self, client, request, timeout_s=60.0):
        assert client.wait_for_service(timeout_sec=60.0), f'no service {client.srv_name}'
        future = client.call_async(request)
        assert spin_until(self.executor, future.done, timeout_s), f'{client.srv_name} hangs'
        return future.result()

    def state(self) -> int:
        return self.call(self.get, GetState.Request()).current_state.id

    def transition(self, transition_id) -> bool:
        request = ChangeState.Request()
        request.transition.id = transition_id
        return self.call(self.change, request).success

    def set_string(self, name, value):
        param = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING,
                                                          string_value=value))
        return self.call(self.set_params, SetParameters.Request(parameters=[param])).results[0]

    def set_double(self, name, value):
        param = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                          double_value=value))
        return self.call(self.set_params, SetParameters.Request(parameters=[param])).results[0]

    def stream(self, frames, body_id='walker'):
        """Publish `frames` 60 Hz frames of a moving body, stamped in the recent past."""
        rng = np.random.default_rng(0)
        amp = rng.uniform(0.02, 0.1, size=(24, 3))
        start = self.node.get_clock().now().nanoseconds - 2 * 10 ** 9
        for i in range(frames):
            pose = skeleton.rest_pose_m() + amp * np.sin(0.08 * i) + [0.5, 0.0, 0.9]
            self.pub.publish(conv.skeleton_to_msg(start + i * PERIOD_NS, 'world', body_id,
                                                  skeleton.JOINT_NAMES, pose))
            self.executor.spin_once(timeout_sec=0.01)

    def settle(self, seconds):
        spin_until(self.executor, lambda: False, seconds)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


def _args(*params, name=None):
    args = [*NODE, '--ros-args', '-p', f'input_topic:={TOPIC}', '-p', 'input_qos:=reliable']
    if name:
        args += ['-r', f'__node:={name}']
    for p in params:
        args += ['-p', p]
    return args


def test_transitions_from_another_process_start_and_stop_inference(tmp_path, tiny_checkpoint):
    log = tmp_path / 'node.log'
    with node_process(_args(f'model_path:={tiny_checkpoint}', 'autostart:=false'), log) as proc, \
            ros_context() as context:
        manager = _Manager(context)
        assert manager.state() == State.PRIMARY_STATE_UNCONFIGURED
        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert manager.state() == State.PRIMARY_STATE_INACTIVE
        # Inactive: the model is loaded, but nobody subscribes to the input.
        manager.settle(1.0)
        assert manager.pub.get_subscription_count() == 0
        manager.stream(40)
        manager.settle(1.0)
        assert manager.forecasts == []
        assert manager.transition(Transition.TRANSITION_ACTIVATE)
        assert manager.state() == State.PRIMARY_STATE_ACTIVE
        assert spin_until(manager.executor, lambda: manager.pub.get_subscription_count() > 0,
                          30.0)
        manager.settle(0.3)
        manager.stream(40)
        assert spin_until(manager.executor, lambda: len(manager.forecasts) > 0, 20.0), \
            log.read_text()
        # Deactivated: unsubscribed, no more forecasts whatever is published.
        assert manager.transition(Transition.TRANSITION_DEACTIVATE)
        assert manager.state() == State.PRIMARY_STATE_INACTIVE
        manager.settle(0.5)
        seen = len(manager.forecasts)
        assert spin_until(manager.executor, lambda: manager.pub.get_subscription_count() == 0,
                          10.0)
        manager.stream(40, body_id='later')
        manager.settle(1.0)
        assert len(manager.forecasts) == seen
        assert {f.body_id for f in manager.forecasts} == {'walker'}
        assert manager.diagnostics[-1].level == DiagnosticStatus.OK
        assert {kv.key: kv.value for kv in manager.diagnostics[-1].values}[
            'lifecycle_state'] == 'inactive'
        # Cleanup frees the model; configure and activate again work.
        assert manager.transition(Transition.TRANSITION_CLEANUP)
        assert manager.state() == State.PRIMARY_STATE_UNCONFIGURED
        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert manager.transition(Transition.TRANSITION_ACTIVATE)
        assert spin_until(manager.executor, lambda: manager.pub.get_subscription_count() > 0,
                          30.0)
        manager.settle(0.3)
        manager.stream(40, body_id='again')
        assert spin_until(manager.executor, lambda: any(
            f.body_id == 'again' for f in manager.forecasts), 20.0), log.read_text()
        # Shutdown from active: the node finalizes and its process ends with 0.
        assert manager.transition(Transition.TRANSITION_ACTIVE_SHUTDOWN)
        assert proc.wait(timeout=20) == 0
        manager.close()
    text = log.read_text()
    assert 'inactive: input unsubscribed' in text and 'finalized' in text


def _last_status(manager):
    return manager.diagnostics[-1] if manager.diagnostics else None


def test_a_bad_model_or_parameter_leaves_it_unconfigured_and_alive(tmp_path, tiny_checkpoint):
    missing = tmp_path / 'missing.pt'
    mismatched = tmp_path / 'mismatched.pt'
    import torch
    torch.save({'format': 'something else'}, mismatched)
    cases = {  # node name -> (parameters, what the log and /diagnostics must say)
        'bad_path': ((f'model_path:={missing}',), f'{missing}: no such checkpoint file'),
        'bad_file': ((f'model_path:={mismatched}',), f'{mismatched}: not a motionte checkpoint'),
        'bad_rate': ((f'model_path:={tiny_checkpoint}', 'predict_rate_hz:=-5.0'),
                     'predict_rate_hz = -5.0 is outside its range [0.1, 250]'),
    }
    with ros_context() as context:
        for name, (params, expected) in cases.items():
            log = tmp_path / f'{name}.log'
            with node_process(_args(*params, name=name), log) as proc:
                manager = _Manager(context, name)
                assert manager.state() == State.PRIMARY_STATE_UNCONFIGURED
                assert spin_until(manager.executor, lambda: _last_status(manager) is not None,
                                  30.0)
                status = _last_status(manager)
                assert status.level == DiagnosticStatus.ERROR and expected in status.message
                assert proc.poll() is None, 'the node died'
                assert expected in log.read_text()
                if name == 'bad_rate':
                    # Set while unconfigured, a bad value is refused at once with the reason.
                    refused = manager.set_double('predict_rate_hz', 0.0)
                    assert not refused.successful and 'predict_rate_hz' in refused.reason
                    assert manager.set_double('predict_rate_hz', 60.0).successful
                else:
                    assert manager.set_string('model_path', str(tiny_checkpoint)).successful
                # Fixed: configure and activate succeed, and forecasts flow.
                assert manager.transition(Transition.TRANSITION_CONFIGURE), log.read_text()
                assert manager.transition(Transition.TRANSITION_ACTIVATE)
                assert spin_until(manager.executor, lambda: _last_status(manager).level
                                  == DiagnosticStatus.OK, 30.0)
                # While configured, a start-up parameter cannot change.
                frozen = manager.set_string('model_path', str(missing))
                assert not frozen.successful and 'unconfigured' in frozen.reason
                assert spin_until(manager.executor,
                                  lambda: manager.pub.get_subscription_count() > 0, 30.0)
                manager.settle(0.3)
                manager.stream(40)
                assert spin_until(manager.executor, lambda: len(manager.forecasts) > 0, 20.0)
                manager.close()
            assert proc.returncode == 0  # stopped by SIGTERM


def test_a_failed_configure_can_be_retried_in_process(tiny_checkpoint, tmp_path):
    from motionte_ros.ros.predictor_node import PredictorNode
    from rclpy.parameter import Parameter as NodeParameter
    with ros_context() as context:
        node = PredictorNode(context=context, parameter_overrides=[
            NodeParameter('model_path', value=str(tmp_path / 'none.pt'))])
        assert node.lifecycle_state() == 'unconfigured' and node.predictor is None
        assert 'no such checkpoint file' in node._error
        node.set_parameters([NodeParameter('model_path', value=str(tiny_checkpoint))])
        node.trigger_configure()
        assert node.lifecycle_state() == 'inactive' and node.predictor is not None
        assert node._error == ''
        node.trigger_cleanup()
        assert node.predictor is None and node.checkpoint is None
        node.destroy_node()
