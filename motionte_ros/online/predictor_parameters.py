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
The predictor node's parameters: defaults, descriptions and limits, and their one check.

Pure (no ROS): the node builds its ParameterDescriptors from this table (the
ranges as floating_point_range / integer_range, so `ros2 param describe`
shows them) and calls `validate_parameter` from its on-set callback, which
rclpy runs for the values given at start-up and for every later set.  Every
number has a finite range (NaN and infinities are outside every range),
every string and list a length limit.
"""

from dataclasses import dataclass
import math
from typing import Dict, Optional, Tuple

from motionte_ros.online import trackers

INPUT_TYPES = ('skeleton', 'kinect_markers', 'pose_array')
QOS_CHOICES = ('sensor_data', 'reliable', 'best_effort')
MAX_PATH_LENGTH = 4096   # characters of a file path
MAX_NAME_LENGTH = 256    # characters of a topic, body id or layer name
MAX_LIST_LENGTH = 4096   # characters of a comma-separated joint list


@dataclass(frozen=True)
class ParameterSpec:
    """One node parameter: its default, description, whether it may change, its limits."""

    default: object
    description: str
    dynamic: bool = False              # changeable while configured (else: unconfigured)
    low: Optional[float] = None        # numbers and each entry of a number list: the range
    high: Optional[float] = None
    min_length: int = 0                # strings: characters; lists: entries
    max_length: Optional[int] = None
    choices: Tuple[str, ...] = ()      # strings: the accepted values

    def constraints(self) -> str:
        """Return the limits in words (the descriptor's additional_constraints)."""
        words = []
        if self.choices:
            words.append('one of ' + ', '.join(self.choices))
        if isinstance(self.default, (list, tuple)):
            words.append(f'{self.min_length} to {self.max_length} entries')
        elif isinstance(self.default, str) and self.max_length is not None:
            words.append(f'{self.min_length} to {self.max_length} characters')
        if self.low is not None:
            each = 'each in' if isinstance(self.default, (list, tuple)) else 'in'
            words.append(f'{each} [{self.low:g}, {self.high:g}]')
        return '; '.join(words)


def _text(default, description, max_length=MAX_NAME_LENGTH, min_length=0, choices=()):
    return ParameterSpec(default, description, min_length=min_length, max_length=max_length,
                         choices=tuple(choices))


PARAMETERS: Dict[str, ParameterSpec] = {
    'autostart': ParameterSpec(
        True, 'configure and activate at start-up; false: stay unconfigured until a '
        'lifecycle manager (or the launch file) calls ~/change_state'),
    'model_path': _text('', 'checkpoint file (.pt); empty: the shipped model in '
                        'share/motionte_ros/models (else the source tree models/) for the '
                        'input: h_te_tracker.pt for a camera preset joint_mapping, '
                        'h_te_cmu.pt for standard',
                        MAX_PATH_LENGTH),
    'input_topic': _text('skeletons', 'topic of the observed bodies', min_length=1),
    'input_type': _text('skeleton', 'message type of input_topic: skeleton '
                        '(motionte_ros/Skeleton), kinect_markers (Azure Kinect MarkerArray) '
                        'or pose_array', choices=INPUT_TYPES),
    'joint_mapping': _text('standard', 'tracker preset (standard, azure_kinect, kinect_v2, '
                           'zed_body_34, zed_body_38, mediapipe_33) or 24 comma-separated '
                           'tracker joint names in standard-joint order (a+b averages, '
                           'empty = missing)',
                           MAX_LIST_LENGTH, min_length=1),
    'pose_array_joint_order': _text('', 'joint names of the PoseArray poses, comma-separated, '
                                    'or a preset name; empty: the joint_mapping preset order',
                                    MAX_LIST_LENGTH),
    'pose_array_body_id': _text('0', 'body_id given to PoseArray input'),
    'predict_rate_hz': ParameterSpec(
        60.0, 'forecasts per second per body at most (the predictor accepts at most 250 '
        'frames per second per body)', low=0.1, high=250.0),
    'infer_on_input': ParameterSpec(
        True, 'forecast in the input callback when a body is due (low latency); false: in '
        'the timer, batched across bodies'),
    'marker_horizons_ms': ParameterSpec(
        [200.0, 500.0, 1000.0], 'forecast horizons drawn as markers (beyond the forecast: '
        'its last frame)', dynamic=True, low=1.0, high=10000.0, min_length=1, max_length=16),
    'markers_rate_hz': ParameterSpec(
        15.0, 'marker updates per second per body, drawn while ~/markers has a subscriber '
        '(by the predict_rate_hz timer: at most that often); 0 = no markers', dynamic=True,
        low=0.0, high=250.0),
    'feature_layer': _text('bottleneck', "layer published on ~/features ('lower', "
                           "'bottleneck', 'upper', ...); empty: none", 64),
    'classify': ParameterSpec(True, 'publish action estimates on ~/action (needs a '
                              'classifier)'),
    'smooth_labels': ParameterSpec(True, 'publish the label of the forward filter over time '
                                   '(a switching prior); false: of each window alone'),
    'uncertainty_samples': ParameterSpec(
        0, 'Monte-Carlo dropout passes for the forecast std; 0 = off, else >= 2',
        low=0, high=100),
    'adapt_uncertainty': ParameterSpec(
        True, "scale each body's std by its own past forecasts' errors so +-1 std holds "
        '68%; false: the stored calibration alone'),
    'blend': ParameterSpec(
        True, "publish each body's blend of the model with zero and constant velocity, "
        'weighted per horizon by their own recent errors (weights in the forecast: '
        'blend_experts, blend_weights); false: the model alone'),
    'blend_learning_rate': ParameterSpec(
        1.0, "blend: each score multiplies an expert's weight by exp(-this * loss), the "
        "loss its error over the experts' mean error at that horizon (fixed share); "
        '0 = equal weights', low=0.0, high=100.0),
    'blend_memory_s': ParameterSpec(
        1.0, 'blend: time constant of the share each expert keeps (1 - exp(-0.1 s / '
        'this) of the weight shared out per score), s', low=0.05, high=60.0),
    'max_bodies': ParameterSpec(
        10, 'bodies tracked at once; beyond it a new body replaces one not yet established '
        'or idle (docs/node_input.md, Limits)', low=1, high=100),
    'stale_timeout_s': ParameterSpec(1.0, 'a body without data for this long is forgotten',
                                     low=0.05, high=60.0),
    'max_gap_s': ParameterSpec(0.5, 'a longer gap between two frames of a body resets its '
                               'buffer', low=0.01, high=10.0),
    'warmup': _text('pad', "before a full window: 'pad' with the first frame or 'wait'",
                    choices=('pad', 'wait')),
    'root_motion': _text('learned', "where the forecast pelvis goes: 'learned' (the "
                         "checkpoint's trajectory model; held if it has none), 'held' or "
                         "'constant_velocity' (its velocity over the last 0.1 s)",
                         choices=('learned', 'held', 'constant_velocity')),
    'input_qos': _text('sensor_data', 'input QoS: sensor_data (best effort), reliable or '
                       'best_effort', choices=QOS_CHOICES),
    'output_qos': _text('reliable', 'output QoS: reliable, best_effort or sensor_data',
                        choices=QOS_CHOICES),
    'qos_depth': ParameterSpec(
        100, 'history depth of the input and output queues: messages beyond it are lost '
        'unseen when inference falls behind, so keep it above the frames that arrive '
        'during one slow inference', low=1, high=10000),
    'num_threads': ParameterSpec(1, 'torch CPU threads for inference', low=1, high=64),
    'release_gpu_libraries': ParameterSpec(
        True, 'page out the CUDA libraries of a CUDA build of torch, which this CPU node '
        'never runs (~300 MB of resident memory)'),
    # Frames (docs/node_input.md, Frames).
    'fixed_frame': _text('', 'gravity-aligned, Z-up frame the model sees: every input frame '
                         'is transformed into it at its stamp and all outputs are published '
                         'in it; empty: the input frame as it is'),
    'static_transform_parent': _text('', 'static transform: its parent frame (empty: '
                                     'fixed_frame, the only one allowed)'),
    'static_transform_child': _text('', 'static transform: the input (camera) frame it maps '
                                    'into fixed_frame; empty: transforms come from tf2 (/tf, '
                                    '/tf_static)'),
    'static_transform_translation_m': ParameterSpec(
        [0.0, 0.0, 0.0], "static transform: the child frame's origin in the parent frame, "
        'x y z metres', low=-1e4, high=1e4, min_length=3, max_length=3),
    'static_transform_rotation_xyzw': ParameterSpec(
        [0.0, 0.0, 0.0, 1.0], "static transform: the child frame's orientation in the "
        'parent frame, unit quaternion x y z w', low=-1.0, high=1.0, min_length=4,
        max_length=4),
    'transform_timeout_s': ParameterSpec(
        0.05, 'tf2: how long a frame may wait (held off the input callback) for its '
        'transform at its stamp; then it is dropped (no_transform)', low=0.0, high=1.0),
    # Diagnostics (docs/node.md, Diagnostics).
    'diagnostics_window_s': ParameterSpec(
        10.0, 'the recent window that drop levels are computed from', low=1.0, high=600.0),
    'input_rate_min_hz': ParameterSpec(
        10.0, 'least acceptable input rate per body, frames/s (FrequencyStatus)', low=0.0,
        high=1000.0),
    'input_rate_max_hz': ParameterSpec(
        250.0, 'largest acceptable input rate per body, frames/s (FrequencyStatus)', low=0.1,
        high=1000.0),
    'forecast_rate_min_hz': ParameterSpec(
        10.0, 'least acceptable forecast rate per body (FrequencyStatus)', low=0.0,
        high=1000.0),
    'rate_tolerance': ParameterSpec(
        0.1, 'relative tolerance on the rate bounds (FrequencyStatus)', low=0.0, high=0.99),
    'max_forecast_delay_s': ParameterSpec(
        0.5, 'oldest acceptable forecast stamp at publishing, s (TimeStampStatus)', low=0.01,
        high=60.0),
}


def names_of(spec: str):
    """Return a preset name, or the comma-separated entries of an explicit list."""
    spec = spec.strip()
    return spec if ',' not in spec else [e.strip() for e in spec.split(',')]


def mapping_spec(spec: str) -> tuple:
    """Return PredictorConfig.joint_mapping for a joint_mapping parameter value."""
    names = names_of(spec)
    return (names,) if isinstance(names, str) else tuple(names)


def _outside(name: str, value, spec: ParameterSpec) -> str:
    """Return why the number `value` is outside the range of `spec` ('' if inside)."""
    try:
        inside = math.isfinite(value) and spec.low <= value <= spec.high
    except OverflowError:  # an int beyond float
        inside = False
    if inside:
        return ''
    return f'{name} = {value!r} is outside its range [{spec.low:g}, {spec.high:g}]'


def _kind(default) -> str:
    """Return the kind of value a parameter with `default` takes, in words."""
    if isinstance(default, bool):
        return 'true or false'
    if isinstance(default, (int, float)):
        return 'an integer' if isinstance(default, int) else 'a number'
    return 'a string' if isinstance(default, str) else 'a list of numbers'


def _check_limits(name: str, value, spec: ParameterSpec) -> str:
    """Return why `value` breaks the limits of `spec` ('' if it does not)."""
    if value is None:  # rcl reads an empty list ([]) in a params file as no value
        return (f'{name} has no value (an empty list [] in a params file?); it takes '
                f'{_kind(spec.default)}')
    if isinstance(value, bool) or isinstance(spec.default, bool):
        return ''
    if isinstance(spec.default, str) != isinstance(value, str):
        return f'{name} takes {_kind(spec.default)}, got {type(value).__name__}'
    if isinstance(value, (int, float)):
        return _outside(name, value, spec) if spec.low is not None else ''
    if isinstance(value, str):
        if spec.max_length is not None and not (
                spec.min_length <= len(value) <= spec.max_length):
            return (f'{name} has {len(value)} characters; it takes {spec.min_length} to '
                    f'{spec.max_length}')
        if spec.choices and value not in spec.choices:
            return f'{name} must be one of {spec.choices}, got {value[:64]!r}'
        return ''
    entries = list(value)
    if spec.max_length is not None and not spec.min_length <= len(entries) <= spec.max_length:
        return (f'{name} has {len(entries)} entries; it takes {spec.min_length} to '
                f'{spec.max_length}')
    for i, entry in enumerate(entries):
        if isinstance(entry, (str, bytes)):
            return f'{name}[{i}] = {str(entry)[:64]!r}: {name} takes {_kind(spec.default)}'
        reason = _outside(f'{name}[{i}]', entry, spec) if spec.low is not None else ''
        if reason:
            return reason
    return ''


def validate_parameter(name: str, value) -> str:
    """Return why `value` is not acceptable for parameter `name` ('' if it is)."""
    spec = PARAMETERS.get(name)
    if spec is None:
        return ''
    reason = _check_limits(name, value, spec)
    if reason:
        return reason
    if name == 'uncertainty_samples' and value == 1:
        return 'uncertainty_samples = 1 is not allowed: 0 (off) or 2 to 100'
    if name == 'joint_mapping':
        try:
            trackers.mapping_for(names_of(value))
        except ValueError as e:
            return f'joint_mapping: {e}'
    return ''
