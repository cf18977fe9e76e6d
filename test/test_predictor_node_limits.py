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
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from motionte_ros.body import skeleton  # noqa: E402
from motionte_ros.msg import MotionForecast, Skeleton  # noqa: E402
from motionte_ros.ros import conversions as conv  # noqa: E402
from rcl_interfaces.msg import Parameter as ParameterMsg  # noqa: E402
from rcl_interfaces.msg import ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import DescribeParameters, SetParameters  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from ros_helpers import node_process, ros_context, spin_until  # noqa: E402
from test_predictor_node import _args, _Graph, _motion, NODE, RELIABLE  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

NAMES = skeleton.JOINT_NAMES
PERIOD_S = 1 / 60
# The real body's forecast rate under an attack, against its rate without one in the same
# run (the mean of the seconds before and after the attack, so a host whose load drifts
# meanwhile moves both).  The 90 % target is checked exactly in test_predictor_limits.py
# (the core, simulated time) and measured by bench/bench_flood.py; here, over DDS, the
# attack's own messages cost CPU that a loaded host does not have (one run at load 9 gave
# 0.53, idle runs 0.80-1.0), so the floor only tells a body that is served from one that
# is starved (before the limits: 0.0 under the flood).  What does not depend on the load
# is checked exactly: every frame of the real body is accepted.
MIN_RATE_VS_BASELINE = 0.3
# Waits for an event that must come: generous, since they end as soon as it does.
EVENT_TIMEOUT_S = 60.0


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
        self.start_s, self.start_ns = time.monotonic(), graph.now_ns()

    def pump(self, until_s: float, attack_hz: float = 0.0, attack=()) -> int:
        """
        Publish the frames due until `until_s` (monotonic), spinning in between.

        Beside them, publish the messages of `attack` at `attack_hz`; return how many.
        """
        attack, attacked, attack_start_s = iter(attack), 0, time.monotonic()
        while True:
            due_s = self.start_s + self.sent * PERIOD_S
            attack_due_s = attack_start_s + attacked / attack_hz if attack_hz else math.inf
            if min(due_s, attack_due_s) > until_s:
                return attacked
            wait_s = min(due_s, attack_due_s) - time.monotonic()
            if wait_s > 0:
                self.graph.executor.spin_once(timeout_sec=wait_s)
            elif attack_due_s < due_s:
                msg = next(attack, None)
                if msg is None:
                    attack_hz = 0.0
                    continue
                self.graph.pub.publish(msg)
                attacked += 1
            else:
                # Stamped when due (the capture time): a late publish keeps its spacing.
                pose = self.motion[self.sent % len(self.motion)]
                self.graph.pub.publish(conv.skeleton_to_msg(
                    self.stamp_ns(self.sent), 'world', self.body_id, NAMES, pose))
                self.sent += 1

    def stamp_ns(self, frame: int) -> int:
        """Return the stamp of the body's frame number `frame`."""
        return self.start_ns + round(frame * PERIOD_S * 1e9)

    def forecasts_of(self, first: int, end: int) -> int:
        """Return how many forecasts came from the body's frames first .. end - 1."""
        low, high = self.stamp_ns(first), self.stamp_ns(end - 1)
        return sum(1 for m in self.graph.got[MotionForecast] if m.body_id == self.body_id
                   and low <= conv.time_to_ns(m.header.stamp) <= high)

    def longest_gap_s(self, first: int, end: int) -> float:
        """Return the longest time between the stamps of two successive forecasts, seconds."""
        low, high = self.stamp_ns(first), self.stamp_ns(end - 1)
        stamps = sorted(conv.time_to_ns(m.header.stamp) for m in self.graph.got[MotionForecast]
                        if m.body_id == self.body_id
                        and low <= conv.time_to_ns(m.header.stamp) <= high)
        return float(np.diff([low] + stamps + [high]).max()) / 1e9

    def rate(self, first: int, end: int) -> float:
        """Return the forecasts per frame of the body's frames first .. end - 1."""
        return self.forecasts_of(first, end) / (end - first)


def _assert_served(streamer, attacked, before, after):
    """Assert the (first, end) frames under attack got forecasts like those around them."""
    baseline = (streamer.rate(*before) + streamer.rate(*after)) / 2
    rate = streamer.rate(*attacked)
    assert rate >= MIN_RATE_VS_BASELINE * baseline, (rate, streamer.rate(*before),
                                                     streamer.rate(*after))


def _assert_every_frame_accepted(graph, streamer, extra=0):
    """Assert the node accepted every frame the body sent (and at most `extra` others)."""
    assert spin_until(graph.executor, lambda: streamer.sent <= int(_diagnostics(graph).get(
        'frames_accepted', -1)) <= streamer.sent + extra, EVENT_TIMEOUT_S), \
        (streamer.sent, _diagnostics(graph).get('frames_accepted'))


