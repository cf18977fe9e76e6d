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

"""The predictor node in its own process, over real DDS: inputs, outputs, bad input, exits."""

import signal
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402, I100
from geometry_msgs.msg import Point, Pose, PoseArray  # noqa: E402
from motionte_ros.body import skeleton  # noqa: E402
from motionte_ros.models import checkpoint  # noqa: E402
from motionte_ros.msg import ActionEstimate, MotionFeatures  # noqa: E402
from motionte_ros.msg import MotionForecast, Skeleton  # noqa: E402
from motionte_ros.online import trackers  # noqa: E402
from motionte_ros.online.predictor import Predictor, PredictorConfig  # noqa: E402
from motionte_ros.ros import conversions as conv  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import qos_profile_sensor_data, QoSProfile, QoSReliabilityPolicy  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from ros_helpers import node_process, ros_context, spin_until  # noqa: E402
import torch  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

torch.set_num_threads(1)
NODE = ['-m', 'motionte_ros.ros.predictor_node']
RELIABLE = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
NAMES = skeleton.JOINT_NAMES
PERIOD_NS = 16_666_667


@pytest.fixture(scope='module')
def model_path(tiny_checkpoint):
    return tiny_checkpoint


def _motion(num, seed=0):
    rng = np.random.default_rng(seed)
    amp = rng.uniform(0.02, 0.1, size=(24, 3))
    t = np.arange(num)[:, None, None] / 60.0
    return skeleton.rest_pose_m() + amp * np.sin(2 * np.pi * 0.8 * t) + [0.5, 0.0, 0.9]


def _args(model_path, *params):
    args = [*NODE, '--ros-args', '-p', f'model_path:={model_path}', '-p',
            'input_topic:=/test/skeletons']
    for p in params:
        args += ['-p', p]
    return args


