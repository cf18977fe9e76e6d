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

"""The zone node over real DDS: a replayed walk into a zone, entry time against the truth."""

from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from motionte_ros.msg import MotionForecast, Skeleton, ZoneStatus  # noqa: E402, I100
from motionte_ros.online.zone import distance_m, ZoneConfig  # noqa: E402
from motionte_ros.ros import conversions as conv  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, QoSReliabilityPolicy  # noqa: E402
from ros_helpers import node_process, ros_context, spin_until  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CLIP = REPO / 'recordings' / '07_05.amc'   # CMU 07_05, a slow walk along +x (~0.95 m/s)
MODEL = REPO / 'models' / 'h_te_cmu.pt'
RELIABLE = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
TOPIC = '/test/zone/skeletons'
# A cylinder in the walk's path: its pelvis passes x = 1.3 m about 3.5 s in.
ZONE = ZoneConfig(shape='cylinder', center_m=(1.6, 0.5, 1.0), size_m=(0.6, 0.6, 2.0),
                  radius_m=0.3)


def _p(name, value):
    return ['-p', f'{name}:={value}']


def test_the_zone_node_reports_when_the_replayed_walk_enters(tmp_path):
    predictor = ['-m', 'motionte_ros.ros.predictor_node', '--ros-args',
                 *_p('model_path', MODEL), *_p('input_topic', TOPIC), *_p('classify', 'false'),
                 *_p('feature_layer', "''"), *_p('input_qos', 'reliable')]
    zone = ['-m', 'motionte_ros.ros.zone_node', '--ros-args',
            *_p('forecast_topic', '/motion_predictor/forecast'), *_p('frame_id', 'world'),
            *_p('zone_shape', ZONE.shape), *_p('zone_center_m', list(ZONE.center_m)),
            *_p('zone_size_m', list(ZONE.size_m)), *_p('zone_radius_m', ZONE.radius_m)]
    replay = ['-m', 'motionte_ros.ros.replay_node', '--ros-args', *_p('files', f'[{CLIP}]'),
              *_p('topic', TOPIC), *_p('loop', 'false'), *_p('wait_for_subscribers', 2),
              # A tracker's 30 Hz, played at half speed (its stamps keep the recording's
              # times) so that a loaded test host keeps up with every frame.
              *_p('publish_fps', 30.0), *_p('rate_scale', 0.5)]
    with node_process(predictor, tmp_path / 'predictor.log'), \
            node_process(zone, tmp_path / 'zone.log'), ros_context() as context:
        node = rclpy.create_node('zone_test', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        skeletons, forecasts, statuses = [], [], []
        node.create_subscription(Skeleton, TOPIC, skeletons.append, RELIABLE)
        node.create_subscription(MotionForecast, '/motion_predictor/forecast',
                                 forecasts.append, RELIABLE)
        node.create_subscription(ZoneStatus, '/motionte_zone/status', statuses.append,
                                 RELIABLE)
        assert spin_until(executor, lambda: node.count_publishers('/motionte_zone/status')
                          and node.count_subscribers(TOPIC) >= 2, 60.0), \
            (tmp_path / 'predictor.log').read_text() + (tmp_path / 'zone.log').read_text()
        with node_process(replay, tmp_path / 'replay.log'):
            assert spin_until(executor, lambda: len(skeletons) >= 129, 60.0), \
                (tmp_path / 'replay.log').read_text()
            last_ns = conv.time_to_ns(skeletons[-1].header.stamp)
            assert spin_until(executor, lambda: any(  # the last forecast's reading
                conv.time_to_ns(s.header.stamp) >= last_ns - 2e7 for s in statuses), 30.0), \
                (tmp_path / 'zone.log').read_text()
        executor.shutdown()
        node.destroy_node()

    # The truth: when a replayed joint first lies in the zone.
    frames = [conv.skeleton_from_msg(m) for m in skeletons]
    stamps_ns = np.array([f.stamp_ns for f in frames])
    poses = np.array([f.positions_m for f in frames])
    inside = distance_m(ZONE, poses).min(axis=1) <= 0.0
    assert inside.any() and not inside[0]
    entry_ns = int(stamps_ns[np.argmax(inside)])
    assert 2.5e9 < entry_ns - stamps_ns[0] < 4.0e9  # after the blend's first 2 s

    # Every status is a forecast's reading; those made 0.2-0.8 s before the entry
    # (after the body's first 2 s) see it coming, each within that forecast's own error.
    by_stamp = {conv.time_to_ns(m.header.stamp): m for m in forecasts}
    checked = 0
    for status in statuses:
        stamp_ns, body_id, reading = conv.zone_status_from_msg(status)
        assert body_id == '0' and status.header.frame_id == 'world'
        lead_s = (entry_ns - stamp_ns) / 1e9
        if not 0.2 <= lead_s <= 0.8:
            continue
        assert reading.entering, (lead_s, reading)
        # The forecast's error at the entry's horizon, over its joints, in seconds of walk.
        forecast = conv.forecast_from_msg(by_stamp[stamp_ns])
        k = int(round(lead_s * 1e9 / forecast.frame_period_ns)) - 1
        truth = poses[np.argmin(np.abs(stamps_ns - entry_ns))]
        error_m = float(np.linalg.norm(forecast.positions_m[k] - truth, axis=-1).max())
        speed_mps = 0.95
        tolerance_s = error_m / speed_mps + 2 * forecast.frame_period_ns / 1e9
        predicted_ns = stamp_ns + reading.time_to_entry_s * 1e9
        assert abs(predicted_ns - entry_ns) / 1e9 <= tolerance_s, \
            (lead_s, reading.time_to_entry_s, error_m)
        checked += 1
    assert checked >= 12, (checked, len(statuses), len(forecasts), len(skeletons))
