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

"""Frames and diagnostics of the predictor node in its own process, over real DDS."""

import contextlib
import importlib.util
from pathlib import Path
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from geometry_msgs.msg import PoseArray, TransformStamped  # noqa: E402
from motionte_ros.body import skeleton  # noqa: E402
from motionte_ros.data.readers import read_recording  # noqa: E402
from motionte_ros.msg import MotionForecast, Skeleton  # noqa: E402
from motionte_ros.ros import conversions as conv  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, QoSReliabilityPolicy  # noqa: E402
from ros_helpers import node_process, ros_context, spin_until  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

NODE = ['-m', 'motionte_ros.ros.predictor_node']
RELIABLE = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
NAMES = skeleton.JOINT_NAMES
PERIOD_NS = 16_666_667
TOPIC = '/test/frames/skeletons'
FIXTURE = Path(__file__).parent / 'fixtures' / 'cmu' / 'asfamc' / '07' / '07_03.amc'
TF2_REASON = ('tf2_ros is not installable here (on no Python registry; it ships with a '
              'ROS 2 distro)')
# The Azure-Kinect-style camera: optical axes (x right, y down, z forward), looking along
# +Y of the Z-up world, pitched 15 deg down, 1.1 m up and 2.5 m back.
CAMERA = 'depth_camera_link'
CAMERA_ROTATION = (Rotation.from_euler('z', 90, degrees=True)       # look along +Y
                   * Rotation.from_euler('y', 15, degrees=True)     # pitch down
                   * Rotation.from_matrix([[0, 0, 1], [-1, 0, 0], [0, -1, 0]]))  # optical
CAMERA_TRANSLATION_M = np.array([0.3, -2.5, 1.1])


@pytest.fixture(scope='module')
def model_path(tiny_checkpoint):
    return tiny_checkpoint


def _cmu_motion(num_frames):
    """CMU 07_03 (walk) at 60 Hz, played forwards and backwards to last num_frames."""
    positions = read_recording(FIXTURE).positions_m[::2]  # 120 -> 60 Hz
    cycle = np.concatenate([positions, positions[::-1]])
    return cycle[np.arange(num_frames) % len(cycle)]


def _in_camera(world_m):
    """World points (..., 3) in the camera frame: R^T (p - t)."""
    return (world_m - CAMERA_TRANSLATION_M) @ CAMERA_ROTATION.as_matrix()


def _static_params(fixed_frame='world'):
    x, y, z, w = CAMERA_ROTATION.as_quat()
    t = CAMERA_TRANSLATION_M
    return (f'fixed_frame:={fixed_frame}', f'static_transform_child:={CAMERA}',
            f'static_transform_translation_m:=[{t[0]}, {t[1]}, {t[2]}]',
            f'static_transform_rotation_xyzw:=[{x}, {y}, {z}, {w}]')


def _args(model_path, *params, name=None):
    args = [*NODE, '--ros-args', '-p', f'model_path:={model_path}', '-p',
            f'input_topic:={TOPIC}', '-p', 'input_qos:=reliable']
    for p in params:
        args += ['-p', p]
    if name:
        args += ['-r', f'__node:={name}']
    return args


