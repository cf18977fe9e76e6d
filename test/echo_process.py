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

"""A second process for the message tests: republishes every message type it receives."""

import signal
import sys

from motionte_ros.msg import ActionEstimate, ForecastError, MotionFeatures
from motionte_ros.msg import MotionForecast, Skeleton, ZoneStatus
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy

TYPES = (Skeleton, MotionForecast, MotionFeatures, ActionEstimate, ForecastError, ZoneStatus)
QOS = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)


def main():
    """Echo `echo_in/<Type>` to `echo_out/<Type>` until SIGTERM."""
    rclpy.init()
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    node = rclpy.create_node('motionte_echo')
    keep = []
    for msg_type in TYPES:
        name = msg_type.__name__
        pub = node.create_publisher(msg_type, f'echo_out/{name}', QOS)
        keep.append(node.create_subscription(msg_type, f'echo_in/{name}', pub.publish, QOS))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