def _call(graph, streamer, client, request, timeout_s=EVENT_TIMEOUT_S):
    """Call a service while the body keeps streaming; return the response."""
    assert client.wait_for_service(timeout_sec=EVENT_TIMEOUT_S)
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
        baseline = streamer.sent  # 3 s before the attack, 3 s after it
        streamer.pump(time.monotonic() + 3.0)
        before = (baseline, streamer.sent)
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
        # The node is unaffected: alive, markers still drawn and rate-limited (at most
        # markers_rate_hz, 15, a second: a limit a loaded host cannot make it exceed),
        # the body served and every one of its frames accepted.
        attacked = (before[1], streamer.sent)
        sent = streamer.sent
        markers_before = len(graph.got[MarkerArray])
        streamer.pump(time.monotonic() + 3.0)
        assert proc.poll() is None, log.read_text()
        markers = len(graph.got[MarkerArray]) - markers_before
        assert 0 < markers <= 15 * 3 + 3, markers
        streamer.pump(time.monotonic() + 0.5)
        _assert_served(streamer, attacked, before, (sent, sent + 180))
        _assert_every_frame_accepted(graph, streamer)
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
        # rcl reads an empty list as no value (a TypeError traceback before).
        'predict_rate_hz: []': 'predict_rate_hz has no value (an empty list [] in a params',
        'marker_horizons_ms: []': 'marker_horizons_ms has no value (an empty list []',
        'input_topic: []': 'input_topic has no value (an empty list [] in a params file?); '
                           'it takes a string',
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
        deadline = time.monotonic() + 300  # six torch imports at once on a loaded host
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


def _diagnostics(graph) -> dict:
    """Return the latest /diagnostics values of the predictor, with its level and message."""
    arrays = graph.got[DiagnosticArray]
    if not arrays:
        return {}
    status = arrays[-1].status[0]
    return {'level': status.level[0], 'message': status.message,
            **{kv.key: kv.value for kv in status.values}}


def test_a_body_id_flood_does_not_starve_a_real_body(tmp_path, model_path):
    # The flood was 1 kHz of new ids against max_bodies 10 (1.7 new ids per slot and
    # real frame); here 500 Hz against 4 slots (2.1), for 3 s instead of 20.
    # A deep input queue: on a loaded host the node may stall for longer than the default
    # 100 messages last at 500 Hz; what is measured is what the node does with them.
    log = tmp_path / 'node.log'
    params = ('input_qos:=reliable', 'max_bodies:=4', 'qos_depth:=2000')
    with node_process(_args(model_path, *params), log) as proc, ros_context() as context:
        graph = _Graph(context)
        graph.wait_for_node()
        stamp_ns = graph.now_ns()
        pose = skeleton.rest_pose_m()
        flood = [serialize_message(conv.skeleton_to_msg(stamp_ns, 'world', f'flood{i}', NAMES,
                                                        pose)) for i in range(1500)]
        streamer = _Streamer(graph)
        streamer.pump(time.monotonic() + 1.0)  # the real body, established
        baseline = streamer.sent  # then 3 s without and 3 s with the flood
        streamer.pump(time.monotonic() + 3.0)
        sent = streamer.sent
        flooded = streamer.pump(time.monotonic() + 3.0, attack_hz=500.0, attack=flood)
        attacked = (sent, streamer.sent)
        streamer.pump(time.monotonic() + 3.0)  # 3 s after it, then the last forecasts arrive
        after = (attacked[1], streamer.sent)
        streamer.pump(time.monotonic() + 1.5)
        assert proc.poll() is None, log.read_text()
        assert flooded >= 1400, flooded
        _assert_served(streamer, attacked, (baseline, sent), after)
        assert spin_until(graph.executor, lambda: int(_diagnostics(graph).get(
            'drop/too_many_bodies', 0)) >= 0.95 * flooded, EVENT_TIMEOUT_S), _diagnostics(graph)
        values = _diagnostics(graph)
        assert int(values['bodies_evicted']) <= 4 + 10 * 4, values
        # Every real frame is accepted.  Each flood id is sent once, so flood frames take only
        # the 3 free slots and those freed again when a flood body is evicted or forgotten
        # after stale_timeout_s (1 s: about 3 slots a second over the 3 s of flood).
        freed = int(values['bodies_evicted']) + int(values['bodies_stale'])
        _assert_every_frame_accepted(graph, streamer, extra=3 + freed)
        warned = [a.status[0] for a in graph.got[DiagnosticArray]
                  if 'max_bodies reached' in a.status[0].message]
        assert warned and all(s.level[0] == 1 for s in warned)  # WARN while flooded
        assert 'too_many_bodies (max_bodies (4) reached' in log.read_text()
        graph.close()