class _Graph:
    """A test node that publishes input and records every output of the predictor."""

    def __init__(self, context, input_type=Skeleton, qos=RELIABLE, topic='/test/skeletons'):
        self.node = rclpy.create_node('predictor_node_test', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.pub = self.node.create_publisher(input_type, topic, qos)
        self.got = {t: [] for t in (MotionForecast, MotionFeatures, ActionEstimate,
                                    MarkerArray, DiagnosticArray)}
        for msg_type, topic in ((MotionForecast, '/motion_predictor/forecast'),
                                (MotionFeatures, '/motion_predictor/features'),
                                (ActionEstimate, '/motion_predictor/action'),
                                (MarkerArray, '/motion_predictor/markers'),
                                (DiagnosticArray, '/diagnostics')):
            self.node.create_subscription(msg_type, topic, self.got[msg_type].append, RELIABLE)

    def wait_for_node(self):
        """Wait until the node subscribes and its outputs reach this node (loaded: minutes)."""
        assert spin_until(self.executor, lambda: self.pub.get_subscription_count() > 0
                          and self.node.count_publishers('/motion_predictor/forecast') > 0
                          and self.got[DiagnosticArray], 180.0), \
            'the predictor node never subscribed, or its outputs never reached this node'
        time.sleep(0.2)  # let its publishers match ours

    def publish(self, msg):
        self.pub.publish(msg)
        self.executor.spin_once(timeout_sec=0.002)

    def now_ns(self):
        return self.node.get_clock().now().nanoseconds

    def forecasts(self, body_id):
        return [conv.forecast_from_msg(m) for m in self.got[MotionForecast]
                if m.body_id == body_id]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


def _junk(now_ns):
    """Yield bad Skeleton messages of every kind the node must survive."""
    pose = skeleton.rest_pose_m()
    good = conv.skeleton_to_msg(now_ns - 10 ** 9, 'world', 'junk', NAMES, pose)
    yield Skeleton()                                             # empty
    yield conv.skeleton_to_msg(now_ns, 'world', 'junk', NAMES, np.full((24, 3), np.nan))
    short = conv.skeleton_to_msg(now_ns, 'world', 'junk', NAMES, pose)
    short.positions = short.positions[:23]                       # wrong length
    yield short
    bad_conf = conv.skeleton_to_msg(now_ns, 'world', 'junk', NAMES, pose)
    bad_conf.confidence = conv._float32_field(np.ones(3))        # wrong length
    yield bad_conf
    yield conv.skeleton_to_msg(now_ns, 'world', 'junk', NAMES[:-1] + ('pelvis',), pose)
    yield conv.skeleton_to_msg(now_ns, 'world', 'junk', [f'wing{i}' for i in range(24)], pose)
    yield conv.skeleton_to_msg(0, 'world', 'junk', NAMES, pose)  # stamp zero
    yield conv.skeleton_to_msg(now_ns + 100 * 10 ** 9, 'world', 'junk', NAMES, pose)
    yield good
    yield conv.skeleton_to_msg(now_ns - 2 * 10 ** 9, 'world', 'junk', NAMES, pose)  # back
    yield conv.skeleton_to_msg(now_ns - 1 * 10 ** 9, 'map', 'junk', NAMES, pose)   # frame
    inf = pose.copy()
    inf[5] = np.inf
    yield conv.skeleton_to_msg(now_ns - 9 * 10 ** 8, 'map', 'junk', NAMES, inf)
    for i in range(40):                                          # a flood of body ids
        yield conv.skeleton_to_msg(now_ns - 10 ** 9, 'world', f'flood{i}', NAMES, pose)
    raw = serialize_message(good)
    yield raw[:len(raw) // 2]                                    # truncated on the wire
    yield raw[:12] + b'\xff\xff\xff\x7f' + raw[16:]             # a 2 GB string length


def test_node_forecasts_correctly_over_dds_even_after_bad_input(tmp_path, model_path):
    params = ('input_qos:=reliable', 'stale_timeout_s:=1.0', 'markers_rate_hz:=100.0',
              'max_bodies:=10')
    loaded = checkpoint.load(model_path)
    with node_process(_args(model_path, *params), tmp_path / 'node.log') as proc, \
            ros_context() as context:
        graph = _Graph(context)
        graph.wait_for_node()
        for msg in _junk(graph.now_ns()):
            graph.publish(msg)
        # A clean 60 Hz stream of 120 frames for a new body, stamped in the recent past.
        motion = _motion(120)
        stamps = graph.now_ns() - 3 * 10 ** 9 + np.arange(120) * PERIOD_NS
        expected = []
        reference = Predictor(loaded, PredictorConfig(
            forecast_interval_s=1 / 60, feature_layers=('bottleneck',), classify=True))
        for i, (s, pose) in enumerate(zip(stamps, motion)):
            graph.publish(conv.skeleton_to_msg(int(s), 'world', 'clean', NAMES, pose))
            if i > 0:  # the flood left max_bodies tracked: a new body gets a slot on frame 2
                reference.add_frame('clean', int(s), 'world', NAMES, pose)
                # Stepped at every frame as the node is: the blend scores what it forecast.
                expected = reference.step(int(s)) or expected
            # In lock-step once forecasts flow, so a loaded machine loses no input frame.
            if i < 16:
                time.sleep(0.02)
            else:
                assert spin_until(graph.executor, lambda: any(
                    f.stamp_ns == s for f in graph.forecasts('clean')), 10.0), i
        assert spin_until(graph.executor, lambda: any(
            f.stamp_ns == stamps[-1] for f in graph.forecasts('clean')), 20.0), \
            (tmp_path / 'node.log').read_text()
        (expected,) = expected
        assert expected.stamp_ns == stamps[-1] and expected.blend.weights[0].max() < 1.0
        (last,) = [f for f in graph.forecasts('clean') if f.stamp_ns == stamps[-1]]

        assert last.frame_id == 'world' and last.model_name == 'h_te'
        assert last.frame_period_ns == PERIOD_NS and last.joint_names == NAMES
        np.testing.assert_allclose(last.positions_m, expected.forecast_m, atol=1e-5)
        # Features, actions and markers came with it.

        def last_features():
            return [m for m in graph.got[MotionFeatures] if m.body_id == 'clean'
                    and conv.time_to_ns(m.header.stamp) == stamps[-1]]
        assert spin_until(graph.executor, last_features, 60.0)
        assert last_features()[0].layer == 'bottleneck'
        np.testing.assert_allclose(conv.features_from_msg(last_features()[0])[3],
                                   expected.features['bottleneck'], atol=1e-5)
        assert spin_until(graph.executor, lambda: any(
            conv.time_to_ns(m.header.stamp) == stamps[-1] for m in graph.got[ActionEstimate]
            if m.body_id == 'clean'), 60.0)
        actions = [m for m in graph.got[ActionEstimate] if m.body_id == 'clean']
        unknown = loaded.classifier.config.unknown_label
        assert tuple(actions[-1].labels) == loaded.class_names + (unknown,)
        # Smoothed by default (the filter saw every forecast of the stream, the reference
        # only the last), with this window's own probabilities beside the filter's.
        (last_action,) = [conv.action_from_msg(m)[2] for m in actions
                          if conv.time_to_ns(m.header.stamp) == stamps[-1]]
        assert last_action.smoothed and last_action.probabilities.sum() == pytest.approx(1.0)
        assert last_action.label == unknown or last_action.label in loaded.class_names
        assert last_action.label == last_action.labels[int(np.argmax(
            last_action.probabilities))]
        np.testing.assert_allclose(last_action.raw_probabilities[:-1],
                                   expected.action_probabilities, atol=1e-5)
        markers = [m for a in graph.got[MarkerArray] for m in a.markers]
        assert any(m.ns == 'motionte/clean' and m.action == Marker.ADD for m in markers)
        assert any(m.ns == 'motionte/clean' and m.type == Marker.LINE_STRIP
                   and len(m.points) == 101 for m in markers)  # the pelvis trajectory
        # The stale body's markers are deleted, and the drops show in /diagnostics.
        assert spin_until(graph.executor, lambda: any(
            m.ns == 'motionte/clean' and m.action == Marker.DELETE
            for a in graph.got[MarkerArray] for m in a.markers), 60.0)

        def diagnostics():
            arrays = graph.got[DiagnosticArray]
            return {kv.key: kv.value for kv in arrays[-1].status[0].values} if arrays else {}
        assert spin_until(graph.executor,
                          lambda: int(diagnostics().get('forecasts', 0)) >= 104, 60.0)
        values = diagnostics()
        for key, count in (('drop/empty', 1), ('drop/root_missing', 1),
                           ('drop/length_mismatch', 2), ('drop/duplicate_joint_names', 1),
                           ('drop/unknown_joint_names', 1), ('drop/bad_stamp', 1),
                           ('drop/future_stamp', 1), ('reset_backwards', 1),
                           ('reset_frame_id', 1), ('drop/malformed', 2)):
            assert int(values[key]) == count, (key, values)
        assert int(values['drop/too_many_bodies']) == 40 - 9 + 1  # flood ids and clean's first
        assert int(values['bodies_evicted']) >= 1
        # Warm-up: the first forecast comes once 0.25 s are buffered (the 17th frame).
        assert int(values['forecasts']) == 120 - 16
        assert float(values['inference_ms_p50']) > 0
        assert values['uncertainty_scale_max'] == 'nan'  # uncertainty_samples is 0
        assert proc.poll() is None, 'the node died'
        graph.close()
        # SIGTERM (what a background process gets) ends it promptly with status 0.
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0


def test_kinect_marker_input(tmp_path, model_path):
    names = trackers.TRACKER_JOINT_NAMES['azure_kinect']
    params = ('input_type:=kinect_markers', 'joint_mapping:=azure_kinect',
              'input_qos:=reliable')
    with node_process(_args(model_path, *params), tmp_path / 'node.log'), \
            ros_context() as context:
        graph = _Graph(context, MarkerArray)
        graph.wait_for_node()
        start = graph.now_ns() - 10 ** 9
        for i in range(30):
            msg = MarkerArray()
            for body in (1, 3):
                for j, _ in enumerate(names):
                    m = Marker(id=body * 100 + j, action=Marker.ADD)
                    m.header.frame_id = 'depth_camera_link'
                    m.header.stamp = conv.ns_to_time(start + i * PERIOD_NS)
                    m.pose.position = Point(x=float(body), y=0.01 * j, z=0.02 * i)
                    msg.markers.append(m)
            graph.publish(msg)
            time.sleep(0.01)
        assert spin_until(graph.executor, lambda: graph.forecasts('1') and
                          graph.forecasts('3'), 20.0), (tmp_path / 'node.log').read_text()
        forecast = graph.forecasts('3')[-1]
        assert forecast.frame_id == 'depth_camera_link'
        assert np.all(np.isfinite(forecast.positions_m))
        # The root (pelvis, k4abt joint 0) of body 3 was at x = 3 m.
        assert abs(forecast.positions_m[:, 0, 0].mean() - 3.0) < 0.5
        graph.close()


def test_pose_array_input_with_sensor_data_qos(tmp_path, model_path):
    names = trackers.TRACKER_JOINT_NAMES['mediapipe_33']
    params = ('input_type:=pose_array', 'joint_mapping:=mediapipe_33',
              'pose_array_body_id:=person')
    with node_process(_args(model_path, *params), tmp_path / 'node.log'), \
            ros_context() as context:
        graph = _Graph(context, PoseArray, qos_profile_sensor_data)
        graph.wait_for_node()
        start = graph.now_ns() - 10 ** 9
        for i in range(45):
            msg = PoseArray()
            msg.header.frame_id = 'camera'
            msg.header.stamp = conv.ns_to_time(start + i * PERIOD_NS)
            msg.poses = [Pose() for _ in names]
            for j, pose in enumerate(msg.poses):
                pose.position = Point(x=0.01 * j, y=0.5, z=1.0 + 0.01 * i)
            graph.publish(msg)
            time.sleep(0.01)
        assert spin_until(graph.executor, lambda: graph.forecasts('person'), 20.0), \
            (tmp_path / 'node.log').read_text()
        forecast = graph.forecasts('person')[-1]
        assert forecast.frame_id == 'camera' and np.all(np.isfinite(forecast.positions_m))
        graph.close()


def test_parameters_are_validated_when_set(model_path):
    from motionte_ros.ros.predictor_node import PredictorNode
    from rclpy.exceptions import ParameterException
    from rclpy.parameter import Parameter
    with ros_context() as context:
        node = PredictorNode(context=context, parameter_overrides=[
            Parameter('model_path', value=str(model_path))])
        for descriptor in node.describe_parameters(['model_path', 'marker_horizons_ms']):
            assert descriptor.description
        bad = node.set_parameters([Parameter('marker_horizons_ms', value=[-1.0])])[0]
        assert not bad.successful and 'outside its range' in bad.reason
        good = node.set_parameters([Parameter('marker_horizons_ms', value=[100.0, 300.0])])[0]
        assert good.successful
        frozen = node.set_parameters([Parameter('input_topic', value='other')])[0]
        assert not frozen.successful and 'unconfigured' in frozen.reason  # configured now
        node.destroy_node()
        explicit = ','.join(['hips'] + [''] * 23)
        node = PredictorNode(context=context, parameter_overrides=[
            Parameter('model_path', value=str(model_path)),
            Parameter('joint_mapping', value=explicit),
            Parameter('uncertainty_samples', value=4),
            Parameter('adapt_uncertainty', value=False)])
        assert node.predictor.config.joint_mapping == ('hips',) + ('',) * 23
        assert node.predictor.config.uncertainty_samples == 4
        assert not node.predictor.config.adapt_uncertainty
        node.destroy_node()
        # No model_path: a camera tracker's preset loads the shipped tracker model.
        from motionte_ros import paths
        if paths.shipped_model(tracker=True) != paths.shipped_model():
            node = PredictorNode(context=context, parameter_overrides=[
                Parameter('joint_mapping', value='kinect_v2')])
            assert node.checkpoint.path == paths.shipped_model(tracker=True)
            assert node.checkpoint.path.name == 'h_te_tracker.pt'
            node.destroy_node()
        # A bad start-up value: the node stays unconfigured with the reason (see
        # test_predictor_lifecycle.py for the same over DDS).
        node = PredictorNode(context=context, parameter_overrides=[
            Parameter('model_path', value=str(model_path)),
            Parameter('joint_mapping', value='kinect_v1')])
        assert node.lifecycle_state() == 'unconfigured'
        assert 'unknown tracker preset' in node._error
        node.destroy_node()
        # A value of the wrong type is refused by rclpy itself: no node at all.
        with pytest.raises(ParameterException):
            PredictorNode(context=context, parameter_overrides=[
                Parameter('predict_rate_hz', value='fast')])


def test_marker_building_and_tracker_message_parsing():
    observed = skeleton.rest_pose_m()
    observed[skeleton.JOINT_INDEX['left_hand']] = np.nan  # a missing joint: its bone is left out
    forecasts = [observed + 0.1, observed + 0.2, observed + 0.3]
    array = conv.body_markers(5, 'world', 'p1', observed, forecasts)
    assert [m.id for m in array.markers] == [0, 1, 2, 3]
    assert {m.ns for m in array.markers} == {'motionte/p1'}
    assert len(array.markers[0].points) == 2 * 22 and len(array.markers[1].points) == 2 * 22
    alphas = [m.color.a for m in array.markers]
    assert alphas[0] == 1.0 and alphas[1] > alphas[2] > alphas[3]  # fading with horizon
    deleted = conv.delete_body_markers(5, 'world', 'p1', 4)
    assert [(m.id, m.action) for m in deleted.markers] == [(i, Marker.DELETE) for i in range(4)]
    # The forecast pelvis trajectory: one line from the observed pelvis through every frame.
    path = observed[0] + np.linspace(0.01, 1.0, 100)[:, None] * np.array([1.0, 0.5, 0.0])
    array = conv.body_markers(5, 'world', 'p1', observed, forecasts, pelvis_path_m=path)
    line = array.markers[-1]
    assert line.id == 4 and line.type == Marker.LINE_STRIP and len(line.points) == 101
    assert (line.points[0].x, line.points[-1].x) == pytest.approx((observed[0, 0], path[-1, 0]))

    names = trackers.TRACKER_JOINT_NAMES['azure_kinect']
    msg = MarkerArray()
    for marker_id in (201, 200, 1, 299, 0):
        m = Marker(id=marker_id, action=Marker.ADD)
        m.header.frame_id = 'depth'
        m.header.stamp = conv.ns_to_time(7)
        m.pose.position.x = float(marker_id)
        msg.markers.append(m)
    msg.markers.append(Marker(id=300, action=Marker.DELETE))
    frames = {f.body_id: f for f in conv.kinect_markers_to_frames(msg, names)}
    assert sorted(frames) == ['0', '2']
    assert frames['2'].joint_names == (names[0], names[1], 'joint_99')
    np.testing.assert_array_equal(frames['2'].positions_m[:, 0], [200, 201, 299])
    assert frames['0'].stamp_ns == 7 and frames['0'].frame_id == 'depth'

    poses = PoseArray(poses=[Pose() for _ in range(3)])
    poses.poses[2].position.z = 1.5
    frame = conv.pose_array_to_frame(poses, ('a', 'b', 'c'), 'person')
    assert frame.body_id == 'person' and frame.positions_m.shape == (3, 3)
    assert frame.positions_m[2, 2] == 1.5
