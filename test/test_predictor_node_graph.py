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
What a graph user can do to the predictor node beyond its input, for real over DDS.

Simulated time (use_sim_time, /clock), input_topic names, an unconfigured
node's /diagnostics and a second publisher reusing a body's id.
"""

import signal
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from motionte_ros.body import skeleton  # noqa: E402
from motionte_ros.ros import conversions as conv  # noqa: E402
from rcl_interfaces.msg import Parameter as ParameterMsg  # noqa: E402
from rcl_interfaces.msg import ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from ros_helpers import node_process, ros_context, spin_until  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from test_predictor_node import _args, _Graph, RELIABLE  # noqa: E402
from test_predictor_node_limits import _call, _Streamer, EVENT_TIMEOUT_S  # noqa: E402

NAMES = skeleton.JOINT_NAMES


@pytest.fixture(scope='module')
def model_path(tiny_checkpoint):
    return tiny_checkpoint


def _status(graph, name='motion_predictor: predictor'):
    """Return the newest /diagnostics status called `name` (None before one came)."""
    for array in reversed(graph.got[DiagnosticArray]):
        for status in array.status:
            if status.name == name:
                return status
    return None


def test_simulated_time_is_a_start_up_choice_and_a_bad_clock_is_refused(tmp_path, model_path):
    log = tmp_path / 'node.log'
    with node_process(_args(model_path, 'use_sim_time:=true'), log) as proc, \
            ros_context() as context:
        graph = _Graph(context)
        graph.wait_for_node()
        # No /clock: /diagnostics (on steady time, so it comes at all) says so, ERROR.
        assert spin_until(graph.executor, lambda: _status(graph) is not None,
                          EVENT_TIMEOUT_S), \
            log.read_text()
        status = _status(graph)
        assert status.level != b'\x00' and 'no /clock received' in status.message, status
        # use_sim_time is refused at run time, with the reason.
        client = graph.node.create_client(SetParameters, '/motion_predictor/set_parameters')
        off = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=False)
        (result,) = _call(graph, _Streamer(graph), client, SetParameters.Request(
            parameters=[ParameterMsg(name='use_sim_time', value=off)])).results
        assert not result.successful and 'start-up choice' in result.reason, result.reason
        # A /clock with a negative sec (rclpy raised in its callback: exit 1) is refused.
        clock_pub = graph.node.create_publisher(Clock, '/clock', RELIABLE)
        assert spin_until(graph.executor, lambda: clock_pub.get_subscription_count() > 0,
                          EVENT_TIMEOUT_S)
        bad = Clock()
        bad.clock.sec = -5
        for _ in range(3):
            clock_pub.publish(bad)
            spin_until(graph.executor, lambda: False, 0.2)
        assert spin_until(graph.executor, lambda: int(
            {kv.key: kv.value for kv in _status(graph).values}.get(
                'clock_messages_refused', 0)) >= 1, EVENT_TIMEOUT_S), _status(graph)  # 1-3
        assert proc.poll() is None, log.read_text()[-3000:]
        assert 'bad_clock' in log.read_text()
        # A good clock ends the ERROR (a status after the clock came says so).
        deadline = time.monotonic() + EVENT_TIMEOUT_S
        while 'no /clock' in _status(graph).message and time.monotonic() < deadline:
            clock_pub.publish(Clock(clock=conv.ns_to_time(time.time_ns())))
            spin_until(graph.executor, lambda: False, 0.05)
        assert 'no /clock' not in _status(graph).message, _status(graph)
        graph.close()


def test_an_input_topic_that_is_no_topic_name_or_an_output_is_refused_at_configure(
        model_path):
    from motionte_ros.ros.predictor_node import PredictorNode
    from rclpy.parameter import Parameter
    cases = {  # input_topic -> what the configure error says
        'bad topic': "input_topic 'bad topic' is not a valid topic name (Invalid topic name: "
                     'topic name must not contain characters other than alphanumerics',
        'skel\u00e9tons': "input_topic 'skel\u00e9tons' is not a valid topic name",
        'skeletons\0evil': "input_topic 'skeletons\\x00evil' holds a NUL character",
        '~/forecast': "input_topic '~/forecast' is /motion_predictor/forecast, an output of "
                      'this node (~/forecast)',
        '/diagnostics': "input_topic '/diagnostics' is /diagnostics, an output of this node",
    }
    with ros_context() as context:
        for topic, reason in cases.items():
            node = PredictorNode(context=context, parameter_overrides=[
                Parameter('model_path', value=str(model_path)),
                Parameter('input_topic', value=topic)])
            assert node.lifecycle_state() == 'unconfigured', topic
            assert node._error == f'configure failed: {reason}' or \
                node._error.startswith(f'configure failed: {reason}'), node._error
            node.destroy_node()
        # Set while unconfigured: refused at once with the reason; a good name configures.
        node = PredictorNode(context=context, parameter_overrides=[
            Parameter('model_path', value=str(model_path)), Parameter('autostart', value=False)])
        (result,) = node.set_parameters([Parameter('input_topic', value='bad topic')])
        assert not result.successful and 'not a valid topic name' in result.reason
        assert node.set_parameters([Parameter('input_topic', value='/people/skeletons')])[
            0].successful
        node.trigger_configure()
        assert node.lifecycle_state() == 'inactive'
        node.destroy_node()


def test_an_unconfigured_node_is_not_ok_on_diagnostics(tmp_path, model_path):
    logs = [tmp_path / 'waiting.log', tmp_path / 'bad_topic.log']
    args = [_args(model_path, 'autostart:=false'), _args(model_path, 'input_topic:=bad topic')]
    procs = []
    with ros_context() as context:
        try:
            for arg, log in zip(args, logs):
                with log.open('w') as out:
                    procs.append(subprocess.Popen([sys.executable, *arg], stdout=out,
                                                  stderr=subprocess.STDOUT))
            graph = _Graph(context)
            assert spin_until(graph.executor, lambda: sum(
                1 for a in graph.got[DiagnosticArray] if a.status[0].name.endswith(
                    'predictor')) >= 6, 60.0)
            levels = {}
            for array in graph.got[DiagnosticArray]:
                levels[array.status[0].message] = array.status[0].level
            waiting = [m for m in levels if m.startswith('unconfigured: not forecasting')]
            failed = [m for m in levels if "input_topic 'bad topic' is not a valid" in m]
            assert waiting and all(levels[m] == b'\x01' for m in waiting), levels  # WARN
            assert failed and all(levels[m] == b'\x02' for m in failed), levels   # ERROR
            assert b'\x00' not in levels.values(), levels
            for proc in procs:
                assert proc.poll() is None
            graph.close()
        finally:
            for proc in procs:
                proc.send_signal(signal.SIGTERM)
                try:
                    assert proc.wait(timeout=30) == 0
                finally:
                    if proc.poll() is None:
                        proc.kill()


def test_a_second_publisher_reusing_a_bodys_id_is_warned_by_id(tmp_path, model_path):
    log = tmp_path / 'node.log'
    with node_process(_args(model_path, 'input_qos:=reliable'), log) as proc, \
            ros_context() as context:
        graph = _Graph(context)
        graph.wait_for_node()
        streamer = _Streamer(graph)
        streamer.pump(time.monotonic() + 2.5)
        status = _status(graph)
        assert 'reset too often' not in status.message, status
        # The same id in another frame (and an older stamp) at 20 Hz: every frame resets it.
        other = [serialize_message(conv.skeleton_to_msg(
            streamer.stamp_ns(0), 'camera', 'real', NAMES, skeleton.rest_pose_m()))] * 60
        # Attacked until a status says so (a busy host publishes statuses late).
        deadline = time.monotonic() + EVENT_TIMEOUT_S
        streamer.pump(time.monotonic() + 3.0, attack_hz=20.0, attack=other)
        while 'reset too often' not in _status(graph).message and time.monotonic() < deadline:
            streamer.pump(time.monotonic() + 0.5, attack_hz=20.0, attack=other[:10])
        status = _status(graph)
        assert status.level != b'\x00' and "bodies reset too often: body 'real'" in \
            status.message, status
        assert 'another publisher may use its body_id' in status.message
        assert proc.poll() is None
        # Once it stops, the warning clears.
        streamer.pump(time.monotonic() + 3.5)
        deadline = time.monotonic() + EVENT_TIMEOUT_S
        while 'reset too often' in _status(graph).message and time.monotonic() < deadline:
            streamer.pump(time.monotonic() + 0.5)
        assert 'reset too often' not in _status(graph).message, _status(graph)
        graph.close()