def test_joint_name_churn_and_long_strings_are_dropped_and_memory_stays_bounded(
        tmp_path, model_path):
    log = tmp_path / 'node.log'
    params = ('input_qos:=reliable', 'qos_depth:=2000')  # as above
    with node_process(_args(model_path, *params), log) as proc, ros_context() as context:
        graph = _Graph(context)
        graph.wait_for_node()
        stamp_ns = graph.now_ns()
        pose = skeleton.rest_pose_m()
        many = np.vstack([pose, np.zeros((10_000 - 24, 3))])
        churn = [serialize_message(conv.skeleton_to_msg(  # 10,000 new joint names each
            stamp_ns, 'world', 'churn', NAMES + tuple(f'j{i}_{k}' for k in range(9976)), many))
            for i in range(40)]
        attack = []
        for i in range(30):  # bodies that would be forecast, but for one 1 MB string
            t_ns = stamp_ns + i * 16_666_667
            attack.append(serialize_message(conv.skeleton_to_msg(
                t_ns, 'f' * 1_000_000, 'long_frame', NAMES, pose)))
            attack.append(serialize_message(conv.skeleton_to_msg(
                t_ns, 'world', 'long_name', NAMES + ('n' * 1_000_000,),
                np.vstack([pose, [[0.0, 0.0, 0.0]]]))))
        streamer = _Streamer(graph)
        streamer.pump(time.monotonic() + 1.0)
        baseline = streamer.sent  # then 3 s without and 3 s with the attack
        streamer.pump(time.monotonic() + 3.0)
        rss_before_mb = float(_diagnostics(graph)['rss_mb'])
        sent = streamer.sent
        attacked = streamer.pump(time.monotonic() + 1.0, attack_hz=40.0, attack=churn)
        deadline = time.monotonic() + EVENT_TIMEOUT_S
        while time.monotonic() < deadline and int(_diagnostics(graph).get(
                'drop/too_many_joints', 0)) < 40:
            streamer.pump(time.monotonic() + 0.2)
        streamer.pump(time.monotonic() + 1.1)  # /diagnostics after the churn
        # 40 cached 10,000-name maps held about 120 MB before the limits.
        rss_churn_mb = float(_diagnostics(graph)['rss_mb'])
        assert rss_churn_mb - rss_before_mb < 30, (rss_before_mb, rss_churn_mb)
        attacked += streamer.pump(time.monotonic() + 1.6, attack_hz=40.0, attack=attack)
        during = (sent, streamer.sent)
        streamer.pump(time.monotonic() + 3.0)  # 3 s after it, then the last forecasts arrive
        after = (during[1], streamer.sent)
        streamer.pump(time.monotonic() + 1.5)
        assert proc.poll() is None, log.read_text()
        assert attacked == 100
        expected = {'drop/too_many_joints': 40, 'drop/bad_frame_id': 30,
                    'drop/joint_name_too_long': 30}
        assert spin_until(graph.executor, lambda: all(
            int(_diagnostics(graph).get(k, 0)) == v for k, v in expected.items()),
            EVENT_TIMEOUT_S), _diagnostics(graph)
        _assert_every_frame_accepted(graph, streamer)  # none of the attack's, all real ones
        values = _diagnostics(graph)
        assert not graph.forecasts('long_frame') and not graph.forecasts('long_name')
        assert int(values['name_cache_kb']) <= 1024
        _assert_served(streamer, during, (baseline, sent), after)
        text = log.read_text()
        for reason in ('too_many_joints (more than 256 joints)', 'bad_frame_id (frame_id longer',
                       'joint_name_too_long (a joint name longer'):
            assert reason in text, text[-3000:]
        graph.close()


def test_a_publisher_that_disappears_is_logged_once_per_body_and_counted(tmp_path, model_path):
    log = tmp_path / 'node.log'
    # 2 s: a loaded host may hold a frame back for longer than 0.5 s, and the body must
    # go stale only when its publisher is gone.
    params = ('input_qos:=reliable', 'stale_timeout_s:=2.0')
    with node_process(_args(model_path, *params), log) as proc, ros_context() as context:
        graph = _Graph(context)
        graph.wait_for_node()
        tracker = rclpy.create_node('vanishing_tracker', context=context)
        graph.executor.add_node(tracker)
        graph.pub, own_pub = tracker.create_publisher(Skeleton, '/test/skeletons', RELIABLE), \
            graph.pub
        streamer = _Streamer(graph, 'gone')
        streamer.pump(time.monotonic() + 1.0)
        assert spin_until(graph.executor, lambda: graph.forecasts('gone'), EVENT_TIMEOUT_S)
        assert spin_until(graph.executor, lambda: _diagnostics(graph).get(
            'input_publishers') == '2', EVENT_TIMEOUT_S)
        graph.executor.remove_node(tracker)
        tracker.destroy_node()  # the tracker goes away without a word
        graph.pub = own_pub
        assert spin_until(graph.executor, lambda: _diagnostics(graph).get(
            'input_publishers') == '1' and _diagnostics(graph).get('bodies_stale') == '1',
            EVENT_TIMEOUT_S)
        spin_until(graph.executor, lambda: False, 3.0)  # no second line for it later
        assert proc.poll() is None
        text = log.read_text()
        assert text.count("body 'gone': no frame for 2 s (stale_timeout_s), forgotten") == 1, \
            text[-3000:]
        assert '/test/skeletons: 1 publishers (was 2)' in text
        graph.close()


