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

"""The replay and evaluator nodes as separate processes, over DDS."""

import json
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from motionte_ros.body import skeleton  # noqa: E402, I100
from motionte_ros.data.readers import read_recording  # noqa: E402
from motionte_ros.msg import ForecastError, MotionForecast, Skeleton  # noqa: E402
from motionte_ros.ros import conversions as conv  # noqa: E402
from motionte_ros.tools import bag, demo  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, QoSReliabilityPolicy  # noqa: E402
from ros_helpers import node_process, ros_context, spin_until  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CLIP = REPO / 'recordings' / '07_05.amc'
RELIABLE = QoSProfile(depth=2000, reliability=QoSReliabilityPolicy.RELIABLE)
FRAME_NS = 1_000_000_000 / 120


def _node_args(module, *params):
    args = ['-m', f'motionte_ros.ros.{module}', '--ros-args']
    for name, value in params:
        args += ['-p', f'{name}:={value}']
    return args


class _Probe:
    """A test node collecting Skeleton messages (and other topics) with receive times."""

    def __init__(self, context, topic='skeletons'):
        self.node = rclpy.create_node('replay_probe', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.received = []   # (monotonic s, SkeletonFrame)
        self.node.create_subscription(Skeleton, topic, self._on_skeleton, RELIABLE)

    def _on_skeleton(self, msg):
        self.received.append((time.monotonic(), conv.skeleton_from_msg(msg)))

    def spin_for(self, seconds):
        spin_until(self.executor, lambda: False, seconds)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


def _stop(proc):
    proc.send_signal(signal.SIGTERM)
    return proc.wait(timeout=15)


def test_replay_keeps_the_recording_rate_and_stamps_and_stops_on_sigterm(tmp_path):
    with ros_context() as context, node_process(_node_args(
            'replay_node', ('files', f'[{CLIP}]'), ('wait_for_subscribers', 1),
            ('loop', 'false')), tmp_path / 'replay.log') as proc:
        probe = _Probe(context)
        assert spin_until(probe.executor, lambda: len(probe.received) > 0, 30.0), \
            'no skeletons from the replay node'
        probe.spin_for(3.0)
        assert _stop(proc) == 0, (tmp_path / 'replay.log').read_text()
        probe.close()
    times = np.array([t for t, _ in probe.received])
    stamps = np.array([f.stamp_ns for _, f in probe.received])
    # The first messages may be caught up in a burst; measure the steady part,
    # as the slope of message count against receive time (robust to a late
    # first or last message on a busy machine).  bench/replay_rate.py: 10 s.
    steady = times > times[0] + 0.2
    rate = np.polyfit(times[steady], np.arange(steady.sum()), 1)[0]
    assert rate == pytest.approx(120.0, rel=0.02)
    np.testing.assert_allclose(np.diff(stamps), FRAME_NS, atol=1.0)
    recording = read_recording(CLIP)
    for k, (_, frame) in enumerate(probe.received[:50]):
        np.testing.assert_array_equal(frame.positions_m, recording.positions_m[k])
        assert frame.joint_names == skeleton.JOINT_NAMES and frame.frame_id == 'world'


def test_a_loop_wrap_is_a_jump_in_stamps_back_to_frame_zero(tmp_path):
    with ros_context() as context, node_process(_node_args(
            'replay_node', ('files', f'[{CLIP}]'), ('wait_for_subscribers', 1),
            ('start_offset_s', 4.0), ('loop_gap_s', 0.7), ('body_ids', '[walker]'),
            ('offsets_m', '[1.0, 2.0, 0.0]')), tmp_path / 'replay.log') as proc:
        probe = _Probe(context)
        assert spin_until(probe.executor, lambda: len(probe.received) > 60, 30.0)
        assert _stop(proc) == 0
        probe.close()
    stamps = np.array([f.stamp_ns for _, f in probe.received])
    steps = np.diff(stamps)
    wraps = np.flatnonzero(steps > 0.5e9)        # the predictor's max_gap_s is 0.5 s
    assert len(wraps) == 1, steps
    assert steps[wraps[0]] == pytest.approx(0.7e9 + FRAME_NS, abs=2)
    recording = read_recording(CLIP)
    first_after = probe.received[wraps[0] + 1][1]
    assert first_after.body_id == 'walker'
    np.testing.assert_allclose(first_after.positions_m,
                               recording.positions_m[0] + [1.0, 2.0, 0.0], atol=1e-12)


@pytest.mark.parametrize('fmt', bag.FORMATS)
def test_an_exported_bag_replays_the_same_messages(tmp_path, fmt):
    out = tmp_path / 'bag'
    expected = bag.recording_samples(read_recording(CLIP), body_id='b1', frame_id='map',
                                     start_ns=1_765_000_000_000_000_000)
    bag.write_skeleton_bag(out, expected, fmt)
    with ros_context() as context, node_process(_node_args(
            'replay_node', ('files', f'[{out}]'), ('wait_for_subscribers', 1),
            ('loop', 'false'), ('keep_recorded_stamps', 'true'), ('rate_scale', 2.0),
            ('topic', '/skeletons')), tmp_path / 'replay.log') as proc:
        probe = _Probe(context, '/skeletons')
        assert spin_until(probe.executor, lambda: len(probe.received) >= len(expected), 30.0), \
            f'{len(probe.received)} of {len(expected)} messages'
        probe.spin_for(0.2)
        assert _stop(proc) == 0
        probe.close()
    assert len(probe.received) == len(expected)
    for (_, got), want in zip(probe.received, expected):
        assert (got.stamp_ns, got.frame_id, got.body_id, got.joint_names) == \
            (want.stamp_ns, want.frame_id, want.body_id, want.joint_names)
        np.testing.assert_array_equal(got.positions_m, want.positions_m)
        assert got.confidence is None


def test_bad_parameters_end_the_node_with_an_error(tmp_path):
    with node_process(_node_args('replay_node', ('files', '[missing.bvh]')),
                      tmp_path / 'replay.log') as proc:
        assert proc.wait(timeout=30) == 1
    assert 'not found' in (tmp_path / 'replay.log').read_text()


def _reported_skeletons(report) -> int:
    """Return the skeleton count of the evaluator's latest report (-1 before the first)."""
    try:
        return json.loads(report.read_text())['counts']['skeletons']
    except (FileNotFoundError, ValueError):
        return -1


def test_the_evaluator_publishes_running_errors_of_forecasts(tmp_path):
    report = tmp_path / 'report.json'
    names = skeleton.JOINT_NAMES
    rest = np.asarray(skeleton.rest_pose_m())
    period_ns = 16_666_667
    with ros_context() as context, node_process(_node_args(
            'evaluator_node', ('forecast_topic', 'forecast'), ('horizons_ms', '[80.0, 160.0]'),
            ('publish_period_s', 0.3), ('report_path', str(report))),
            tmp_path / 'evaluator.log') as proc:
        node = rclpy.create_node('evaluator_probe', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        skeletons = node.create_publisher(Skeleton, 'skeletons', RELIABLE)
        forecasts = node.create_publisher(MotionForecast, 'forecast', RELIABLE)
        errors = []
        node.create_subscription(ForecastError, 'motionte_evaluator/error',
                                 lambda m: errors.append(conv.forecast_error_from_msg(m)
                                                         + (m.model_name,)), 10)
        assert spin_until(executor, lambda: skeletons.get_subscription_count() > 0
                          and forecasts.get_subscription_count() > 0, 30.0)
        # Matching is complete on our side; give the evaluator's readers time to
        # match our writers too, or its first samples can be lost (volatile QoS).
        spin_until(executor, lambda: False, 1.0)
        t0 = 1_765_000_000_000_000_000
        # A body standing still; the forecast puts every joint but the root 15 mm off.
        for k in range(40):
            skeletons.publish(conv.skeleton_to_msg(t0 + k * period_ns, 'world', 'p', names,
                                                   rest))
            if k == 5:
                shifted = np.repeat(rest[None], 20, axis=0).astype(np.float32)
                shifted[:, 1:, 1] += 0.015
                forecasts.publish(conv.forecast_to_msg(conv.ForecastData(
                    stamp_ns=t0 + 5 * period_ns, frame_id='world', body_id='p',
                    model_name='h_te', joint_names=names, frame_period_ns=period_ns,
                    positions_m=shifted, uncertainty_m=None)))
            executor.spin_once(timeout_sec=0.005)
        assert spin_until(executor, lambda: {e[4] for e in errors if e[3][1] == 1}
                          == {'h_te', 'zero_velocity'}, 30.0), errors
        # Reliable QoS: every skeleton arrives; the periodic report shows when.
        assert spin_until(executor, lambda: _reported_skeletons(report) == 40, 30.0)
        assert _stop(proc) == 0
        executor.shutdown()
        node.destroy_node()
    body, horizons, model_mm, counts, name = next(e for e in errors if e[4] == 'h_te'
                                                  and e[3][1] == 1)
    assert body == 'p' and horizons.tolist() == [80.0, 160.0] and counts.tolist() == [1, 1]
    np.testing.assert_allclose(model_mm, [15.0, 15.0], atol=1e-3)
    baseline = next(e for e in errors if e[4] == 'zero_velocity' and e[3][1] == 1)
    np.testing.assert_allclose(baseline[2], [0.0, 0.0], atol=1e-6)
    written = json.loads(report.read_text())
    assert written['counts']['forecasts'] == 1 and written['counts']['skeletons'] == 40
    assert written['bodies']['p']['h_te']['completed'] == 1
    # The demo's table and figure come from this report.
    table = demo.summary_table(written)
    assert '15.0' in table and 'zero_velocity' in table
    png = demo.plot_report(written, tmp_path / 'demo.png')
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b'\x89PNG'


def test_the_replay_node_does_not_import_torch():
    # The replay node reads files and publishes skeletons: torch would cost it ~2 s of
    # start-up and ~500 MiB of resident memory for nothing.
    code = ('import sys, motionte_ros.ros.replay_node, motionte_ros.ros.conversions; '
            'print(sorted(m for m in sys.modules if m == "torch" or m.startswith("torch.")))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == '[]', out.stdout[:300]


KINECT_CSV = REPO / 'test' / 'fixtures' / 'kinect_v2' / 'laban' / \
    'Ges06_chickenwing_lines11-70.csv'


def test_a_kinect_csv_replays_into_the_predictor_with_its_gaps_and_confidences(
        tmp_path, tiny_checkpoint):
    # Reliable input: the replay exits once its last frames are acknowledged, so a loaded
    # host loses none of them (best effort may drop the last one, which the test reads).
    with ros_context() as context, node_process(_node_args(
            'predictor_node', ('model_path', tiny_checkpoint), ('input_topic', 'skeletons'),
            ('input_qos', 'reliable')),
            tmp_path / 'predictor.log') as predictor, node_process(_node_args(
            'replay_node', ('files', f'[{KINECT_CSV}]'), ('wait_for_subscribers', 2),
            ('loop', 'false')), tmp_path / 'replay.log') as replay:
        probe = _Probe(context)
        forecasts = []
        probe.node.create_subscription(MotionForecast, 'motion_predictor/forecast',
                                       lambda m: forecasts.append(conv.forecast_from_msg(m)),
                                       RELIABLE)
        # 60 CSV lines at 30 Hz, one of them 66 ms after the one before (a gap frame).
        assert spin_until(probe.executor, lambda: len(probe.received) >= 60, 60.0), \
            (tmp_path / 'replay.log').read_text()[-2000:]
        assert spin_until(probe.executor, lambda: forecasts and forecasts[-1].stamp_ns
                          == probe.received[-1][1].stamp_ns, 30.0), \
            (tmp_path / 'predictor.log').read_text()[-2000:]
        probe.spin_for(0.3)
        assert _stop(replay) == 0 and _stop(predictor) == 0
        probe.close()
    frames = [frame for _, frame in probe.received]
    assert len(frames) == 60
    steps_ms = np.diff([f.stamp_ns for f in frames]) / 1e6
    assert np.sum(steps_ms > 50) == 1 and np.median(steps_ms) == pytest.approx(33.3, abs=0.2)
    confidence = np.stack([f.confidence for f in frames])
    assert (confidence == 0.5).any() and (confidence.max(axis=1) > 0).all()
    assert 'RelativeTime' in (tmp_path / 'replay.log').read_text()
    # Forecasts on the standard body within the played stamps, the last from the last frame
    # (a loaded host's predictor may batch frames that queued up).
    stamps = [f.stamp_ns for f in frames]
    assert all(stamps[0] <= f.stamp_ns <= stamps[-1] for f in forecasts)
    assert forecasts[-1].stamp_ns == stamps[-1] and len(forecasts) >= 10
    assert forecasts[-1].joint_names == skeleton.JOINT_NAMES
    assert np.isfinite(forecasts[-1].positions_m).all()


def test_a_one_pass_replay_exits_0_when_done_unless_told_to_stay(tmp_path):
    """loop:=false: exit_when_done (default) ends the process with 0 after the last frame."""
    duration_s = len(read_recording(CLIP).positions_m) / 120.0
    tail = ('start_offset_s', round(duration_s - 0.5, 3))  # the last 0.5 s: 60 frames
    with ros_context() as context, \
            node_process(_node_args('replay_node', ('files', f'[{CLIP}]'), tail,
                                    ('wait_for_subscribers', 1), ('loop', 'false')),
                         tmp_path / 'done.log') as done, \
            node_process(_node_args('replay_node', ('files', f'[{CLIP}]'), tail,
                                    ('wait_for_subscribers', 1), ('loop', 'false'),
                                    ('exit_when_done', 'false')),
                         tmp_path / 'stays.log') as stays:
        probe = _Probe(context)
        assert spin_until(probe.executor, lambda: done.poll() is not None, 60.0), \
            (tmp_path / 'done.log').read_text()
        assert done.returncode == 0, (tmp_path / 'done.log').read_text()
        assert 'exiting (exit_when_done)' in (tmp_path / 'done.log').read_text()
        probe.spin_for(2.0)  # the other has finished too (same clip part), and stays up
        assert 'finished' in (tmp_path / 'stays.log').read_text()
        assert stays.poll() is None
        assert _stop(stays) == 0
        probe.close()
    assert len(probe.received) >= 2 * 59  # both published their part before ending
