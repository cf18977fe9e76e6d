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
Zone node: the example consumer of `~/forecast` a planner would write.

Reads the predictor's forecasts and a robot zone given as parameters (a box
or a vertical cylinder in the forecasts' frame, the predictor's
fixed_frame) and publishes per body and forecast on `~/status`
(motionte_ros/ZoneStatus) the time until a joint may enter the zone at the
stated confidence (from the published sigma), the least forecast distance to
it, and the zone and entry points on `~/markers`.  The logic is
motionte_ros.online.zone; this node only reads and publishes messages.
"""

import sys

from motionte_ros.msg import MotionForecast, ZoneStatus
from motionte_ros.online.zone import read_forecast, ZoneConfig
from motionte_ros.ros import conversions
from motionte_ros.ros.spin import declare_read_only, run_node
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from visualization_msgs.msg import MarkerArray

INPUT_QOS = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE)
ZONE = ZoneConfig()
PARAMETERS = (
    ('forecast_topic', 'motion_predictor/forecast', 'MotionForecast topic to read'),
    ('frame_id', '', "the zone's frame; forecasts in another frame are dropped and counted "
     "(empty: the forecasts' frame, whatever it is)"),
    ('zone_shape', ZONE.shape, 'box (axis-aligned) or cylinder (vertical)'),
    ('zone_center_m', list(ZONE.center_m), 'box centre, or the cylinder axis at mid-height, '
     'x y z metres'),
    ('zone_size_m', list(ZONE.size_m), 'box extents x y z metres; cylinder: [2] its height'),
    ('zone_radius_m', ZONE.radius_m, 'cylinder radius, metres'),
    ('margin_m', ZONE.margin_m, 'a joint this close counts as in the zone, metres'),
    ('confidence', ZONE.confidence, 'entries are stated at this confidence: a joint within '
     'margin + z * sigma of the zone, z its one-sided Gaussian quantile (1.645 at 0.95)'),
)


class ZoneNode(Node):
    """Read forecasts against a zone; publish each body's time to entry and least distance."""

    def __init__(self):
        """Read the parameters (the zone is checked: ValueError) and wire the topics."""
        super().__init__('motionte_zone')
        p = {name: self.get_parameter(name).value
             for name in declare_read_only(self, PARAMETERS)}
        self.zone = ZoneConfig(shape=p['zone_shape'], center_m=tuple(p['zone_center_m']),
                               size_m=tuple(p['zone_size_m']), radius_m=p['zone_radius_m'],
                               margin_m=p['margin_m'], confidence=p['confidence'])
        self.frame_id = p['frame_id']
        self.counts = {'forecasts': 0, 'bad_forecasts': 0, 'other_frame': 0}
        self.entries = {}  # body id -> (stamp ns, the entering joint's position at entry)
        self.status_pub = self.create_publisher(ZoneStatus, '~/status', 10)
        self.markers_pub = self.create_publisher(MarkerArray, '~/markers', 10)
        self.create_subscription(MotionForecast, p['forecast_topic'], self.on_forecast,
                                 INPUT_QOS)

    def on_forecast(self, msg: MotionForecast):
        """Read one forecast against the zone; publish its status and the markers."""
        try:
            data = conversions.forecast_from_msg(msg)
        except ValueError as e:
            self.counts['bad_forecasts'] += 1
            self.get_logger().warning(f'forecast ignored: {e}', throttle_duration_sec=5.0)
            return
        if self.frame_id and data.frame_id != self.frame_id:
            self.counts['other_frame'] += 1
            self.get_logger().warning(
                f'forecast in frame {data.frame_id[:64]!r}, the zone is in '
                f"{self.frame_id!r}: dropped (set the predictor's fixed_frame)",
                throttle_duration_sec=5.0)
            return
        self.counts['forecasts'] += 1
        period_s = data.frame_period_ns / 1e9
        reading = read_forecast(self.zone, data.positions_m, period_s, data.uncertainty_m)
        self.status_pub.publish(conversions.zone_status_to_msg(
            data.stamp_ns, data.frame_id, data.body_id, reading, self.zone.confidence))
        if reading.entering and reading.time_to_entry_s > 0:
            k = int(round(reading.time_to_entry_s / period_s)) - 1
            self.entries[data.body_id] = (data.stamp_ns, data.positions_m[k, reading.entry_joint])
        else:
            self.entries.pop(data.body_id, None)
        horizon_ns = data.frame_period_ns * len(data.positions_m)
        self.entries = {b: e for b, e in self.entries.items()  # bodies that went quiet go
                        if data.stamp_ns - e[0] <= horizon_ns}
        if self.markers_pub.get_subscription_count():
            points = {b: e[1] for b, e in self.entries.items()}
            self.markers_pub.publish(conversions.zone_markers(
                data.stamp_ns, data.frame_id, self.zone, bool(points), points))


def main(args=None) -> int:
    """Run the zone node until SIGINT or SIGTERM."""
    return run_node(ZoneNode, 'motionte_zone', (ValueError,), args)


if __name__ == '__main__':
    sys.exit(main())
