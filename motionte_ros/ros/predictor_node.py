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

All logic lives in motionte_ros.online.predictor (pure); this node only wires topics,
parameters and timers to it.  A body's forecast is computed right in the
input callback when the body is due (lowest input-to-forecast latency); a
timer at predict_rate_hz forgets stale bodies, and with infer_on_input off it
runs the inference for every body with new data, batched.  Parameters:
config/predict.yaml; see docs/node.md.

A managed (lifecycle) node: configure validates the parameters and loads the
model, activate subscribes and starts inference, deactivate unsubscribes (no
inference, no CPU spent on input), cleanup frees the model, shutdown exits
the process with status 0.  A failed configure leaves the node unconfigured,
alive, with the error in its log and on /diagnostics.  With `autostart`
(default) the node configures and activates itself at start-up.
"""

from collections import Counter, deque
import dataclasses
from pathlib import Path
import sys
import threading
import time
from typing import Dict, Tuple

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from motionte_ros import cpu, paths
from motionte_ros.body import skeleton
from motionte_ros.memory import process_memory_mb
from motionte_ros.metrics import horizon_frame
from motionte_ros.models import checkpoint
from motionte_ros.msg import ActionEstimate, MotionFeatures, MotionForecast, Skeleton
from motionte_ros.online import diagnostics, trackers
from motionte_ros.online.blend import BlendConfig
from motionte_ros.online.frames import RigidTransform, StaticTransform, UpAxisMonitor
from motionte_ros.online.predictor import (ACCEPTED, BodyOutput, Predictor, PredictorConfig,
                                           RESET_REASONS)
from motionte_ros.online.predictor_parameters import (mapping_spec, names_of, PARAMETERS,
                                                      ParameterSpec, validate_parameter)
from motionte_ros.online.transform_queue import (NO_TRANSFORM, TransformQueue,
                                                 TransformQueueConfig)
from motionte_ros.ros import conversions as conv
from motionte_ros.ros.parameter_services import ParameterServices
from motionte_ros.ros.spin import request_stop, run_node
import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterValueException, InvalidTopicNameException
from rclpy.exceptions import ParameterException
from rclpy.lifecycle import Node as LifecycleNode, TransitionCallbackReturn
from rclpy.qos import qos_profile_sensor_data, QoSProfile, QoSReliabilityPolicy
from rclpy.validate_topic_name import validate_topic_name
from visualization_msgs.msg import MarkerArray

WARN_PERIOD_S = 5.0  # at most one warning per drop reason in this period
EXIT_DELAY_S = 0.2   # after the shutdown transition: time to answer change_state, then exit
MAX_DRAIN = 64       # input messages handled in one callback, then the executor's turn
MAX_STALE_LOGGED = 5  # stale bodies named in the log per timer tick; the rest counted
CLOCK_TIMEOUT_S = 2.0  # use_sim_time: no /clock for this long is a WARN on /diagnostics
# The node's own outputs, never its input.
OUTPUT_TOPICS = ('~/forecast', '~/features', '~/action', '~/markers', '/diagnostics',
                 '/rosout', '/parameter_events')


def default_model_path(joint_mapping: str = 'standard') -> Path:
    """
    Return the shipped model for the input: share/motionte_ros/models, else the source's.

    A camera tracker's joint_mapping (any but 'standard') takes the tracker model
    (models/h_te_tracker.pt), 'standard' input the motion capture model.
    """
    found = paths.shipped_model(tracker=joint_mapping.strip() != 'standard')
    if found is None:
        raise checkpoint.CheckpointError(
            ' or '.join(str(d / 'models') for d in paths.share_dirs()),
            'no shipped model (*.pt) found; set the model_path parameter')
    return found


def parameter_descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """Return the descriptor of a parameter: its description, range and limits."""
    # Not read_only: a lifecycle node takes new start-up values while unconfigured
    # (the on-set callback refuses them while configured).
    descriptor = ParameterDescriptor(
        description=spec.description + ('' if spec.dynamic else ' (set while unconfigured)'),
        additional_constraints=spec.constraints())
    if spec.low is not None and isinstance(spec.default, int):
        descriptor.integer_range = [IntegerRange(from_value=int(spec.low),
                                                 to_value=int(spec.high), step=1)]
    elif spec.low is not None:  # a float, or each entry of a float list
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    return descriptor


def _health_config(p: dict) -> diagnostics.HealthConfig:
    """Return the diagnostics thresholds of node parameters `p`."""
    return diagnostics.HealthConfig(
        window_s=p['diagnostics_window_s'], stale_timeout_s=p['stale_timeout_s'],
        min_input_hz=p['input_rate_min_hz'], max_input_hz=p['input_rate_max_hz'],
        min_forecast_hz=p['forecast_rate_min_hz'], rate_tolerance=p['rate_tolerance'],
        max_stamp_delay_s=p['max_forecast_delay_s'])


def _type_name(msg_type) -> str:
    """Return a message class's graph name, e.g. 'motionte_ros/msg/Skeleton'."""
    return f'{msg_type.__module__.split(".")[0]}/msg/{msg_type.__name__}'


