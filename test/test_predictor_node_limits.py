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
Attacks on the predictor node's limits, for real: its own process, DDS, the parameter service.

Each test runs the attack beside a real body streamed at 60 Hz where its
rate is what the attack threatens, and checks the node's answer: refused
parameters, counted drops, /diagnostics and the log.
"""

import math
import signal
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip('rclpy')
from motionte_ros import skeleton  # noqa: E402, I100
from motionte_ros.msg import MotionForecast  # noqa: E402
from motionte_ros.ros import conversions as conv  # noqa: E402
from rcl_interfaces.msg import Parameter as ParameterMsg  # noqa: E402
from rcl_interfaces.msg import ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import DescribeParameters, SetParameters  # noqa: E402
from ros_helpers import node_process, ros_context  # noqa: E402
from test_predictor_node import _args, _Graph, _motion, NODE  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

NAMES = skeleton.JOINT_NAMES
PERIOD_S = 1 / 60


@pytest.fixture(scope='module')
def model_path(tiny_checkpoint):
    return tiny_checkpoint


def _value(value) -> ParameterValue:
    if isinstance(value, list):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=value)
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)


class _Streamer:
    """A real body at 60 Hz, published on schedule while the test does something else."""

    def __init__(self, graph, body_id='real'):
        self.graph, self.body_id = graph, body_id
        self.motion = _motion(60 * 60)
        self.sent = 0
        self.start_s = time.monotonic()

    def pump(self, until_s: float):
        """Publish the frames due until `until_s` (monotonic), spinning in between."""
        while True:
            due_s = self.start_s + self.sent * PERIOD_S
            if due_s > until_s:
                return
            if due_s > time.monotonic():
                self.graph.executor.spin_once(timeout_sec=max(due_s - time.monotonic(), 0))
                continue
            pose = self.motion[self.sent % len(self.motion)]
            self.graph.pub.publish(conv.skeleton_to_msg(
                self.graph.now_ns(), 'world', self.body_id, NAMES, pose))
            self.sent += 1

    def forecasts_since(self, t_ns: int) -> int:
        return sum(1 for m in self.graph.got[MotionForecast] if m.body_id == self.body_id
                   and conv.time_to_ns(m.header.stamp) >= t_ns)


def _call(graph, streamer, client, request, timeout_s=10.0):
    """Call a service while the body keeps streaming; return the response."""
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(request)
    deadline = time.monotonic() + timeout_s
    while not future.done() and time.monotonic() < deadline:
        streamer.pump(time.monotonic() + 0.02)
    assert future.done(), 'no answer from the parameter service'
    return future.result()


def test_hostile_parameters_are_refused_at_run_time_through_the_parameter_service(
        tmp_path, model_path):
    log = tmp_path / 'node.log'
    with node_process(_args(model_path, 'input_qos:=reliable'), log) as proc, \
            ros_context() as context:
        graph = _Graph(context)  # it subscribes to ~/markers, as RViz does
        graph.wait_for_node()
        set_client = graph.node.create_client(SetParameters, '/motion_predictor/set_parameters')
        describe = graph.node.create_client(DescribeParameters,
                                            '/motion_predictor/describe_parameters')
        streamer = _Streamer(graph)
        streamer.pump(time.monotonic() + 1.0)
        hostile = [('marker_horizons_ms', [math.nan]), ('marker_horizons_ms', [200.0, math.nan]),
                   ('marker_horizons_ms', [math.inf]), ('marker_horizons_ms', [1e308]),
                   ('marker_horizons_ms', [100.0] * 10000), ('markers_rate_hz', math.nan),
                   ('markers_rate_hz', math.inf), ('markers_rate_hz', 1e308)]
        for name, value in hostile:
            param = ParameterMsg(name=name, value=_value(value))
            request = SetParameters.Request(parameters=[param])
            (result,) = _call(graph, streamer, set_client, request).results
            shown = repr(value) if not isinstance(value, list) or len(value) < 3 else ''
            assert not result.successful, (name, shown)
            assert name in result.reason and ('range' in result.reason
                                              or 'entries' in result.reason), result.reason
            if shown:
                assert str(value[-1] if isinstance(value, list) else value) in result.reason
        # The node is unaffected: alive, markers still rate-limited (15 Hz), the body at 60 Hz.
        t_ns = graph.now_ns()
        markers_before = len(graph.got[MarkerArray])
        streamer.pump(time.monotonic() + 3.0)
        assert proc.poll() is None, log.read_text()
        marker_rate_hz = (len(graph.got[MarkerArray]) - markers_before) / 3.0
        assert 5 < marker_rate_hz < 20, marker_rate_hz
        assert streamer.forecasts_since(t_ns) >= 0.9 * 60 * 3.0 - 5
        # A valid change still goes through.
        request = SetParameters.Request(parameters=[ParameterMsg(
            name='marker_horizons_ms', value=_value([100.0, 300.0]))])
        assert _call(graph, streamer, set_client, request).results[0].successful
        # The ranges are in the descriptors, as `ros2 param describe` shows them.
        names = ['predict_rate_hz', 'marker_horizons_ms', 'num_threads', 'model_path']
        response = _call(graph, streamer, describe, DescribeParameters.Request(names=names))
        d = dict(zip(names, response.descriptors))
        assert (d['predict_rate_hz'].floating_point_range[0].from_value,
                d['predict_rate_hz'].floating_point_range[0].to_value) == (0.1, 250.0)
        assert d['marker_horizons_ms'].floating_point_range[0].to_value == 10000.0
        assert '1 to 16 entries' in d['marker_horizons_ms'].additional_constraints
        assert (d['num_threads'].integer_range[0].from_value,
                d['num_threads'].integer_range[0].to_value) == (1, 64)
        assert '4096 characters' in d['model_path'].additional_constraints
        assert proc.poll() is None
        graph.close()


def test_hostile_parameters_leave_the_node_unconfigured_with_one_line(tmp_path, model_path):
    cases = {  # params-file line -> what the one-line error says
        'predict_rate_hz: 1.0e-300': 'predict_rate_hz = 1e-300 is outside its range [0.1, 250]',
        'predict_rate_hz: 1.0e9': 'predict_rate_hz = 1000000000.0 is outside its range',
        'num_threads: 100000': 'num_threads = 100000 is outside its range [1, 64]',
        'marker_horizons_ms: [200.0, .nan]': 'marker_horizons_ms[1] = nan is outside its range',
        'markers_rate_hz: .inf': 'markers_rate_hz = inf is outside its range [0, 250]',
        'marker_horizons_ms: [' + ', '.join(['100.0'] * 10000) + ']':
            'marker_horizons_ms has 10000 entries; it takes 1 to 16',
    }
    procs, logs = {}, {}
    for i, (line, expected) in enumerate(cases.items()):  # started together: each imports torch
        params = tmp_path / f'params{i}.yaml'
        params.write_text(f'motion_predictor:\n  ros__parameters:\n'
                          f'    model_path: {model_path}\n    {line}\n')
        logs[expected] = tmp_path / f'node{i}.log'
        with logs[expected].open('w') as log:
            procs[expected] = subprocess.Popen(
                [sys.executable, *NODE, '--ros-args', '--params-file', str(params)],
                stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not all(
                'configure failed' in log.read_text() for log in logs.values()):
            time.sleep(0.5)
        for expected, proc in procs.items():
            # The lifecycle node stays up, unconfigured, with the reason in one log line.
            text = logs[expected].read_text()
            assert proc.poll() is None, text[-2000:]
            failed = [line for line in text.splitlines() if 'configure failed' in line]
            assert len(failed) == 1 and f'configure failed: {expected}' in failed[0], text[-2000:]
            proc.send_signal(signal.SIGTERM)
            assert proc.wait(timeout=30) == 0
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
