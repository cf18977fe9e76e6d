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
Evaluator node: scores live forecasts against the frames that arrive later.

Subscribes to the Skeleton topic and the predictor's forecasts (and action
labels, which it logs); publishes the running error per horizon and body as
ForecastError on `~/error` (the model's, and the zero-velocity baseline's
under model_name 'zero_velocity') and on /diagnostics.  The matching is
motionte_ros.online.live_eval.  With `report_path` set it also writes a JSON report
(errors, counts, the latest fully scored forecast with its truth), which the
demo turns into a figure.
"""

import json
import math
import os
from pathlib import Path
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from motionte_ros.msg import ActionEstimate, ForecastError, MotionForecast, Skeleton
from motionte_ros.online.live_eval import LiveEvalConfig, LiveEvaluator
from motionte_ros.ros import conversions
from motionte_ros.ros.spin import declare_read_only, run_node
import numpy as np
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy

BASELINE_NAME = 'zero_velocity'
# Reliable: a dropped skeleton or forecast would bias the score.
INPUT_QOS = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE)

PARAMETERS = (
    ('skeleton_topic', 'skeletons', 'Skeleton topic the forecasts are scored against'),
    ('forecast_topic', 'motion_predictor/forecast', 'MotionForecast topic to score'),
    ('action_topic', 'motion_predictor/action', 'ActionEstimate topic whose labels are logged'),
    ('horizons_ms', [80.0, 160.0, 320.0, 400.0, 560.0, 1000.0], 'horizons scored, ms'),
    ('root_relative', True, 'score root-relative poses (the offline metric); else global'),
    ('max_gap_s', 0.25, 'observed frames further apart (or going back) reset a body'),
    ('publish_period_s', 1.0, 'how often errors are published, logged and reported, s'),
    ('report_path', '', 'JSON report written every period and at shutdown; empty: none'),
)


class EvaluatorNode(Node):
    """Match forecasts with later skeletons; publish running errors per horizon and body."""

    def __init__(self):
        """Read the parameters and wire the subscriptions, publishers and timer."""
        super().__init__('motionte_evaluator')
        p = {name: self.get_parameter(name).value
             for name in declare_read_only(self, PARAMETERS)}
        if not p['publish_period_s'] > 0:
            raise ValueError(f'publish_period_s must be > 0, got {p["publish_period_s"]}')
        self.evaluator = LiveEvaluator(LiveEvalConfig(
            horizons_ms=tuple(float(h) for h in p['horizons_ms']),
            root_relative=p['root_relative'], max_gap_s=p['max_gap_s']))
        self.report_path = Path(p['report_path']) if p['report_path'] else None
        self.frame_id = ''
        self.counts = {'skeletons': 0, 'forecasts': 0, 'actions': 0, 'bad_forecasts': 0}
        self.actions = {}   # body_id -> [label, confidence, count]
        self.history = []   # [seconds since start, body, model, errors per horizon]
        self.start_s = time.monotonic()
        self.error_pub = self.create_publisher(ForecastError, '~/error', 10)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(Skeleton, p['skeleton_topic'], self.on_skeleton, INPUT_QOS)
        self.create_subscription(MotionForecast, p['forecast_topic'], self.on_forecast,
                                 INPUT_QOS)
        self.create_subscription(ActionEstimate, p['action_topic'], self.on_action, INPUT_QOS)
        self.timer = self.create_timer(p['publish_period_s'], self.on_timer)

    def on_skeleton(self, msg: Skeleton):
        """Add an observed frame."""
        frame = conversions.skeleton_from_msg(msg)
        self.frame_id = frame.frame_id
        self.counts['skeletons'] += 1
        self.evaluator.add_frame(frame.body_id, frame.stamp_ns, frame.joint_names,
                                 frame.positions_m)

    def on_forecast(self, msg: MotionForecast):
        """Add a forecast to be scored."""
        try:
            data = conversions.forecast_from_msg(msg)
        except ValueError as e:
            self.counts['bad_forecasts'] += 1
            self.get_logger().warning(f'forecast ignored: {e}', throttle_duration_sec=5.0)
            return
        self.counts['forecasts'] += 1
        self.evaluator.add_forecast(data.body_id, data.model_name, data.stamp_ns,
                                    data.frame_period_ns, data.joint_names, data.positions_m)

    def on_action(self, msg: ActionEstimate):
        """Log an action label when it changes."""
        _, body_id, action = conversions.action_from_msg(msg)
        label, confidence = action.label, action.confidence
        self.counts['actions'] += 1
        entry = self.actions.setdefault(body_id, ['', 0.0, 0])
        if label != entry[0]:
            self.get_logger().info(f'action body {body_id}: {label} ({confidence:.2f})')
        entry[:] = [label, confidence, entry[2] + 1]

    def on_timer(self):
        """Publish, log and report the running errors."""
        if not self.context.ok():   # shutting down (SIGTERM) while the timer fired
            return
        now_ns = self.get_clock().now().nanoseconds
        statuses = [self._publish_errors(now_ns, body_id, model)
                    for body_id in self.evaluator.bodies()
                    for model in self.evaluator.models(body_id)]
        if statuses:
            self.diagnostics_pub.publish(conversions.diagnostics_to_msg(now_ns, statuses))
        self.write_report()

    def _publish_errors(self, now_ns: int, body_id: str, model: str):
        """Publish and log one body's errors (model and baseline); return its diagnostics."""
        s = self.evaluator.summary(body_id, model)
        for name, errors, global_mm in (
                (model, s.mean_error_mm, s.global_error_mm),
                (BASELINE_NAME, s.baseline_error_mm, s.global_baseline_mm)):
            self.error_pub.publish(conversions.forecast_error_to_msg(
                now_ns, self.frame_id, body_id, name, s.horizons_ms, errors, s.counts,
                global_mm))
        self.history.append([round(time.monotonic() - self.start_s, 3), body_id, model,
                             _floats(s.mean_error_mm)])
        table = ' '.join(_mm(e) for e in s.mean_error_mm)
        baseline = ' '.join(_mm(e) for e in s.baseline_error_mm)
        glob = ' '.join(_mm(e) for e in s.global_error_mm)
        self.get_logger().info(
            f'error body {body_id} {model} mm at {_horizons(s.horizons_ms)} ms: '
            f'{table} | {BASELINE_NAME}: {baseline} | global_mm: {glob} '
            f'| n={int(s.counts.min())}')
        values = {f'{name} {h:.0f} ms (mm)': _mm(e)
                  for name, errors in ((model, s.mean_error_mm),
                                       (BASELINE_NAME, s.baseline_error_mm))
                  for h, e in zip(s.horizons_ms, errors)}
        values.update({f'{name} global {h:.0f} ms (mm)': _mm(e)
                       for name, errors in ((model, s.global_error_mm),
                                            (BASELINE_NAME, s.global_baseline_mm))
                       for h, e in zip(s.horizons_ms, errors)})
        values.update(forecasts=str(s.forecasts), scored=str(s.completed),
                      dropped=str(s.dropped), resets=str(s.resets))
        return conversions.diagnostic_status(
            f'motionte_evaluator: body {body_id}', 'OK',
            f'{model} {s.horizons_ms[-1]:.0f} ms: {_mm(s.mean_error_mm[-1])} mm', values)

    def report(self) -> dict:
        """Return the evaluation so far as plain JSON types."""
        bodies = {}
        for body_id in self.evaluator.bodies():
            for model in self.evaluator.models(body_id):
                s = self.evaluator.summary(body_id, model)
                bodies.setdefault(body_id, {})[model] = {
                    'horizons_ms': list(s.horizons_ms), 'mean_error_mm': _floats(s.mean_error_mm),
                    'counts': s.counts.tolist(), 'baseline_error_mm': _floats(s.baseline_error_mm),
                    'global_error_mm': _floats(s.global_error_mm),
                    'global_baseline_mm': _floats(s.global_baseline_mm),
                    'frame_error_mm': _floats(s.frame_error_mm),
                    'frame_baseline_mm': _floats(s.frame_baseline_mm),
                    'frame_counts': s.frame_counts.tolist(), 'frame_period_ns': s.frame_period_ns,
                    'forecasts': s.forecasts, 'completed': s.completed, 'dropped': s.dropped,
                    'resets': s.resets}
        matched = {
            body_id: {'stamp_ns': m.stamp_ns, 'frame_period_ns': m.frame_period_ns,
                      'forecast_m': np.round(m.forecast_m, 5).tolist(),
                      'truth_m': np.round(m.truth_m, 5).tolist(),
                      'observed_m': np.round(m.observed_m, 5).tolist()}
            for body_id, m in self.evaluator.last_matched.items()}
        return {'counts': dict(self.counts), 'bodies': bodies, 'actions': self.actions,
                'history': self.history, 'last_matched': matched}

    def write_report(self):
        """Write the report atomically (a reader never sees half a file)."""
        if self.report_path is None:
            return
        self.report_path.parent.mkdir(parents=True, exist_ok=True)
        partial = self.report_path.with_suffix('.partial')
        partial.write_text(json.dumps(self.report()))
        os.replace(partial, self.report_path)


def _floats(values) -> list:
    """Return floats for JSON, None for NaN."""
    return [None if not math.isfinite(v) else round(float(v), 3) for v in values]


def _mm(value) -> str:
    return '   -  ' if not math.isfinite(value) else f'{value:6.1f}'


def _horizons(horizons_ms) -> str:
    return '/'.join(f'{h:.0f}' for h in horizons_ms)


def main(args=None) -> int:
    """Run the evaluator node until SIGINT or SIGTERM; write the final report."""
    return run_node(EvaluatorNode, 'motionte_evaluator', (ValueError,), args,
                    on_exit=lambda node: node.write_report())


if __name__ == '__main__':
    sys.exit(main())