def test_the_skeleton_reader_stops_at_max_joints_and_keeps_no_long_names():
    pose = skeleton.rest_pose_m()
    many = conv.skeleton_to_msg(5, 'w', 'b', [f'j{k}' for k in range(10_000)],
                                np.zeros((10_000, 3)))
    frame = conv.skeleton_from_serialized(serialize_message(many), max_joints=256)
    assert len(frame.joint_names) == 10_000 and frame.positions_m.shape == (0, 3)
    assert frame.body_id == 'b' and frame.stamp_ns == 5
    assert len(conv.skeleton_from_serialized(serialize_message(many)).joint_names) == 10_000
    for i in range(3):  # 1 MB names are read, not remembered
        names = NAMES[:-1] + (f'{i}' * 1_000_000,)
        frame = conv.skeleton_from_serialized(serialize_message(
            conv.skeleton_to_msg(5, 'w', 'b', names, pose)), max_joints=256)
        assert frame.joint_names == names
    assert sum(map(len, conv._JOINT_NAMES_SEEN)) <= \
        conv._MAX_JOINT_NAMES_SEEN * conv._MAX_JOINT_NAMES_SEEN_BYTES


def test_a_huge_parameter_request_does_not_stop_the_forecasts(tmp_path, model_path):
    # 10^5 entries: rclpy alone takes seconds to read them, and on the node's executor it
    # blocked forecasting (the issue: the body at 3.7 Hz for 9.5 s); the parameter services
    # now run on a thread of their own and refuse a request of more than 1000 entries.  The
    # body's forecast rate and its longest pause from the request's sending to its answer,
    # against its rate before the attack in the same run.
    log = tmp_path / 'node.log'
    flood = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name('parameter_flood_process.py')),
         '/motion_predictor/set_parameters', '100000'],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    lines = []
    try:
        with node_process(_args(model_path, 'input_qos:=reliable'), log) as proc, \
                ros_context() as context:
            graph = _Graph(context)
            graph.wait_for_node()
            streamer = _Streamer(graph)
            assert flood.stdout.readline().strip() == 'ready'
            reader = threading.Thread(target=lambda: lines.extend(flood.stdout), daemon=True)
            reader.start()
            streamer.pump(time.monotonic() + 1.0)
            baseline = streamer.sent  # 3 s before the attack
            streamer.pump(time.monotonic() + 3.0)
            sent = streamer.sent
            flood.stdin.write('go\n')
            flood.stdin.flush()
            deadline = time.monotonic() + 90.0
            while not lines and time.monotonic() < deadline:
                streamer.pump(time.monotonic() + 0.05)
            answered = streamer.sent
            streamer.pump(time.monotonic() + 1.0)  # the last forecasts arrive
            assert proc.poll() is None, log.read_text()
            assert lines, 'no answer in 90 s'
            rate = streamer.forecasts_of(sent, answered) / (answered - sent)
            baseline_rate = streamer.forecasts_of(baseline, sent) / (sent - baseline)
            gap_s, baseline_gap_s = streamer.longest_gap_s(sent, answered), \
                streamer.longest_gap_s(baseline, sent)
            # Measured here: before, no forecast for 57 s (0.07 of the baseline rate); after, at
            # most 1.1 s without one.  The rate while the 7 MB request is sent and read depends
            # on how busy the 2-core host is (0.36 of the baseline idle, 0.17 in a loaded CI
            # run), so only the pause, which a blocked executor makes, is asserted.
            assert gap_s < 5.0, (gap_s, baseline_gap_s, rate, baseline_rate, lines)
            assert 'answered 1 ' in lines[0] and 'at most 1000 entries' in lines[0], lines
            # The services still answer a normal request.
            client = graph.node.create_client(SetParameters, '/motion_predictor/set_parameters')
            request = SetParameters.Request(parameters=[ParameterMsg(
                name='markers_rate_hz', value=_value(5.0))])
            assert _call(graph, streamer, client, request).results[0].successful
            graph.close()
    finally:
        if flood.poll() is None:
            flood.kill()
            flood.wait()
