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
The predictor node: skeleton topics in; forecasts, features, actions, markers out.

All logic lives in motionte_ros.predictor (pure); this node only wires topics,
parameters and timers to it.  A body's forecast is computed right in the
input callback when the body is due (lowest input-to-forecast latency); a
timer at predict_rate_hz forgets stale bodies, and with infer_on_input off it
runs the inference for every body with new data, batched.  Parameters:
config/predict.yaml; see docs/predictor.md.
"""

from collections import Counter, deque
from pathlib import Path
import sys
import time
from typing import Dict, Tuple

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from motionte_ros import checkpoint, cpu, paths, skeleton, trackers
from motionte_ros.memory import process_memory_mb
from motionte_ros.metrics import horizon_frame
from motionte_ros.msg import ActionEstimate, MotionFeatures, MotionForecast, Skeleton
from motionte_ros.predictor import (ACCEPTED, BodyOutput, Predictor, PredictorConfig,
                                    RESET_REASONS)
from motionte_ros.ros import conversions as conv
from motionte_ros.ros.spin import run_node
import numpy as np
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile, QoSReliabilityPolicy
from visualization_msgs.msg import MarkerArray

INPUT_TYPES = ('skeleton', 'kinect_markers', 'pose_array')
QOS_CHOICES = ('sensor_data', 'reliable', 'best_effort')
WARN_PERIOD_S = 5.0  # at most one warning per drop reason in this period
MAX_DRAIN = 64       # input messages handled in one callback, then the executor's turn

# name -> (default, description, changeable while running)
PARAMETERS = {
    'model_path': ('', 'checkpoint file (.pt); empty: the shipped model in '
                   'share/motionte_ros/models, else the source tree models/', False),
    'input_topic': ('skeletons', 'topic of the observed bodies', False),
    'input_type': ('skeleton', 'message type of input_topic: skeleton (motionte_ros/Skeleton)'
                   ', kinect_markers (Azure Kinect MarkerArray) or pose_array', False),
    'joint_mapping': ('standard', 'tracker preset (standard, azure_kinect, zed_body_34, '
                      'zed_body_38, mediapipe_33) or 24 comma-separated tracker joint names '
                      'in standard-joint order (a+b averages, empty = missing)', False),
    'pose_array_joint_order': ('', 'joint names of the PoseArray poses, comma-separated, or '
                               'a preset name; empty: the joint_mapping preset order', False),
    'pose_array_body_id': ('0', 'body_id given to PoseArray input', False),
    'predict_rate_hz': (60.0, 'forecasts per second per body at most', False),
    'infer_on_input': (True, 'forecast in the input callback when a body is due (low '
                       'latency); false: in the timer, batched across bodies', False),
    'marker_horizons_ms': ([200.0, 500.0, 1000.0], 'forecast horizons drawn as markers', True),
    'markers_rate_hz': (15.0, 'marker updates per second per body, drawn while ~/markers has '
                        'a subscriber; 0 = no markers', True),
    'feature_layer': ('bottleneck', "layer published on ~/features ('lower', 'bottleneck', "
                      "'upper', ...); empty: none", False),
    'classify': (True, 'publish action estimates on ~/action (needs a classifier)', False),
    'smooth_labels': (True, 'publish the label of the forward filter over time (a switching '
                      'prior); false: of each window alone', False),
    'uncertainty_samples': (0, 'Monte-Carlo dropout passes for the forecast std; 0 = off',
                            False),
    'max_bodies': (10, 'bodies tracked at once; the least recently seen is evicted', False),
    'stale_timeout_s': (1.0, 'a body without data for this long is forgotten', False),
    'max_gap_s': (0.5, 'a longer gap between two frames of a body resets its buffer', False),
    'warmup': ('pad', "before a full window: 'pad' with the first frame or 'wait'", False),
    'extrapolate_root': (False, 'move the root on at its last velocity in forecasts', False),
    'input_qos': ('sensor_data', 'input QoS: sensor_data (best effort), reliable or '
                  'best_effort', False),
    'output_qos': ('reliable', 'output QoS: reliable, best_effort or sensor_data', False),
    'qos_depth': (100, 'history depth of the input and output queues: messages beyond it '
                  'are lost unseen when inference falls behind, so keep it above the '
                  'frames that arrive during one slow inference', False),
    'num_threads': (1, 'torch CPU threads for inference', False),
    'release_gpu_libraries': (True, 'page out the CUDA libraries of a CUDA build of torch, '
                              'which this CPU node never runs (~300 MB of resident memory)',
                              False),
}


def default_model_path() -> Path:
    """Return the shipped model: share/motionte_ros/models/*.pt, else the source models/."""
    found = paths.shipped_model()
    if found is None:
        raise checkpoint.CheckpointError(
            ' or '.join(str(d / 'models') for d in paths.share_dirs()),
            'no shipped model (*.pt) found; set the model_path parameter')
    return found


def _names_of(spec: str):
    """Return a preset name, or the comma-separated entries of an explicit list."""
    spec = spec.strip()
    return spec if ',' not in spec else [e.strip() for e in spec.split(',')]


def _mapping_spec(spec: str) -> tuple:
    """Return PredictorConfig.joint_mapping for a joint_mapping parameter value."""
    names = _names_of(spec)
    return (names,) if isinstance(names, str) else tuple(names)


def validate_parameter(name: str, value) -> str:
    """Return why `value` is not acceptable for parameter `name` ('' if it is)."""
    positive = ('predict_rate_hz', 'stale_timeout_s', 'max_gap_s', 'max_bodies',
                'num_threads', 'qos_depth')
    if name in positive and not value > 0:
        return f'{name} must be > 0, got {value}'
    if name == 'input_type' and value not in INPUT_TYPES:
        return f'input_type must be one of {INPUT_TYPES}, got {value!r}'
    if name in ('input_qos', 'output_qos') and value not in QOS_CHOICES:
        return f'{name} must be one of {QOS_CHOICES}, got {value!r}'
    if name == 'warmup' and value not in ('pad', 'wait'):
        return f"warmup must be 'pad' or 'wait', got {value!r}"
    if name == 'uncertainty_samples' and (value < 0 or value == 1):
        return 'uncertainty_samples must be 0 (off) or >= 2'
    if name == 'markers_rate_hz' and value < 0:
        return 'markers_rate_hz must be >= 0'
    if name == 'marker_horizons_ms' and (len(value) == 0 or min(value) <= 0):
        return 'marker_horizons_ms must be a non-empty list of positive horizons'
    if name == 'joint_mapping':
        try:
            trackers.mapping_for(_names_of(value))
        except ValueError as e:
            return str(e)
    if name == 'input_topic' and not value:
        return 'input_topic must not be empty'
    return ''


def _qos(choice: str, depth: int) -> QoSProfile:
    if choice == 'sensor_data':
        return QoSProfile(depth=depth, reliability=qos_profile_sensor_data.reliability,
                          durability=qos_profile_sensor_data.durability,
                          history=qos_profile_sensor_data.history)
    reliability = (QoSReliabilityPolicy.RELIABLE if choice == 'reliable'
                   else QoSReliabilityPolicy.BEST_EFFORT)
    return QoSProfile(depth=depth, reliability=reliability)


class PredictorNode(Node):
    """Forecast every tracked body's motion with a temporal encoder."""

    def __init__(self, **kwargs):
        """Declare parameters, load the model and wire topics; raise if the model is unusable."""
        super().__init__('motion_predictor', **kwargs)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        for name, (default, description, dynamic) in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(
                description=description, read_only=not dynamic))
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        cpu.use_cpu(int(p['num_threads']))
        path = Path(p['model_path']) if p['model_path'] else default_model_path()
        self.checkpoint = checkpoint.load(path)
        layers = (p['feature_layer'],) if p['feature_layer'] else ()
        if p['classify'] and self.checkpoint.classifier is None:
            self.get_logger().warning(f'{path} has no action classifier: ~/action is off')
            p['classify'] = False
        self.predictor = Predictor(self.checkpoint, PredictorConfig(
            max_bodies=p['max_bodies'], stale_timeout_s=p['stale_timeout_s'],
            max_gap_s=p['max_gap_s'], warmup=p['warmup'],
            forecast_interval_s=1.0 / p['predict_rate_hz'] if p['infer_on_input'] else 0.0,
            extrapolate_root=p['extrapolate_root'], feature_layers=layers,
            classify=p['classify'], smooth_labels=p['smooth_labels'],
            uncertainty_samples=p['uncertainty_samples'],
            joint_mapping=_mapping_spec(p['joint_mapping'])))
        self._params = p
        self._pose_names = (self._pose_array_names(p) if p['input_type'] == 'pose_array'
                            else ())
        out_qos = _qos(p['output_qos'], p['qos_depth'])
        self._forecast_pub = self.create_publisher(MotionForecast, '~/forecast', out_qos)
        self._features_pub = self.create_publisher(MotionFeatures, '~/features', out_qos)
        self._action_pub = self.create_publisher(ActionEstimate, '~/action', out_qos)
        self._markers_pub = self.create_publisher(MarkerArray, '~/markers', out_qos)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # Skeleton input arrives serialized and is read straight into arrays
        # (conv.skeleton_from_serialized: about 6 us, against 50-85 us through
        # rclpy's message objects); the other types are deserialized by rclpy.
        self._raw_input = p['input_type'] == 'skeleton'
        msg_type, self._to_frames = {
            'skeleton': (Skeleton, lambda data: (conv.skeleton_from_serialized(data),)),
            'kinect_markers': (MarkerArray, lambda msg: conv.kinect_markers_to_frames(
                msg, trackers.TRACKER_JOINT_NAMES['azure_kinect'])),
            'pose_array': (PoseArray, lambda msg: (conv.pose_array_to_frame(
                msg, self._pose_names, p['pose_array_body_id']),)),
        }[p['input_type']]
        self._input_sub = self.create_subscription(msg_type, p['input_topic'], self._on_input,
                                                   _qos(p['input_qos'], p['qos_depth']),
                                                   raw=self._raw_input)
        self.create_timer(1.0 / p['predict_rate_hz'], self._on_timer)
        self.create_timer(1.0, self._publish_diagnostics)
        self._arrival_ns: Dict[str, int] = {}     # body -> monotonic arrival of its newest frame
        self._marker_ns: Dict[str, int] = {}      # body -> monotonic time of its last markers
        self._markers_of: Dict[str, Tuple[str, int]] = {}  # body -> (frame_id, marker count)
        self._markers_due: Dict[str, BodyOutput] = {}  # body -> newest output not yet drawn
        self._latency_ms = deque(maxlen=1000)
        self._inference_ms = deque(maxlen=1000)
        self._warned_ns: Dict[str, int] = {}
        self._warn_counts: Dict[str, int] = {}
        self._node_drops: Counter = Counter()  # messages dropped before the predictor
        released_mb = cpu.release_gpu_library_pages() if p['release_gpu_libraries'] else 0.0
        self.get_logger().info(
            f'{self.checkpoint.model_name} from {path}: {p["input_type"]} on '
            f'{p["input_topic"]}, {self.predictor.input_frames} -> '
            f'{self.predictor.output_frames} frames at {self.predictor.fps:g} Hz; '
            f'resident memory {process_memory_mb()["rss_mb"]:.0f} MB ({released_mb:.0f} MB of GPU '
            'libraries paged out)')

    def _pose_array_names(self, p):
        spec = _names_of(p['pose_array_joint_order'] or p['joint_mapping'])
        if isinstance(spec, str):
            if spec not in trackers.TRACKER_JOINT_NAMES:
                raise ValueError(f'pose_array_joint_order: unknown preset {spec!r}')
            return trackers.TRACKER_JOINT_NAMES[spec]
        if not p['pose_array_joint_order']:
            raise ValueError('pose_array input with an explicit joint_mapping needs '
                             'pose_array_joint_order (the joint name of each pose)')
        return tuple(spec)

    def _on_set_parameters(self, params) -> SetParametersResult:
        for param in params:
            reason = validate_parameter(param.name, param.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        if hasattr(self, '_params'):
            self._params.update({param.name: param.value for param in params})
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------- input

    def _on_input(self, msg):
        """
        Ingest `msg` and every input message queued behind it; forecast the bodies due.

        Frames of several bodies that arrive together (a tracker publishes all
        bodies of a camera frame at once) share one batched forward pass.  When
        more messages arrived during that pass they are forecast next, and the
        features and actions of all of them follow the last forecast (markers:
        the timer).
        """
        self._handle_input([msg] + self._take_queued(MAX_DRAIN - 1))

    def _handle_input(self, msgs: list):
        """Forecast the bodies of `msgs` and of what queues up meanwhile; then side outputs."""
        published = []
        taken = len(msgs)
        while msgs:
            arrival_ns = time.perf_counter_ns()
            touched = []
            for queued in msgs:
                for frame in self._frames_of(queued):
                    if self._ingest(frame, arrival_ns):
                        touched.append(frame.body_id)
            if touched and self._params['infer_on_input']:
                outputs = self.predictor.step(self._now_ns(), touched)
                self._publish_forecasts(outputs)
                published.extend(outputs)
            msgs = self._take_queued(MAX_DRAIN - taken)
            taken += len(msgs)
        self._publish_side_outputs(published)

    def _frames_of(self, msg) -> tuple:
        """Return the frames of one input message; () and a counted drop if it is malformed."""
        try:
            return self._to_frames(msg)
        except ValueError as e:
            self._node_drops['malformed'] += 1
            self._warn('malformed', '', detail=str(e))
            return ()

    def _take_queued(self, limit: int) -> list:
        """Return up to `limit` input messages already queued, taken as rclpy's executor does."""
        msgs = []
        handle = self._input_sub.handle
        while len(msgs) < limit:
            with handle:
                taken = handle.take_message(self._input_sub.msg_type, self._raw_input)
            if taken is None:
                break
            msgs.append(taken[0])
        return msgs

    def _ingest(self, frame: conv.SkeletonFrame, arrival_ns: int) -> bool:
        verdict = self.predictor.add_frame(
            frame.body_id, frame.stamp_ns, frame.frame_id, frame.joint_names,
            frame.positions_m, frame.confidence, now_ns=self._now_ns())
        if verdict != ACCEPTED:
            self._warn(verdict, frame.body_id)
            if verdict not in RESET_REASONS:
                return False
        self._arrival_ns[frame.body_id] = arrival_ns
        return True

    def _warn(self, reason: str, body_id: str, detail: str = ''):
        now = time.monotonic_ns()
        self._warn_counts[reason] = self._warn_counts.get(reason, 0) + 1
        if now - self._warned_ns.get(reason, -10 ** 18) > WARN_PERIOD_S * 1e9:
            what = f'input frame of body {body_id[:64]!r}' if body_id else 'input message'
            self.get_logger().warning(
                f'{what}: {reason}{" (" + detail[:200] + ")" if detail else ""} '
                f'({self._warn_counts[reason]} since the last warning)')
            self._warned_ns[reason] = now
            self._warn_counts[reason] = 0

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    # ------------------------------------------------------------- output

    def _on_timer(self):
        if not self._params['infer_on_input']:
            outputs = self.predictor.step(self._now_ns())
            self._publish_forecasts(outputs)
            self._publish_side_outputs(outputs)
        # Markers are drawn here, off the input path (about 0.3 ms a body), only
        # while someone subscribes to them, and input that queues up meanwhile
        # is forecast first, between two bodies' markers.
        due, self._markers_due = self._markers_due, {}
        if self._markers_pub.get_subscription_count() > 0:
            for out in due.values():
                queued = self._take_queued(MAX_DRAIN)
                if queued:
                    self._handle_input(queued)
                self._publish_markers(out)
        for body_id in self.predictor.forget_stale(self._now_ns()):
            self._arrival_ns.pop(body_id, None)
            self._marker_ns.pop(body_id, None)
            self._delete_markers(body_id, self._now_ns())

    def _publish_forecasts(self, outputs):
        """Publish the forecasts: the latency-critical output, before anything else."""
        if not outputs:
            return
        self._inference_ms.append(self.predictor.last_inference_s * 1e3)
        names = skeleton.JOINT_NAMES
        for out in outputs:
            self._forecast_pub.publish(conv.forecast_to_msg(conv.ForecastData(
                stamp_ns=out.stamp_ns, frame_id=out.frame_id, body_id=out.body_id,
                model_name=self.predictor.model_name, joint_names=names,
                frame_period_ns=out.frame_period_ns, positions_m=out.forecast_m,
                uncertainty_m=out.uncertainty_m)))
            arrival = self._arrival_ns.get(out.body_id)
            if arrival is not None:
                self._latency_ms.append((time.perf_counter_ns() - arrival) / 1e6)

    def _publish_side_outputs(self, outputs):
        """Publish features and actions; leave markers to the timer (not latency-critical)."""
        for out in outputs:
            for layer, values in out.features.items():
                self._features_pub.publish(conv.features_to_msg(
                    out.stamp_ns, out.frame_id, out.body_id, layer, values))
            if out.action is not None:
                self._action_pub.publish(conv.action_to_msg(
                    out.stamp_ns, out.frame_id, out.body_id, out.action))
            self._markers_due[out.body_id] = out

    def _publish_markers(self, out):
        rate = self._params['markers_rate_hz']
        now = time.monotonic_ns()
        if rate <= 0 or now - self._marker_ns.get(out.body_id, -10 ** 18) < 1e9 / rate:
            return
        self._marker_ns[out.body_id] = now
        k = [min(horizon_frame(h, self.predictor.fps), self.predictor.output_frames) - 1
             for h in sorted(self._params['marker_horizons_ms'])]
        previous = self._markers_of.get(out.body_id)
        if previous is not None and (previous[0] != out.frame_id or previous[1] > 1 + len(k)):
            self._delete_markers(out.body_id, out.stamp_ns)
        self._markers_of[out.body_id] = (out.frame_id, 1 + len(k))
        self._markers_pub.publish(conv.body_markers(
            out.stamp_ns, out.frame_id, out.body_id, out.observed_m,
            [out.forecast_m[i] for i in k]))

    def _delete_markers(self, body_id: str, stamp_ns: int):
        previous = self._markers_of.pop(body_id, None)
        if previous is not None:
            self._markers_pub.publish(conv.delete_body_markers(stamp_ns, previous[0], body_id,
                                                               previous[1]))

    def _publish_diagnostics(self):
        counts = self.predictor.counters()
        counts.update({'drop/' + k: v for k, v in self._node_drops.items()})
        memory = process_memory_mb()
        drops = {k: v for k, v in counts.items() if k.startswith('drop/')}
        resets = {k: v for k, v in counts.items() if k.startswith('reset_')}

        def percentile(values, q) -> str:
            return f'{np.percentile(values, q):.3f}' if values else 'nan'
        values = {
            'bodies_tracked': len(self.predictor.body_ids()),
            'frames_accepted': counts.get('accepted', 0),
            'forecasts': counts.get('forecasts', 0),
            'batches': counts.get('batches', 0),  # forward passes: forecasts / batches per pass
            'inference_ms_p50': percentile(self._inference_ms, 50),
            'inference_ms_p99': percentile(self._inference_ms, 99),
            'input_to_publish_ms_p50': percentile(self._latency_ms, 50),
            'input_to_publish_ms_p99': percentile(self._latency_ms, 99),
            'bodies_evicted': counts.get('evicted', 0),
            'bodies_stale': counts.get('stale', 0),
            'rss_mb': f'{memory["rss_mb"]:.0f}',
            'peak_rss_mb': f'{memory["peak_rss_mb"]:.0f}',
            **drops, **resets,
        }
        level = 'WARN' if drops else 'OK'
        message = (f'{sum(drops.values())} frames dropped' if drops
                   else f'{values["bodies_tracked"]} bodies tracked')
        status = conv.diagnostic_status(f'{self.get_name()}: predictor', level, message,
                                        values)
        self._diag_pub.publish(conv.diagnostics_to_msg(self._now_ns(), [status]))


def main(args=None) -> int:
    """Run the predictor node until SIGINT or SIGTERM (exit 0); exit 1 if it cannot start."""
    return run_node(PredictorNode, 'motion_predictor',
                    (checkpoint.CheckpointError, ValueError, ParameterException), args)


if __name__ == '__main__':
    sys.exit(main())
