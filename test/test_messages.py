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

"""Every message type makes a real round trip to a second process over DDS."""

from pathlib import Path

from geometry_msgs.msg import Point
from hypothesis import given, settings, strategies as st

from motionte_ros.body import skeleton
from motionte_ros.msg import ActionEstimate, ForecastError, MotionFeatures
from motionte_ros.msg import MotionForecast, Skeleton, ZoneStatus
from motionte_ros.online import label_filter
from motionte_ros.online.zone import ZoneReading
from motionte_ros.ros import conversions as conv
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from ros_helpers import node_process, ros_context, spin_until

HERE = Path(__file__).resolve().parent
QOS = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
STAMP_NS = 1_765_000_000_123_456_789


def _messages(rng):
    joints = skeleton.JOINT_NAMES
    positions = rng.normal(size=(len(joints), 3))
    confidence = rng.uniform(size=len(joints)).astype(np.float32)
    forecast = conv.ForecastData(
        stamp_ns=STAMP_NS, frame_id='world', body_id='b7', model_name='h_te',
        joint_names=joints, frame_period_ns=16_666_667,
        positions_m=rng.normal(size=(100, 24, 3)).astype(np.float32),
        uncertainty_m=rng.uniform(size=(100, 24, 3)).astype(np.float32),
        blend_weights=rng.dirichlet(np.ones(3), size=100).T.astype(np.float32))
    zone = ZoneReading(True, 1.25, 21, 0.0, 1.5)
    features = rng.normal(size=100).astype(np.float32)
    raw = rng.dirichlet(np.ones(5)).astype(np.float32)
    action = label_filter.action_label(
        raw, ('walking', 'running', 'jumping', 'dancing', 'cartwheel'), 'unknown', 0.3,
        belief=rng.dirichlet(np.ones(6)))
    return {
        Skeleton: (conv.skeleton_to_msg(STAMP_NS, 'world', 'b7', joints, positions,
                                        confidence), (positions, confidence)),
        MotionForecast: (conv.forecast_to_msg(forecast), forecast),
        MotionFeatures: (conv.features_to_msg(STAMP_NS, 'world', 'b7', 'bottleneck',
                                              features), features),
        ActionEstimate: (conv.action_to_msg(STAMP_NS, 'world', 'b7', action), action),
        ForecastError: (conv.forecast_error_to_msg(STAMP_NS, 'world', 'b7', 'h_te',
                                                   [80, 160, 320], [10.5, 20.25, 40.0],
                                                   [3, 2, 1], [30.5, 60.25, 120.0]), None),
        ZoneStatus: (conv.zone_status_to_msg(STAMP_NS, 'world', 'b7', zone, 0.95), zone),
    }


def _check(msg_type, received, expected):
    if msg_type is Skeleton:
        frame = conv.skeleton_from_msg(received)
        assert frame.stamp_ns == STAMP_NS and frame.frame_id == 'world'
        assert frame.body_id == 'b7' and frame.joint_names == skeleton.JOINT_NAMES
        np.testing.assert_array_equal(frame.positions_m, expected[0])
        np.testing.assert_array_equal(frame.confidence, expected[1])
    elif msg_type is MotionForecast:
        data = conv.forecast_from_msg(received)
        assert data.stamp_ns == expected.stamp_ns
        assert data.frame_period_ns == expected.frame_period_ns
        assert data.joint_names == expected.joint_names and data.model_name == 'h_te'
        np.testing.assert_array_equal(data.positions_m, expected.positions_m)
        np.testing.assert_array_equal(data.uncertainty_m, expected.uncertainty_m)
        assert data.frame_stamps_ns()[0] == STAMP_NS + 16_666_667
        assert data.blend_experts == ('model', 'zero_velocity', 'constant_velocity')
        np.testing.assert_array_equal(data.blend_weights, expected.blend_weights)
    elif msg_type is MotionFeatures:
        stamp_ns, body_id, layer, values = conv.features_from_msg(received)
        assert (stamp_ns, body_id, layer) == (STAMP_NS, 'b7', 'bottleneck')
        np.testing.assert_array_equal(values, expected)
    elif msg_type is ActionEstimate:
        stamp_ns, body_id, action = conv.action_from_msg(received)
        assert (stamp_ns, body_id) == (STAMP_NS, 'b7')
        assert action.labels == expected.labels and action.labels[-1] == 'unknown'
        assert action.smoothed and action.label == expected.label
        np.testing.assert_array_equal(action.probabilities, expected.probabilities)
        np.testing.assert_array_equal(action.raw_probabilities, expected.raw_probabilities)
        assert action.label == expected.labels[int(np.argmax(expected.probabilities))]
        assert action.confidence == pytest.approx(float(np.max(expected.probabilities)))
        assert action.unknown_threshold == pytest.approx(0.3)
    elif msg_type is ForecastError:
        body_id, horizons, errors, counts = conv.forecast_error_from_msg(received)
        assert body_id == 'b7'
        np.testing.assert_array_equal(horizons, [80, 160, 320])
        np.testing.assert_array_equal(errors, np.float32([10.5, 20.25, 40.0]))
        np.testing.assert_array_equal(counts, [3, 2, 1])
        np.testing.assert_array_equal(np.frombuffer(received.global_error_mm, np.float32),
                                      np.float32([30.5, 60.25, 120.0]))
    elif msg_type is ZoneStatus:
        stamp_ns, body_id, reading = conv.zone_status_from_msg(received)
        assert (stamp_ns, body_id, received.entry_joint) == (STAMP_NS, 'b7', 'right_wrist')
        assert reading == expected and received.confidence == pytest.approx(0.95)