class _Graph:
    """Publishes Skeleton input; records forecasts of the named nodes and /diagnostics."""

    def __init__(self, context, nodes=('motion_predictor',)):
        self.node = rclpy.create_node('frames_test', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.pub = self.node.create_publisher(Skeleton, TOPIC, RELIABLE)
        self.forecasts = {n: [] for n in nodes}
        for n in nodes:
            self.node.create_subscription(MotionForecast, f'/{n}/forecast',
                                          self.forecasts[n].append, RELIABLE)
        self.diagnostics, self.diagnostics_received_s = [], []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._diagnostics,
                                      RELIABLE)

    def _diagnostics(self, msg):
        self.diagnostics.append(msg)
        self.diagnostics_received_s.append(time.monotonic())

    def wait_for_nodes(self, count):
        assert spin_until(self.executor, lambda: self.pub.get_subscription_count() >= count,
                          180.0), 'the predictor nodes never subscribed'  # a loaded host: minutes
        time.sleep(0.3)

    def now_ns(self):
        return self.node.get_clock().now().nanoseconds

    def spin(self, seconds):
        """Handle callbacks for `seconds`, in slices short enough to pace a 60 Hz stream."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            self.executor.spin_once(timeout_sec=min(left, 0.002))

    def statuses(self, node, name):
        """Return every status `node: name` received, oldest first."""
        return [s for a in self.diagnostics for s in a.status if s.name == f'{node}: {name}']

    def received(self, node, name):
        """Return (monotonic receipt time, status) of every `node: name` status, oldest first."""
        return [(t, s) for t, a in zip(self.diagnostics_received_s, self.diagnostics)
                for s in a.status if s.name == f'{node}: {name}']

    def wait_status(self, node, name, condition, timeout_s):
        """Spin until the newest `node: name` status satisfies `condition`; return it."""
        def newest_ok():
            got = self.statuses(node, name)
            return bool(got) and condition(got[-1])
        assert spin_until(self.executor, newest_ok, timeout_s), \
            [(s.level, s.message) for s in self.statuses(node, name)[-3:]]
        return self.statuses(node, name)[-1]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


def _values(status):
    return {kv.key: kv.value for kv in status.values}


def _level(status):
    return status.level[0] if isinstance(status.level, bytes) else status.level


def test_camera_frame_input_with_its_static_transform_forecasts_as_upright_input(
        tmp_path, model_path):
    """
    The same CMU walk, published upright in `world` and in a camera frame.

    The node with fixed_frame and the static transform gives the same forecasts
    for both bodies, in `world`; a node without them warns that the camera
    body is not upright (log and /diagnostics), and not for the upright body.
    """
    motion = _cmu_motion(300)  # 5 s
    framed_log, plain_log = tmp_path / 'framed.log', tmp_path / 'plain.log'
    # blend off: each body's blend follows the forecasts the node made of it, which a
    # loaded host batches differently for the two bodies (a backlog skips frames).
    with node_process(_args(model_path, *_static_params(), 'blend:=false', name='framed'),
                      framed_log), \
            node_process(_args(model_path, name='plain'), plain_log), \
            ros_context() as context:
        graph = _Graph(context, ('framed', 'plain'))
        graph.wait_for_nodes(2)
        start = graph.now_ns() - 2 * 10 ** 8
        stamps = start + np.arange(len(motion)) * PERIOD_NS
        for i, (stamp, pose) in enumerate(zip(stamps, motion)):
            stamp = int(stamp)
            graph.pub.publish(conv.skeleton_to_msg(stamp, 'world', 'upright', NAMES, pose))
            graph.pub.publish(conv.skeleton_to_msg(stamp, CAMERA, 'kinect', NAMES,
                                                   _in_camera(pose)))
            if i % 50 == 0:  # a frame in a camera the static transform does not know
                graph.pub.publish(conv.skeleton_to_msg(stamp, 'other_camera', 'lost', NAMES,
                                                       pose))
            graph.spin(1 / 60)
        last = int(stamps[-1])
        assert spin_until(graph.executor, lambda: {
            (m.body_id, conv.time_to_ns(m.header.stamp)) for m in graph.forecasts['framed']
        } >= {('upright', last), ('kinect', last)}, 60.0), framed_log.read_text()

        by_body = {}
        for m in graph.forecasts['framed']:
            by_body.setdefault(m.body_id, {})[conv.time_to_ns(m.header.stamp)] = m
        # Stamps forecast for both bodies.  A loaded node forecasts a body once for the
        # frames queued behind each other (192 of 300 at load 15, about 290 idle), so the
        # count is not the check: the forecasts compared are.
        common = sorted(set(by_body['upright']) & set(by_body['kinect']))
        assert len(common) >= 20 and common[-1] == last, len(common)
        worst_m = 0.0
        for stamp in common:
            a = conv.forecast_from_msg(by_body['upright'][stamp])
            b = conv.forecast_from_msg(by_body['kinect'][stamp])
            assert a.frame_id == b.frame_id == 'world'
            worst_m = max(worst_m, float(np.abs(a.positions_m - b.positions_m).max()))
        assert worst_m < 1e-4, worst_m
        assert 'lost' not in by_body
        # The 6 frames in the unknown camera (i = 0, 50, ..., 250) were dropped and counted.
        # /diagnostics is periodic, so the newest status may predate the last drop: wait for
        # 6, then one status more, which still says 6.
        graph.wait_status('framed', 'predictor',
                          lambda s: _values(s).get('drop/no_transform') == '6', 60.0)
        seen = len(graph.statuses('framed', 'predictor'))
        assert spin_until(graph.executor,
                          lambda: len(graph.statuses('framed', 'predictor')) > seen, 60.0)
        assert _values(graph.statuses('framed', 'predictor')[-1])['drop/no_transform'] == '6'
        assert 'no_transform' in framed_log.read_text()

        # Without the transform the camera body is 90 deg off and reported.
        diag = graph.wait_status('plain', 'predictor',
                                 lambda s: 'not upright' in s.message, 60.0)
        assert _level(diag) == 1 and "'kinect'" in diag.message and 'fixed_frame' in diag.message
        assert _values(diag)['bodies_not_upright'] == '1'
        assert 'up_axis' in plain_log.read_text() and 'fixed_frame' in plain_log.read_text()
        assert 'not upright' not in ' '.join(s.message for s in graph.statuses(
            'framed', 'predictor'))
        kinect = [m for m in graph.forecasts['plain'] if m.body_id == 'kinect']
        assert kinect and kinect[-1].header.frame_id == CAMERA
        graph.close()


def test_diagnostics_levels_follow_the_recent_window_staleness_and_the_graph(
        tmp_path, model_path):
    """
    WARN for recent drops, OK once the window has passed, STALE, ERROR for another type.

    Nothing here depends on how busy the host is: every status is waited for
    with a generous timeout (the wait ends when it comes); the frames are
    stamped at least one period apart, however late the publisher runs (a
    burst of late frames is not `too_frequent`); staleness and the forecast
    delay have bounds a loaded host stays inside; and the input rate is
    compared with the rate this test really published over the same seconds.
    """
    log = tmp_path / 'node.log'
    params = ('diagnostics_window_s:=2.0', 'stale_timeout_s:=3.0', 'input_rate_min_hz:=20.0',
              'input_rate_max_hz:=120.0', 'max_forecast_delay_s:=5.0')
    motion = _cmu_motion(900)
    published_s = []  # monotonic time of every frame published
    stamps = [0]
    with node_process(_args(model_path, *params), log), ros_context() as context:
        graph = _Graph(context)
        graph.wait_for_nodes(1)

        def stream(first, count):
            """Publish frames first.. of the walk at 60 Hz, stamped about 50 ms before now."""
            t0 = time.monotonic()
            for i in range(first, first + count):
                pose = motion[i].copy()
                if 60 <= i < 64:  # the pelvis occluded for four frames
                    pose[skeleton.JOINT_INDEX['pelvis']] = np.nan
                stamps.append(max(stamps[-1] + PERIOD_NS, graph.now_ns() - 5 * 10 ** 7))
                graph.pub.publish(conv.skeleton_to_msg(stamps[-1], 'world', 'walker', NAMES,
                                                       pose))
                published_s.append(time.monotonic())
                graph.spin(t0 + (i - first + 1) / 60 - time.monotonic())

        stream(0, 120)
        warn = graph.wait_status('motion_predictor', 'predictor',
                                 lambda s: 'root_missing' in s.message, 60.0)
        assert _level(warn) == 1 and 'frames dropped in the last 2 s' in warn.message
        # Streaming on cleanly for 7 s: the level is OK again once the window has passed.
        second_s = time.monotonic()
        stream(120, 420)
        end_s = time.monotonic()
        # None lost: the count reaches every frame published less the 4 occluded ones (the
        # newest status may be STALE by then: the stream has ended).
        last = graph.wait_status('motion_predictor', 'predictor', lambda s: int(
            _values(s)['frames_accepted']) == len(published_s) - 4, 60.0)
        assert int(_values(last)['drop/root_missing']) == 4  # the total is still reported
        # OK while the walk streamed on, once the 2 s window had passed the drops (statuses
        # are periodic: which ones fall in the stream depends on the host, not their level).
        ok = [s for t, s in graph.received('motion_predictor', 'predictor')
              if second_s + 2.5 < t <= end_s + 0.5]
        assert ok and any(_level(s) == 0 for s in ok), [(s.level, s.message) for s in ok]
        assert all(_values(s)['frames_dropped_recent'] == '0' for s in ok if _level(s) == 0)
        # The input rate of a status whose 5 s window lies in the second stream, against
        # what this test published in the 5 s before that status arrived.
        rates = [(t, s) for t, s in graph.received('motion_predictor', 'input rate')
                 if second_s + 5.5 < t <= end_s]
        assert rates, 'no input rate status during the second stream'
        received_s, rate = rates[-1]
        published_hz = sum(received_s - 5.0 < t <= received_s for t in published_s) / 5.0
        measured_hz = float(_values(rate)['walker (Hz)'])
        assert abs(measured_hz - published_hz) < 0.3 * published_hz, (measured_hz, published_hz)
        assert (_level(rate) == 0) == (20 * 0.9 <= measured_hz <= 120 * 1.1), rate.message
        stamp_statuses = [s for t, s in graph.received('motion_predictor', 'forecast stamps')
                          if second_s + 1.5 < t <= end_s]
        assert stamp_statuses and all(_level(s) == 0 for s in stamp_statuses), \
            [s.message for s in stamp_statuses]
        # No input for stale_timeout_s: STALE.
        stale = graph.wait_status('motion_predictor', 'predictor', lambda s: _level(s) == 3,
                                  60.0)
        assert 'no input for' in stale.message
        # Another node's type on the input topic, and no Skeleton publisher left: ERROR.
        graph.node.destroy_publisher(graph.pub)
        wrong = graph.node.create_publisher(PoseArray, TOPIC, RELIABLE)
        error = graph.wait_status('motion_predictor', 'predictor', lambda s: _level(s) == 2,
                                  60.0)
        assert 'another type' in error.message and 'no input for' in error.message
        assert 'frames_test (geometry_msgs/msg/PoseArray)' in error.message
        assert 'wrong_input_type' in log.read_text()
        assert 'geometry_msgs/msg/PoseArray' in log.read_text()
        graph.node.destroy_publisher(wrong)
        graph.close()


def test_transform_message_reads_as_the_static_transform():
    from motionte_ros.online.frames import RigidTransform
    msg = TransformStamped()
    msg.header.frame_id, msg.child_frame_id = 'world', CAMERA
    x, y, z, w = CAMERA_ROTATION.as_quat()
    msg.transform.rotation.x, msg.transform.rotation.y = x, y
    msg.transform.rotation.z, msg.transform.rotation.w = z, w
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = \
        CAMERA_TRANSLATION_M
    t = conv.transform_from_msg(msg)
    assert (t.parent, t.child) == ('world', CAMERA)
    expected = RigidTransform.from_xyzw('world', CAMERA, CAMERA_TRANSLATION_M,
                                        CAMERA_ROTATION.as_quat())
    np.testing.assert_allclose(t.rotation, expected.rotation, atol=1e-12)
    points = np.random.default_rng(0).normal(size=(24, 3))
    np.testing.assert_allclose(t.apply(_in_camera(points)), points, atol=1e-12)


@pytest.mark.skipif(importlib.util.find_spec('tf2_ros') is None, reason=TF2_REASON)
def test_tf2_source_forecasts_camera_input_in_the_fixed_frame(tmp_path, model_path):
    """
    With tf2: the camera's transform comes from /tf_static, not from parameters.

    A body in a frame tf2 cannot transform ('nowhere') beside them delays
    neither (lookups never wait in the input callback); each of its frames is
    a counted no_transform drop and every other frame is accepted.
    """
    import tf2_ros
    motion = _cmu_motion(120)
    log = tmp_path / 'node.log'
    with node_process(_args(model_path, 'fixed_frame:=world'), log), \
            ros_context() as context:
        graph = _Graph(context)
        broadcaster = tf2_ros.StaticTransformBroadcaster(graph.node)
        msg = TransformStamped()
        msg.header.stamp = graph.node.get_clock().now().to_msg()
        msg.header.frame_id, msg.child_frame_id = 'world', CAMERA
        (msg.transform.rotation.x, msg.transform.rotation.y, msg.transform.rotation.z,
         msg.transform.rotation.w) = CAMERA_ROTATION.as_quat()
        (msg.transform.translation.x, msg.transform.translation.y,
         msg.transform.translation.z) = CAMERA_TRANSLATION_M
        broadcaster.sendTransform(msg)
        graph.wait_for_nodes(1)
        graph.spin(1.0)
        start = graph.now_ns() - 2 * 10 ** 8
        for i, pose in enumerate(motion):
            stamp = start + i * PERIOD_NS
            graph.pub.publish(conv.skeleton_to_msg(stamp, 'world', 'upright', NAMES, pose))
            graph.pub.publish(conv.skeleton_to_msg(stamp, CAMERA, 'kinect', NAMES,
                                                   _in_camera(pose)))
            graph.pub.publish(conv.skeleton_to_msg(stamp, 'nowhere', 'lost', NAMES, pose))
            graph.spin(1 / 60)
        last = start + (len(motion) - 1) * PERIOD_NS
        got = graph.forecasts['motion_predictor']
        graph.wait_status('motion_predictor', 'predictor', lambda s: (
            _values(s).get('frames_accepted'), _values(s).get('drop/no_transform'))
            == (str(2 * len(motion)), str(len(motion))), 10.0)
        assert spin_until(graph.executor, lambda: {
            (m.body_id, conv.time_to_ns(m.header.stamp)) for m in got
        } >= {('upright', last), ('kinect', last)}, 60.0), log.read_text()
        a, b = (conv.forecast_from_msg(next(m for m in got if m.body_id == body
                                            and conv.time_to_ns(m.header.stamp) == last))
                for body in ('upright', 'kinect'))
        assert a.frame_id == b.frame_id == 'world'
        np.testing.assert_allclose(a.positions_m, b.positions_m, atol=1e-4)
        graph.close()


def test_a_bad_transform_setting_leaves_the_node_unconfigured_with_the_reason(
        tmp_path, model_path):
    cases = {  # node name -> (parameters, what the log and /diagnostics must say)
        'bad_quaternion': (('fixed_frame:=world', f'static_transform_child:={CAMERA}',
                            'static_transform_rotation_xyzw:=[0.0, 0.0, 0.0, 0.5]'),
                           'static_transform_*: rotation quaternion (x, y, z, w) must have '
                           'unit norm'),
        'bad_parent': (('fixed_frame:=world', f'static_transform_child:={CAMERA}',
                        'static_transform_parent:=map'),
                       "static_transform_parent 'map' must be empty or equal fixed_frame"),
        'bad_length': (('static_transform_translation_m:=[1.0, 2.0]',),
                       'static_transform_translation_m has 2 entries; it takes 3 to 3'),
    }
    if importlib.util.find_spec('tf2_ros') is None:  # here: the tf2 source cannot start
        cases['no_tf2'] = (('fixed_frame:=world',),
                           'fixed_frame without static_transform_child needs tf2')
    with contextlib.ExitStack() as stack:
        for name, (params, _) in cases.items():  # started together: each imports torch
            stack.enter_context(node_process(_args(model_path, *params, name=name),
                                             tmp_path / f'{name}.log'))
        graph = _Graph(stack.enter_context(ros_context()), ())
        for name, (_, expected) in cases.items():
            status = graph.wait_status(name, 'predictor', lambda s: _level(s) == 2, 60.0)
            assert expected in status.message, status.message
            assert expected in (tmp_path / f'{name}.log').read_text()
        graph.close()