def _qos(choice: str, depth: int) -> QoSProfile:
    if choice == 'sensor_data':
        return QoSProfile(depth=depth, reliability=qos_profile_sensor_data.reliability,
                          durability=qos_profile_sensor_data.durability,
                          history=qos_profile_sensor_data.history)
    reliability = (QoSReliabilityPolicy.RELIABLE if choice == 'reliable'
                   else QoSReliabilityPolicy.BEST_EFFORT)
    return QoSProfile(depth=depth, reliability=reliability)


class PredictorNode(LifecycleNode):
    """Forecast every tracked body's motion with a temporal encoder."""

    def __init__(self, **kwargs):
        """Declare parameters and the diagnostics; with autostart, configure and activate."""
        # Parameter services on a thread of their own (ros/parameter_services.py): a huge
        # request never holds up the input callback.
        super().__init__('motion_predictor', start_parameter_services=False, **kwargs)
        self._lock = threading.RLock()  # parameter changes (that thread) vs transitions
        self.checkpoint = None
        self.predictor = None
        self._params = None
        self._input_sub = None
        self._predict_timer = None
        self._error = ''  # why the last transition failed, until one succeeds
        self._refusal = ''  # the on-set callback's last reason, for a start-up error
        self._startup_refusals: Dict[str, str] = {}  # name -> why its start-up value was refused
        self._warned_ns: Dict[str, int] = {}
        self._warn_counts: Dict[str, int] = {}
        self._clock_received_s = None  # use_sim_time: monotonic arrival of the last /clock
        self._clock_refused = 0
        self._guard_clock()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        for name, spec in PARAMETERS.items():
            self._refusal = ''
            try:
                self.declare_parameter(name, spec.default, parameter_descriptor(spec))
            except InvalidParameterValueException as e:  # its text repeats the whole value
                # The node stays up with the default; configure fails with the reason
                # until the parameter is set to an acceptable value.
                refusal = self._refusal or self._override_refusal(name) or str(e)[:300]
                self._parameter_overrides.pop(name, None)
                self.declare_parameter(name, spec.default, parameter_descriptor(spec))
                # After the default's declaration, whose on-set call clears a refusal.
                self._startup_refusals[name] = refusal
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # On steady time: /diagnostics goes on when simulated time stands still.
        self.create_timer(1.0, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._parameter_services = ParameterServices(self)
        if self.get_parameter('autostart').value:
            self.trigger_configure()
            if self.lifecycle_state() == 'inactive':
                self.trigger_activate()

    def lifecycle_state(self) -> str:
        """Return the label of the current lifecycle state ('unconfigured', 'active', ...)."""
        return self._state_machine.current_state[1]

    # --------------------------------------------------------- lifecycle

    def on_configure(self, state) -> TransitionCallbackReturn:
        """Validate the parameters and load the model; FAILURE (unconfigured) if unusable."""
        with self._lock:
            return self._configure_locked()

    def _configure_locked(self) -> TransitionCallbackReturn:
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        try:
            for name, value in p.items():
                reason = self._startup_refusals.get(name) or self._refusal_of(name, value)
                if reason:
                    raise ValueError(reason)
            self._configure(p)
        except (checkpoint.CheckpointError, ValueError) as e:
            return self._failed('configure', e)
        except Exception as e:  # noqa: B902 - a bug: logged, rclpy makes it ERROR -> on_error
            self._failed('configure', e)
            raise
        self._error = ''
        return TransitionCallbackReturn.SUCCESS

    def _configure(self, p: dict):
        """Load the model and make the predictor and the publishers from parameters `p`."""
        cpu.use_cpu(int(p['num_threads']))
        path = (Path(p['model_path']) if p['model_path']
                else default_model_path(p['joint_mapping']))
        self.checkpoint = checkpoint.load(path)
        layers = (p['feature_layer'],) if p['feature_layer'] else ()
        if p['classify'] and self.checkpoint.classifier is None:
            self.get_logger().warning(f'{path} has no action classifier: ~/action is off')
            p['classify'] = False
        self._pose_names = (self._pose_array_names(p) if p['input_type'] == 'pose_array'
                            else ())
        self.predictor = Predictor(self.checkpoint, PredictorConfig(
            max_bodies=p['max_bodies'], stale_timeout_s=p['stale_timeout_s'],
            max_gap_s=p['max_gap_s'], warmup=p['warmup'],
            forecast_interval_s=1.0 / p['predict_rate_hz'] if p['infer_on_input'] else 0.0,
            root_motion=p['root_motion'], feature_layers=layers,
            classify=p['classify'], smooth_labels=p['smooth_labels'],
            uncertainty_samples=p['uncertainty_samples'],
            adapt_uncertainty=p['adapt_uncertainty'], blend=p['blend'],
            expert_blend=BlendConfig(learning_rate=p['blend_learning_rate'],
                                     memory_s=p['blend_memory_s']),
            joint_mapping=mapping_spec(p['joint_mapping'])))
        if self.predictor.root_motion != p['root_motion']:
            self.get_logger().warning(f'{path} has no trajectory model (motionte trajectory): '
                                      f'root_motion {self.predictor.root_motion}')
        self._params = p
        self._transforms = self._transform_source(p)
        self._transform_queue = self._make_transform_queue(p)
        self._up_axis = UpAxisMonitor()
        self._health = diagnostics.PredictorHealth(_health_config(p), time.monotonic())
        out_qos = _qos(p['output_qos'], p['qos_depth'])
        self._forecast_pub = self.create_lifecycle_publisher(MotionForecast, '~/forecast',
                                                             out_qos)
        self._features_pub = self.create_lifecycle_publisher(MotionFeatures, '~/features',
                                                             out_qos)
        self._action_pub = self.create_lifecycle_publisher(ActionEstimate, '~/action', out_qos)
        self._markers_pub = self.create_lifecycle_publisher(MarkerArray, '~/markers', out_qos)
        # Skeleton input arrives serialized and is read straight into arrays
        # (conv.skeleton_from_serialized: about 6 us, against 50-85 us through
        # rclpy's message objects); the other types are deserialized by rclpy.
        self._raw_input = p['input_type'] == 'skeleton'
        self._msg_type, self._to_frames = {
            'skeleton': (Skeleton, lambda data: (conv.skeleton_from_serialized(
                data, self.predictor.config.max_joints),)),
            'kinect_markers': (MarkerArray, lambda msg: conv.kinect_markers_to_frames(
                msg, trackers.TRACKER_JOINT_NAMES['azure_kinect'])),
            'pose_array': (PoseArray, lambda msg: (conv.pose_array_to_frame(
                msg, self._pose_names, p['pose_array_body_id']),)),
        }[p['input_type']]
        self._input_type_name = _type_name(self._msg_type)
        self._arrival_ns: Dict[str, int] = {}     # body -> monotonic arrival of its newest frame
        self._marker_ns: Dict[str, int] = {}      # body -> monotonic time of its last markers
        self._markers_of: Dict[str, Tuple[str, int]] = {}  # body -> (frame_id, marker count)
        self._markers_due: Dict[str, BodyOutput] = {}  # body -> newest output not yet drawn
        self._latency_ms = deque(maxlen=1000)
        self._inference_ms = deque(maxlen=1000)
        self._warned_ns: Dict[str, int] = {}
        self._warn_counts: Dict[str, int] = {}
        self._node_drops: Counter = Counter()  # messages dropped before the predictor
        self._input_publishers = 0  # publishers of input_topic at the last /diagnostics
        released_mb = cpu.release_gpu_library_pages() if p['release_gpu_libraries'] else 0.0
        self.get_logger().info(
            f'{self.checkpoint.model_name} from {path}: {p["input_type"]} on '
            f'{p["input_topic"]}, {self.predictor.input_frames} -> '
            f'{self.predictor.output_frames} frames at {self.predictor.fps:g} Hz; '
            f'resident memory {process_memory_mb()["rss_mb"]:.0f} MB ({released_mb:.0f} MB of GPU '
            'libraries paged out)')

    def on_activate(self, state) -> TransitionCallbackReturn:
        """Subscribe to the input and start the timer: inference runs from now on."""
        p = self._params
        self._input_sub = self.create_subscription(self._msg_type, p['input_topic'],
                                                   self._on_input,
                                                   _qos(p['input_qos'], p['qos_depth']),
                                                   raw=self._raw_input)
        self._predict_timer = self.create_timer(1.0 / p['predict_rate_hz'], self._on_timer)
        self._health.activated(time.monotonic())
        self.get_logger().info(f'active: forecasting {p["input_topic"]}')
        return super().on_activate(state)

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        """Unsubscribe and stop the timer: no input is taken and nothing is inferred."""
        self._stop_inference()
        self.get_logger().info('inactive: input unsubscribed, no inference')
        return super().on_deactivate(state)

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        """Free the model and the publishers; parameters can be changed again."""
        self._release()
        self.get_logger().info('unconfigured: model freed')
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        """Release everything and end the process shortly after (status 0)."""
        self._release()
        self.get_logger().info('finalized: exiting')
        self.create_timer(EXIT_DELAY_S, request_stop)  # run_node's loop ends, then exit 0
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state) -> TransitionCallbackReturn:
        """After an unexpected error in a transition: release everything, go unconfigured."""
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def _failed(self, transition: str, error: BaseException) -> TransitionCallbackReturn:
        """Log why `transition` failed and keep it for /diagnostics; return FAILURE."""
        self._release()
        self._error = f'{transition} failed: {error}'
        self.get_logger().error(f'{self._error}; the node stays unconfigured (fix the '
                                'parameter, then configure again)')
        self._publish_diagnostics()
        return TransitionCallbackReturn.FAILURE

    def _stop_inference(self):
        if self._input_sub is not None:
            self.destroy_subscription(self._input_sub)
            self._input_sub = None
        if self._predict_timer is not None:
            self.destroy_timer(self._predict_timer)
            self._predict_timer = None
        queue = getattr(self, '_transform_queue', None)
        if queue is not None and queue.held():  # frames still waiting for tf: counted
            for _, reason in queue.clear():
                self._node_drops[reason] += 1

    def _release(self):
        """Stop inference, destroy the output publishers and drop the model (idempotent)."""
        with self._lock:
            self._release_locked()

    def _release_locked(self):
        self._stop_inference()
        for name in ('_forecast_pub', '_features_pub', '_action_pub', '_markers_pub'):
            pub = getattr(self, name, None)
            if pub is not None:
                self.destroy_lifecycle_publisher(pub)
                setattr(self, name, None)
        self.checkpoint = None
        self.predictor = None
        self._params = None
        transforms, self._transforms, self._transform_queue = (
            getattr(self, '_transforms', None), None, None)
        if transforms is not None:
            transforms.close()  # a tf2 listener's thread and node

    def destroy_node(self):
        """Stop the parameter services; release the model and the node's entities."""
        services = getattr(self, '_parameter_services', None)
        if services is not None:
            services.stop()
        self._release()
        super().destroy_node()

    def _pose_array_names(self, p):
        spec = names_of(p['pose_array_joint_order'] or p['joint_mapping'])
        if isinstance(spec, str):
            if spec not in trackers.TRACKER_JOINT_NAMES:
                raise ValueError(f'pose_array_joint_order: unknown preset {spec!r}')
            return trackers.TRACKER_JOINT_NAMES[spec]
        if not p['pose_array_joint_order']:
            raise ValueError('pose_array input with an explicit joint_mapping needs '
                             'pose_array_joint_order (the joint name of each pose)')
        return tuple(spec)

    def _override_refusal(self, name: str) -> str:
        """Return why the start-up value of `name` was refused by its descriptor's range."""
        override = self._parameter_overrides.get(name)  # rclpy's: command line and files
        return '' if override is None else validate_parameter(name, override.value)

    def _guard_clock(self):
        """
        Keep a /clock message rclpy cannot take (a negative sec) from ending the process.

        rclpy's time source subscribes to /clock at start-up with use_sim_time;
        its callback raised on a negative time, out of the executor (exit 1).
        The same callback now runs guarded: such a message is refused, counted
        and logged, and the arrival of every good one is kept for /diagnostics.
        """
        for sub in self.subscriptions:
            if sub.topic_name == '/clock':
                sub.callback = self._guarded_clock_callback(sub.callback)

    def _guarded_clock_callback(self, callback):
        def guarded(msg):
            try:
                callback(msg)
            except (ValueError, OverflowError) as e:
                self._clock_refused += 1
                self._warn('bad_clock', '', detail=(
                    f'a /clock message of {msg.clock.sec} s {msg.clock.nanosec} ns refused '
                    f'({str(e)[:100]}); the node keeps its last time'))
                return
            self._clock_received_s = time.monotonic()
        return guarded

    def _refusal_of(self, name: str, value) -> str:
        """Return why `value` is not acceptable for `name` ('' if it is): limits and names."""
        reason = validate_parameter(name, value)
        if reason or name != 'input_topic':
            return reason
        return self._topic_refusal(value)

    def _topic_refusal(self, topic: str) -> str:
        """Return why `topic` cannot be the input topic ('' if it can): rclpy's name rules."""
        if '\0' in topic:  # rcl would read only the part before it
            return f'input_topic {topic[:64]!r} holds a NUL character'
        try:
            validate_topic_name(topic)
            resolved = self.resolve_topic_name(topic)
        except (InvalidTopicNameException, RuntimeError, ValueError) as e:
            first = str(e).strip().splitlines()[0].rstrip(':') if str(e).strip() else ''
            return f'input_topic {topic[:64]!r} is not a valid topic name ({first[:160]})'
        own = [t for t in OUTPUT_TOPICS if self.resolve_topic_name(t) == resolved]
        if own:
            return (f'input_topic {topic[:64]!r} is {resolved}, an output of this node '
                    f'({own[0]}); set the topic the tracker publishes on')
        return ''

    def _on_set_parameters(self, params) -> SetParametersResult:
        with self._lock:
            return self._on_set_parameters_locked(params)

    def _on_set_parameters_locked(self, params) -> SetParametersResult:
        for param in params:
            if param.name == 'use_sim_time':  # rclpy's time source subscribed (or not) already
                return SetParametersResult(successful=False, reason=(
                    'use_sim_time is a start-up choice (command line, params file or '
                    'launch file); it cannot change at run time'))
            if (param.name in PARAMETERS and not PARAMETERS[param.name].dynamic
                    and self._params is not None):
                return SetParametersResult(successful=False, reason=(
                    f'{param.name} can be set only while the node is unconfigured '
                    '(deactivate and cleanup first, then configure again)'))
            reason = self._refusal_of(param.name, param.value)
            if reason:
                self._refusal = reason
                return SetParametersResult(successful=False, reason=reason)
        for param in params:
            self._startup_refusals.pop(param.name, None)  # an acceptable value replaces it
        if self._params is not None:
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
        # Not after a deactivate (a message taken just before it), nor once the
        # context is shutting down (what it would publish could not go out).
        if self._input_sub is not None and self.context.ok():
            self._handle_input([msg] + self._take_queued(MAX_DRAIN - 1))

    def _handle_input(self, msgs: list):
        """Forecast the bodies of `msgs` and of what queues up meanwhile; then side outputs."""
        published = []
        taken = len(msgs)
        while msgs:
            arrival_ns = time.perf_counter_ns()
            self._health.input_message(time.monotonic())
            frames = [(frame, arrival_ns) for queued in msgs
                      for frame in self._frames_of(queued)]
            touched = self._ingest_all(self._to_fixed_frame(frames))
            if touched and self._params['infer_on_input']:
                self._publish_forecasts(self.predictor.forecast(self._now_ns(), touched))
                published.extend(self.predictor.finish())  # features and labels
            msgs = self._take_queued(MAX_DRAIN - taken)
            taken += len(msgs)
        self.predictor.score_observations()  # the blend's scoring, after publishing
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

    def _ingest_all(self, frames: list) -> list:
        """Ingest (frame, arrival_ns) pairs; return the ids of the bodies that took one."""
        return [frame.body_id for frame, arrival_ns in frames if self._ingest(frame, arrival_ns)]

    def _ingest(self, frame: conv.SkeletonFrame, arrival_ns: int) -> bool:
        evicted = self.predictor.counts['evicted']
        verdict = self.predictor.add_frame(
            frame.body_id, frame.stamp_ns, frame.frame_id, frame.joint_names,
            frame.positions_m, frame.confidence, now_ns=self._now_ns())
        if self.predictor.counts['evicted'] != evicted:
            self._warn('evicted', frame.body_id)
        if verdict != ACCEPTED:
            self._warn(verdict, frame.body_id)
            if verdict not in RESET_REASONS:
                return False
            self._health.body_reset(frame.body_id, verdict, time.monotonic())
        self._arrival_ns[frame.body_id] = arrival_ns
        self._health.frame_accepted(frame.body_id, time.monotonic())
        return True

    # ------------------------------------------------------------- frames

    def _transform_source(self, p: dict):
        """Return the source of transforms into fixed_frame (None: no fixed_frame)."""
        if not p['fixed_frame']:
            return None
        if not p['static_transform_child']:
            from motionte_ros.ros.tf2_source import Tf2Source
            return Tf2Source(self)
        parent = p['static_transform_parent'] or p['fixed_frame']
        if parent != p['fixed_frame']:
            raise ValueError(f'static_transform_parent {parent!r} must be empty or equal '
                             f'fixed_frame {p["fixed_frame"]!r}')
        try:
            return StaticTransform(RigidTransform.from_xyzw(
                parent, p['static_transform_child'], p['static_transform_translation_m'],
                p['static_transform_rotation_xyzw']))
        except ValueError as e:
            raise ValueError(f'static_transform_*: {e}') from None

    def _make_transform_queue(self, p: dict):
        """Return the queue of frames waiting for tf (None: no fixed_frame)."""
        if self._transforms is None:
            return None
        # A static transform never appears later: a frame it cannot map is dropped at once.
        wait_s = 0.0 if p['static_transform_child'] else p['transform_timeout_s']
        return TransformQueue(TransformQueueConfig(max_wait_s=wait_s), self._transformed,
                              lambda frame: frame.body_id)

    def _transformed(self, frame: conv.SkeletonFrame):
        """Return `frame` in fixed_frame at its stamp if the transform is there now, else None."""
        fixed = self._params['fixed_frame']
        if frame.frame_id == fixed:
            return frame
        transform = self._transforms.lookup(fixed, frame.frame_id, frame.stamp_ns)
        if transform is None:
            return None
        return dataclasses.replace(frame, frame_id=fixed,
                                   positions_m=transform.apply(frame.positions_m))

    def _to_fixed_frame(self, frames: list) -> list:
        """
        Return (frame, arrival_ns) pairs in fixed_frame: `frames` and held ones now mapped.

        Never waits: a frame without its transform yet waits in the transform
        queue (tf2) and comes out on a later call; one that waited
        transform_timeout_s, or finds its body's queue full, is a counted drop.
        """
        if self._transform_queue is None:
            return frames
        result = self._transform_queue.process(frames, time.perf_counter_ns())
        self._count_transform_drops(result.dropped)
        return result.ready

    def _count_transform_drops(self, dropped: list):
        fixed = self._params['fixed_frame']
        waited = ' within transform_timeout_s' if self._transform_queue.config.max_wait_s else ''
        for frame, reason in dropped:
            self._node_drops[reason] += 1
            full = ('' if reason == NO_TRANSFORM else
                    'too many frames waiting for tf (its body or all bodies); ')
            self._warn(reason, frame.body_id, detail=(
                f'{full}no transform from {frame.frame_id[:64]!r} into fixed_frame {fixed!r} '
                f'at its stamp{waited}; {self._frame_hint()}'))

    def _frame_hint(self) -> str:
        """Return what to set when input is in the wrong frame."""
        p = self._params
        if not p['fixed_frame']:
            return ('set fixed_frame to a Z-up frame (and static_transform_* for a fixed '
                    'camera, else tf2 provides the transform)')
        if p['static_transform_child']:
            return ('check static_transform_child and static_transform_rotation_xyzw (the '
                    'camera orientation in fixed_frame)')
        return f'check that fixed_frame {p["fixed_frame"]!r} is Z up and the tf tree'

    def _check_input_type(self):
        """Return (publishers of another type on the input topic, publishers of ours)."""
        publishers = [(info.node_name, info.topic_type) for info in
                      self.get_publishers_info_by_topic(self._input_sub.topic_name)]
        foreign = diagnostics.foreign_publishers(self._input_type_name, publishers)
        if foreign:
            names = ', '.join(f'{node} ({kind})' for node, kind in foreign[:4])
            self._warn('wrong_input_type', '', detail=(
                f'{self._input_sub.topic_name} has publishers of another type than '
                f'{self._input_type_name}: {names}; set input_type or input_topic'))
        return foreign, len(publishers) - len(foreign)

    def _hint(self, reason: str) -> str:
        """Return what a warning about `reason` adds: the limit hit, the parameter to change."""
        cfg = self.predictor.config
        return {
            'evicted': f'max_bodies ({cfg.max_bodies}) reached: the least recently seen body '
                       'without a track record was replaced',
            'too_many_bodies': f'max_bodies ({cfg.max_bodies}) reached and no body may be '
                               'replaced yet: a new body needs two frames, and at most '
                               f'{cfg.max_new_bodies_hz:g} a second replace a tracked one',
            'too_many_joints': f'more than {cfg.max_joints} joints',
            'joint_name_too_long': f'a joint name longer than {cfg.max_joint_name_length} '
                                   'characters',
            'bad_frame_id': f'frame_id longer than {cfg.max_frame_id_length} characters',
            'bad_body_id': f'body_id longer than {cfg.max_body_id_length} characters',
        }.get(reason, '')

    def _warn(self, reason: str, body_id: str, detail: str = ''):
        now = time.monotonic_ns()
        self._warn_counts[reason] = self._warn_counts.get(reason, 0) + 1
        if now - self._warned_ns.get(reason, -10 ** 18) > WARN_PERIOD_S * 1e9:
            detail = detail or self._hint(reason)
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
        if self._input_sub is None or not self.context.ok():  # deactivated, or stopping
            return
        if self._transform_queue is not None and self._transform_queue.held():
            touched = self._ingest_all(self._to_fixed_frame([]))  # tf arrived, or waited out
            if touched and self._params['infer_on_input']:
                outputs = self.predictor.step(self._now_ns(), touched)
                self._publish_forecasts(outputs)
                self._publish_side_outputs(outputs)
        if not self._params['infer_on_input']:
            self._publish_forecasts(self.predictor.forecast(self._now_ns()))
            outputs = self.predictor.finish()  # features and labels
            self.predictor.score_observations()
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
            self._health.forget(body_id)
            self._up_axis.forget(body_id)
            self._arrival_ns.pop(body_id, None)
            self._marker_ns.pop(body_id, None)
            self._delete_markers(body_id, self._now_ns())
        self._log_stale(self.predictor.last_stale)

    def _log_stale(self, stale: tuple):
        """Log each body that went stale, once (its publisher stopped or lost it)."""
        timeout_s = self.predictor.config.stale_timeout_s
        for body_id in stale[:MAX_STALE_LOGGED]:
            self.get_logger().info(f'body {body_id[:64]!r}: no frame for {timeout_s:g} s '
                                   '(stale_timeout_s), forgotten; its publisher stopped '
                                   'or lost it')
        if len(stale) > MAX_STALE_LOGGED:
            self.get_logger().info(f'and {len(stale) - MAX_STALE_LOGGED} more bodies stale')

    def _publish_forecasts(self, outputs):
        """Publish the forecasts: the latency-critical output, before anything else."""
        if not outputs:
            return
        self._inference_ms.append(self.predictor.last_inference_s * 1e3)
        names = skeleton.JOINT_NAMES
        now_s, clock_s = time.monotonic(), self._now_ns() / 1e9
        for out in outputs:
            self._health.forecast_published(out.body_id, now_s, out.stamp_ns / 1e9, clock_s)
            self._forecast_pub.publish(conv.forecast_to_msg(conv.ForecastData(
                stamp_ns=out.stamp_ns, frame_id=out.frame_id, body_id=out.body_id,
                model_name=self.predictor.model_name, joint_names=names,
                frame_period_ns=out.frame_period_ns, positions_m=out.forecast_m,
                uncertainty_m=out.uncertainty_m,
                blend_weights=None if out.blend is None else out.blend.weights)))
            arrival = self._arrival_ns.get(out.body_id)
            if arrival is not None:
                self._latency_ms.append((time.perf_counter_ns() - arrival) / 1e6)

    def _publish_side_outputs(self, outputs):
        """Publish features and actions; leave markers to the timer (not latency-critical)."""
        for out in outputs:
            self._up_axis.update(out.body_id, out.stamp_ns, out.observed_m)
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
        if previous is not None and (previous[0] != out.frame_id or previous[1] > 2 + len(k)):
            self._delete_markers(out.body_id, out.stamp_ns)
        self._markers_of[out.body_id] = (out.frame_id, 2 + len(k))  # + the pelvis path
        self._markers_pub.publish(conv.body_markers(
            out.stamp_ns, out.frame_id, out.body_id, out.observed_m,
            [out.forecast_m[i] for i in k], pelvis_path_m=out.forecast_m[:, 0]))

    def _delete_markers(self, body_id: str, stamp_ns: int):
        previous = self._markers_of.pop(body_id, None)
        if previous is not None:
            self._markers_pub.publish(conv.delete_body_markers(stamp_ns, previous[0], body_id,
                                                               previous[1]))

    def _clock_check(self):
        """Return the problem of simulated time (use_sim_time) without /clock, or None."""
        if not self.get_parameter('use_sim_time').value:
            return None
        return diagnostics.sim_clock_check(time.monotonic(), self._clock_received_s,
                                           CLOCK_TIMEOUT_S, self._clock_refused)

    def _publish_diagnostics(self):
        state = self.lifecycle_state()
        clock = self._clock_check()
        if self.predictor is None:  # not forecasting: never OK
            level = 'ERROR' if self._error or (clock and clock.level == diagnostics.ERROR) \
                else 'WARN'
            message = self._error or f'{state}: not forecasting (configure it)'
            status = conv.diagnostic_status(
                f'{self.get_name()}: predictor', level,
                message + (f'; {clock.message}' if clock else ''),
                {'lifecycle_state': state, 'clock_messages_refused': self._clock_refused})
            self._diag_pub.publish(conv.diagnostics_to_msg(self._now_ns(), [status]))
            return
        counts = self.predictor.counters()
        counts.update({'drop/' + k: v for k, v in self._node_drops.items()})
        memory = process_memory_mb()
        drops = {k: v for k, v in counts.items() if k.startswith('drop/')}
        resets = {k: v for k, v in counts.items() if k.startswith('reset_')}
        foreign, matching = self._check_input_type() if self._input_sub else ((), 0)
        publishers = len(foreign) + matching
        if publishers < self._input_publishers:  # (rclpy's Node has its own _publishers)
            topic = self.resolve_topic_name(self._params['input_topic'])
            self.get_logger().info(f'{topic}: {publishers} publishers '
                                   f'(was {self._input_publishers})')
        self._input_publishers = publishers

        def percentile(values, q) -> str:
            return f'{np.percentile(values, q):.3f}' if values else 'nan'
        values = {
            'lifecycle_state': state,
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
            'input_publishers': publishers,
            'name_cache_kb': f'{self.predictor.name_cache_bytes() / 1024:.0f}',
            'rss_mb': f'{memory["rss_mb"]:.0f}',
            'peak_rss_mb': f'{memory["peak_rss_mb"]:.0f}',
            'clock_messages_refused': self._clock_refused,
            **drops, **resets,
        }
        up_axis = self._up_axis.flagged()
        for body_id, (angle_deg, off_s) in up_axis.items():
            self._warn('up_axis', body_id, detail=(
                f'up (pelvis -> neck) is {angle_deg:.0f} deg from +Z of '
                f'{self._params["fixed_frame"] or "its frame"} for {off_s:.1f} s: the model '
                f'needs Z-up input; {self._frame_hint()}'))
        statuses = self._health.statuses(
            time.monotonic(), counts, up_axis, foreign, matching, self._frame_hint(),
            active=state == 'active', uncertainty_scales=self.predictor.uncertainty_scales(),
            max_uncertainty_scale=self.predictor.config.uncertainty_adaptation.max_factor,
            clock=clock)
        main = statuses.pop('predictor')
        values.update(main.values)
        message = main.message or f'{values["bodies_tracked"]} bodies tracked'
        if state != 'active':
            message = f'{state}: {message}'
        name = self.get_name()
        status = conv.diagnostic_status(f'{name}: predictor', main.level_name, message, values)
        others = [conv.diagnostic_status(f'{name}: {key}', s.level_name, s.message, s.values)
                  for key, s in statuses.items()]
        self._diag_pub.publish(conv.diagnostics_to_msg(self._now_ns(), [status] + others))


def main(args=None) -> int:
    """Run the predictor node until SIGINT, SIGTERM or its shutdown transition (exit 0)."""
    return run_node(PredictorNode, 'motion_predictor',
                    (checkpoint.CheckpointError, ValueError, ParameterException), args,
                    executor_name='events')  # lower latency: docs/node.md, Executor


if __name__ == '__main__':
    sys.exit(main())