def test_every_message_round_trips_through_a_second_process(tmp_path):
    messages = _messages(np.random.default_rng(0))
    with node_process([HERE / 'echo_process.py'], tmp_path / 'echo.log'), \
            ros_context() as context:
        node = rclpy.create_node('message_test', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        received = {}
        publishers = {}
        for msg_type in messages:
            name = msg_type.__name__
            publishers[msg_type] = node.create_publisher(msg_type, f'echo_in/{name}', QOS)
            node.create_subscription(
                msg_type, f'echo_out/{name}',
                lambda msg, t=msg_type: received.setdefault(t, msg), QOS)
        # Publish until the echo process has matched every publisher and answered.
        assert spin_until(executor, lambda: all(
            p.get_subscription_count() > 0 for p in publishers.values()), 30.0), \
            'the echo process never subscribed'
        for msg_type, (msg, _) in messages.items():
            publishers[msg_type].publish(msg)
        assert spin_until(executor, lambda: len(received) == len(messages), 30.0), \
            f'no echo for {set(messages) - set(received)}'
        for msg_type, (_, expected) in messages.items():
            _check(msg_type, received[msg_type], expected)
        executor.shutdown()
        node.destroy_node()


def test_forecast_from_msg_rejects_inconsistent_sizes():
    msg = MotionForecast(joint_names=['a', 'b'], num_frames=3)
    msg.positions = conv._float32_field(np.zeros(17))
    with pytest.raises(ValueError, match='expected num_frames x joints x 3 = 18'):
        conv.forecast_from_msg(msg)


def test_float32_fill_uses_the_fast_path():
    # array.array('f') is what the generated setter accepts without per-element checks.
    msg = MotionForecast()
    values = np.arange(7200, dtype=np.float32)
    msg.positions = conv._float32_field(values)
    np.testing.assert_array_equal(np.frombuffer(msg.positions, dtype=np.float32), values)


_names = st.lists(st.text(max_size=12), max_size=30)


@settings(max_examples=200, deadline=None)
@given(stamp_ns=st.integers(0, 2 ** 62), frame_id=st.text(max_size=20),
       body_id=st.text(max_size=20), names=_names, num_points=st.integers(0, 30),
       num_confidence=st.integers(0, 30), seed=st.integers(0, 2 ** 32 - 1))
def test_serialized_skeleton_reads_as_rclpy_deserializes_it(stamp_ns, frame_id, body_id, names,
                                                            num_points, num_confidence, seed):
    rng = np.random.default_rng(seed)
    msg = Skeleton(body_id=body_id, joint_names=names,
                   positions=[Point(x=x, y=y, z=z) for x, y, z in
                              rng.normal(size=(num_points, 3)).tolist()],
                   confidence=conv._float32_field(rng.random(num_confidence)))
    msg.header.stamp = conv.ns_to_time(stamp_ns)
    msg.header.frame_id = frame_id
    data = serialize_message(msg)
    fast = conv.skeleton_from_serialized(data)
    slow = conv.skeleton_from_msg(deserialize_message(data, Skeleton))
    assert (fast.stamp_ns, fast.frame_id, fast.body_id, fast.joint_names) == \
        (slow.stamp_ns, slow.frame_id, slow.body_id, slow.joint_names)
    np.testing.assert_array_equal(fast.positions_m, slow.positions_m.reshape(-1, 3))
    assert (fast.confidence is None) == (slow.confidence is None)
    if fast.confidence is not None:
        np.testing.assert_array_equal(fast.confidence, slow.confidence)
    # Every cut of the bytes is refused with ValueError, never read past its end.
    for cut in sorted({0, 3, 11, len(data) // 2, len(data) - 1}):
        if cut < len(data) and not _still_a_skeleton(data[:cut]):
            with pytest.raises(ValueError):
                conv.skeleton_from_serialized(data[:cut])


def _still_a_skeleton(data: bytes) -> bool:
    """Whether a cut message happens to end on a field boundary (a shorter valid Skeleton)."""
    try:
        deserialize_message(data, Skeleton)
    except Exception:
        return False
    return True


def test_other_encodings_of_a_skeleton_go_through_rclpy():
    msg = conv.skeleton_to_msg(5, 'world', 'b', ('pelvis',), np.ones((1, 3)))
    data = bytearray(serialize_message(msg))
    with pytest.raises(ValueError, match='not a serialized Skeleton'):
        conv.skeleton_from_serialized(b'\x00\x00' + bytes(data[2:]))  # big-endian header
    data[-1:] = b''  # truncated
    with pytest.raises(ValueError, match='truncated|fit'):
        conv.skeleton_from_serialized(bytes(data))


def test_joint_names_seen_before_are_reused_only_when_the_bytes_match():
    pose = np.zeros((3, 3))
    msgs = [conv.skeleton_to_msg(5, 'w', 'b', names, pose) for names in
            (('a', 'b', 'c'), ('a', 'b', 'cd'), ('a', 'b', 'c'), ('ab', 'b', 'c'))]
    for _ in range(2):  # the second pass reads every name tuple from the seen bytes
        for msg in msgs:
            frame = conv.skeleton_from_serialized(serialize_message(msg))
            assert frame.joint_names == tuple(msg.joint_names)
    assert len(conv._JOINT_NAMES_SEEN) <= conv._MAX_JOINT_NAMES_SEEN
