#!/usr/bin/env python3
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
The transport floor of bench_latency.py: a relay in the predictor node's place.

Takes each Skeleton on /bench/skeletons (the node's input QoS: best effort,
depth 100), reads it as the node does (serialized, conv.skeleton_from_serialized)
and publishes a MotionForecast of the shipped model's size
(100 frames x 24 joints) with the input's stamp on
/motion_predictor/forecast, with no model and no buffering: what DDS, rclpy
and the message conversions cost on their own.  Spins the executor of
$MOTIONTE_EXECUTOR (motionte_ros.ros.spin.make_executor), as the node does.
"""

import signal
import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from motionte_ros.body import skeleton
from motionte_ros.msg import MotionForecast, Skeleton
from motionte_ros.ros import conversions as conv
from motionte_ros.ros.spin import make_executor, spin
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import qos_profile_sensor_data, QoSProfile, QoSReliabilityPolicy

FORECAST_FRAMES = 100


def main() -> int:
    """Relay until SIGTERM."""
    rclpy.init(args=sys.argv)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    node = rclpy.create_node('motion_predictor')
    reliable = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE)
    forecast_pub = node.create_publisher(MotionForecast, '~/forecast', reliable)
    diagnostics_pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
    zeros = np.zeros((FORECAST_FRAMES, skeleton.NUM_JOINTS, 3), np.float32)

    def relay(data: bytes):
        frame = conv.skeleton_from_serialized(data)
        forecast_pub.publish(conv.forecast_to_msg(conv.ForecastData(
            stamp_ns=frame.stamp_ns, frame_id=frame.frame_id, body_id=frame.body_id,
            model_name='relay', joint_names=skeleton.JOINT_NAMES,
            frame_period_ns=16_666_667, positions_m=zeros, uncertainty_m=None)))

    def diagnostics():
        diagnostics_pub.publish(DiagnosticArray(status=[DiagnosticStatus(
            name='motion_predictor: predictor',
            values=[KeyValue(key='inference_ms_p50', value='0.0')])]))

    sensor_data = QoSProfile(depth=100, reliability=qos_profile_sensor_data.reliability,
                             durability=qos_profile_sensor_data.durability,
                             history=qos_profile_sensor_data.history)
    node.create_subscription(Skeleton, '/bench/skeletons', relay, sensor_data, raw=True)
    node.create_timer(1.0, diagnostics)
    executor = make_executor(default='events')  # as the predictor node ($MOTIONTE_EXECUTOR)
    executor.add_node(node)
    try:
        spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    executor.shutdown(timeout_sec=1.0)
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
