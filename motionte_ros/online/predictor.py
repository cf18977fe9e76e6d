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
The pure online predictor: per-body buffers, resampling, normalisation, batched inference.

Frames of tracked bodies arrive one at a time (`add_frame`) at any rate and
with jitter; each body keeps a bounded ring buffer of raw frames.  `step`
resamples every due body's buffer by timestamp to the model's frame rate
(data.preprocess.interpolation_weights), normalises the window as the model expects
and runs one batched forward pass for all of them.  See docs/predictor.md.

Normalisation online: the root (pelvis) is removed per frame as offline.
The paper subtracts the whole trial's mean pose, which is unknown online;
here a running mean of the body's root-relative poses since its buffer was
last reset stands in for it ('running'), or the mean of the current window
('window').  Joints reported missing (confidence <= min_confidence, NaN or
infinite, or absent from the joint names) are zeroed in the normalised
input, i.e. after the mean subtraction, as in the paper's missing-limb
experiment; they do not enter the running mean.
"""

from collections import Counter, deque, OrderedDict
import dataclasses
from dataclasses import dataclass
import math
import time
from typing import Dict, List, Optional, Sequence, Tuple

from motionte_ros.body import skeleton
from motionte_ros.data.preprocess import interpolation_weights
from motionte_ros.models import trajectory
from motionte_ros.models.classifier import FeatureHistory, FIXED_POSE_MEANS, normalise_input
from motionte_ros.models.classifier import RecentMeanPose
from motionte_ros.models.uncertainty import calibrated_sigma, spread_calibration
from motionte_ros.online import label_filter
from motionte_ros.online import trackers
from motionte_ros.online.blend import BlendConfig, blended, BlendOutput, ExpertBlend
from motionte_ros.online.blend import simple_forecasts
from motionte_ros.online.interval_adaptation import IntervalAdaptation, IntervalAdaptationConfig
from motionte_ros.online.label_filter import LabelFilterConfig
import numpy as np
import torch

NS_PER_S = 1_000_000_000
ACCEPTED = 'accepted'
# Frames that reset their body's buffer and are then accepted as its first frame.
RESET_REASONS: Tuple[str, ...] = ('reset_gap', 'reset_backwards', 'reset_frame_id')
# Frames that are dropped and counted.
DROP_REASONS: Tuple[str, ...] = (
    'empty', 'length_mismatch', 'duplicate_joint_names', 'unknown_joint_names',
    'root_missing', 'bad_stamp', 'future_stamp', 'repeated_stamp', 'too_frequent',
    'bad_body_id', 'bad_frame_id', 'too_many_joints', 'joint_name_too_long', 'too_many_bodies')
WARMUP_POLICIES: Tuple[str, ...] = ('wait', 'pad')
MEAN_POSE_POLICIES: Tuple[str, ...] = ('running', 'window')

_J = skeleton.NUM_JOINTS
_VALID = slice(3 * _J, 4 * _J)     # columns of a buffer row: centred (72) | valid (24) | root (3)
_ROOT = slice(4 * _J, 4 * _J + 3)
_ROW = 4 * _J + 3
_MAX_STAMP_NS = 2 ** 62  # stamps must fit int64 arithmetic
_MAX_FORGOTTEN = 1000    # evicted body ids kept for forget_stale to report
_MAX_REFUSED = 256       # new body ids refused while full, remembered to admit on their next frame
_STR_BYTES = 56          # a cached name's own bytes beyond its characters (object and pointer)


@dataclass(frozen=True)
class PredictorConfig:
    """How the online predictor buffers, normalises and schedules bodies."""

    max_bodies: int = 10                  # bodies tracked at once; least recently seen evicted
    stale_timeout_s: float = 1.0          # a body without data for this long is forgotten
    max_gap_s: float = 0.5                # a longer gap between two frames resets the buffer
    max_future_s: float = 0.5             # stamps further ahead of `now` are dropped
    max_input_rate_hz: float = 250.0      # frames closer than 1 / this are dropped (bounds memory)
    warmup: str = 'pad'                   # before a full window: 'wait', or 'pad' (first frame)
    min_warmup_s: float = 0.25            # 'pad': observed span needed before the first forecast
    mean_pose: str = 'running'            # 'running' mean since the last reset, or 'window'
    mean_pose_max_frames: int = 6000      # the running mean turns into an EMA over this many
    min_confidence: float = 0.0           # a joint with confidence <= this is missing
    max_abs_position_m: float = 100.0     # larger coordinates are treated as missing
    forecast_interval_s: float = 0.0      # least stamp time between two forecasts of a body
    # Where the pelvis goes (models/trajectory.py): 'learned' (the checkpoint's trajectory
    # model; 'held' if it has none, see Predictor.root_motion), 'held' or 'constant_velocity'.
    root_motion: str = 'learned'
    root_velocity_window_s: float = 0.1   # span over which the constant velocity is measured
    feature_layers: Tuple[str, ...] = ()  # model layers returned per body ('bottleneck', ...)
    classify: bool = False                # return action probabilities (needs a classifier)
    # Publish the label of the forward filter over classes (label_filter.py) instead of
    # each window's own; its switching prior and evidence weight are `label_filter`.
    smooth_labels: bool = True
    label_filter: LabelFilterConfig = LabelFilterConfig()
    uncertainty_samples: int = 0          # Monte-Carlo dropout passes; 0 = off, else >= 2
    # Scale each body's sigma by its own past forecasts' errors (interval_adaptation.py).
    adapt_uncertainty: bool = True
    uncertainty_adaptation: IntervalAdaptationConfig = IntervalAdaptationConfig()
    # Publish each body's blend of the model, zero and constant velocity, weighted per
    # horizon by their own recent errors (blend.py); the weights are in BodyOutput.blend.
    blend: bool = True
    expert_blend: BlendConfig = BlendConfig()
    joint_mapping: Tuple[str, ...] = ('standard',)  # a tracker preset, or 24 explicit entries
    max_name_cache_bytes: int = 1 << 20   # joint-name tuples and their maps cached, in bytes
    max_joints: int = 256                 # frames with more joint names are dropped
    max_body_id_length: int = 256         # longer body ids are dropped
    max_frame_id_length: int = 256        # longer frame ids are dropped
    max_joint_name_length: int = 256      # frames with a longer joint name are dropped
    established_frames: int = 10          # frames since a reset that make a body established
    max_new_bodies_hz: float = 10.0       # new bodies that may replace others, per second

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        checks = [
            (self.max_bodies >= 1, 'max_bodies must be >= 1'),
            (self.stale_timeout_s > 0, 'stale_timeout_s must be > 0'),
            (self.max_gap_s > 0, 'max_gap_s must be > 0'),
            (self.max_future_s >= 0, 'max_future_s must be >= 0'),
            (self.max_input_rate_hz > 0, 'max_input_rate_hz must be > 0'),
            (self.warmup in WARMUP_POLICIES, f'warmup must be one of {WARMUP_POLICIES}'),
            (self.min_warmup_s >= 0, 'min_warmup_s must be >= 0'),
            (self.mean_pose in MEAN_POSE_POLICIES,
             f'mean_pose must be one of {MEAN_POSE_POLICIES}'),
            (self.mean_pose_max_frames >= 1, 'mean_pose_max_frames must be >= 1'),
            (self.max_abs_position_m > 0, 'max_abs_position_m must be > 0'),
            (self.forecast_interval_s >= 0, 'forecast_interval_s must be >= 0'),
            (self.root_motion in trajectory.ROOT_MOTIONS,
             f'root_motion must be one of {trajectory.ROOT_MOTIONS}'),
            (self.root_velocity_window_s > 0, 'root_velocity_window_s must be > 0'),
            (self.uncertainty_samples == 0 or self.uncertainty_samples >= 2,
             'uncertainty_samples must be 0 (off) or >= 2'),
            (self.max_name_cache_bytes >= 0, 'max_name_cache_bytes must be >= 0'),
            (self.max_joints >= 1, 'max_joints must be >= 1'),
            (self.max_frame_id_length >= 0, 'max_frame_id_length must be >= 0'),
            (self.max_joint_name_length >= 1, 'max_joint_name_length must be >= 1'),
            (self.established_frames >= 1, 'established_frames must be >= 1'),
            (self.max_new_bodies_hz > 0, 'max_new_bodies_hz must be > 0'),
            (len(self.joint_mapping) in (1, _J),
             f'joint_mapping must be one preset name or {_J} entries'),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(f'PredictorConfig: {message}')

    def mapping(self) -> trackers.JointMapping:
        """Return the joint mapping named by `joint_mapping`."""
        spec = self.joint_mapping
        return trackers.mapping_for(spec[0] if len(spec) == 1 else spec)


@dataclass(frozen=True)
class BodyOutput:
    """One body's forecast and what goes with it."""

    body_id: str
    stamp_ns: int                   # capture time of the newest observed frame
    frame_id: str                   # the input's frame; forecast_m is expressed in it
    frame_period_ns: int            # forecast frame k (0-based) is at stamp + (k + 1) period
    forecast_m: np.ndarray          # (K, 24, 3) float32 in frame_id: pose about the forecast root
    uncertainty_m: Optional[np.ndarray]  # (K, 24, 3) float32 per-axis std of them, or None
    features: Dict[str, np.ndarray]      # layer -> (D,) float32
    action_probabilities: Optional[np.ndarray]  # (M,) float32 calibrated, or None
    observed_m: np.ndarray          # (24, 3) newest observed pose, NaN where missing
    padded: bool                    # the window was padded with the first frame (warm-up)
    action: Optional[label_filter.ActionLabel] = None  # the published label (classify)
    uncertainty_scale: Optional[np.ndarray] = None  # (K,) adapt_uncertainty's factor in it
    blend: Optional[BlendOutput] = None  # the experts' weights (E, K) and forecasts (blend on)


class _Body:
    """Ring buffer of one body's raw frames (root-relative), plus its running mean pose."""

    def __init__(self, capacity: int, frame_id: str):
        self.frame_id = frame_id
        self.times_ns = np.zeros(capacity, dtype=np.int64)
        # centred (72) | valid (24) | root (3), float32 like the model's input and the
        # messages: within 8 um at the largest accepted coordinate (100 m)
        self.rows = np.zeros((capacity, _ROW), dtype=np.float32)
        self.head = 0   # next slot to write
        self.count = 0
        self.frames = 0  # pushed since the last reset (count stops at the capacity)
        self.mean_m = np.zeros((_J, 3))
        self.mean_count = np.zeros(_J)
        self.last_seen_ns = 0
        self.last_forecast_stamp_ns: Optional[int] = None
        self.dirty = False
        self.observed_m = np.full((_J, 3), np.nan)
        self.labels: Optional[label_filter.LabelFilter] = None  # made by the first label
        self.history: Optional[FeatureHistory] = None  # the classifier's recent features
        self.intervals: Optional[IntervalAdaptation] = None  # made by the first sigma
        self.blend: Optional[ExpertBlend] = None  # made by the first forecast (blend on)
        self.unscored: deque = deque(maxlen=capacity)  # frames the blend has not scored yet
        self.recent: Optional[RecentMeanPose] = None   # the classifier's recent mean pose

    def reset(self, frame_id: str) -> None:
        self.frame_id = frame_id
        self.labels = None
        self.history = None
        self.intervals = None
        self.blend = None
        self.unscored.clear()
        self.recent = None
        self.count = 0
        self.frames = 0
        self.mean_m[:] = 0.0
        self.mean_count[:] = 0.0
        self.last_forecast_stamp_ns = None

    @property
    def last_stamp_ns(self) -> int:
        return int(self.times_ns[(self.head - 1) % len(self.times_ns)])

    @property
    def first_stamp_ns(self) -> int:
        return int(self.times_ns[(self.head - self.count) % len(self.times_ns)])

    def push(self, stamp_ns: int, centred: np.ndarray, valid: np.ndarray, root: np.ndarray,
             mean_max_frames: int) -> None:
        row = self.rows[self.head]
        row[:3 * _J] = centred.reshape(-1)
        row[_VALID] = valid
        row[_ROOT] = root
        self.times_ns[self.head] = stamp_ns
        self.head = (self.head + 1) % len(self.times_ns)
        self.count = min(self.count + 1, len(self.times_ns))
        self.frames += 1
        # Per-joint running mean over valid observations; an EMA once the count is capped.
        self.mean_count = np.minimum(self.mean_count + valid, mean_max_frames)
        rate = np.where(valid, 1.0 / np.maximum(self.mean_count, 1.0), 0.0)
        self.mean_m += rate[:, None] * (centred - self.mean_m)
        self.observed_m = np.where(valid[:, None], centred + root, np.nan)
        self.dirty = True

    def ordered(self, since_ns: int) -> Tuple[np.ndarray, np.ndarray]:
        """Return (times_ns (n,), rows (n, 99)), oldest first, from the last frame <= since_ns."""
        idx = (self.head - self.count + np.arange(self.count)) % len(self.times_ns)
        times_ns = self.times_ns[idx]
        first = max(int(np.searchsorted(times_ns, since_ns, side='right')) - 1, 0)
        return times_ns[first:], self.rows[idx[first:]]


class Predictor:
    """Online forecasts for many tracked bodies from one loaded checkpoint."""

    def __init__(self, checkpoint, config: PredictorConfig = PredictorConfig()):
        """Wrap a checkpoint.LoadedCheckpoint; raise ValueError if the config does not fit it."""
        self.config = config
        self.checkpoint = checkpoint
        self.model = checkpoint.model.eval()
        # Spread calibration fitted by `motionte represent calibrate` (None: raw spread).
        self._spread_calibration = spread_calibration(getattr(checkpoint, 'extra', None),
                                                      config.uncertainty_samples)
        self.model_name = checkpoint.model_name
        self.fps = float(checkpoint.fps)
        self.input_frames = int(checkpoint.input_frames)
        self.output_frames = int(checkpoint.output_frames)
        self.class_names = tuple(checkpoint.class_names)
        self.frame_period_ns = int(round(NS_PER_S / self.fps))
        self._mapping = config.mapping()
        self._names: 'OrderedDict[tuple, tuple]' = OrderedDict()  # names -> (map or reason, bytes)
        self._names_bytes = 0
        self._bodies: 'OrderedDict[str, _Body]' = OrderedDict()    # least recently seen first
        self._forgotten = deque(maxlen=_MAX_FORGOTTEN)  # evicted, until forget_stale reports
        self.last_stale: Tuple[str, ...] = ()  # the bodies the last forget_stale found stale
        self._admissions = float(config.max_bodies)  # token bucket of new-body admissions
        self._admissions_ns: Optional[int] = None    # when it was last filled
        self._refused: 'OrderedDict[str, None]' = OrderedDict()  # ids refused a slot lately
        window_s = (self.input_frames - 1) / self.fps
        self._capacity = int(math.ceil(window_s * config.max_input_rate_hz)) + 4
        self._min_step_ns = int(NS_PER_S / config.max_input_rate_hz)
        # Query times of one window relative to its newest frame, (T,) seconds.
        self._query_s = (np.arange(self.input_frames) - (self.input_frames - 1)) / self.fps
        self._window_ns = int(np.floor(self._query_s[0] * NS_PER_S)) - 1  # < 0
        self._root_lag = int(np.clip(round(config.root_velocity_window_s * self.fps), 1,
                                     self.input_frames - 1))
        self._period_s = 1.0 / self.fps
        self._future_k = np.arange(1, self.output_frames + 1) / self.fps  # (K,) s ahead
        self._trajectory = (trajectory.of_checkpoint(checkpoint)
                            if config.root_motion == 'learned' else None)
        # The root motion used: 'learned' falls back to 'held' without a trajectory model.
        self.root_motion = ('held' if config.root_motion == 'learned' and self._trajectory is None
                            else config.root_motion)
        self._root_sigma_m = None  # (1, K, 1, 3) the pelvis's own spread, float32
        if self._trajectory is not None:
            self._root_sigma_m = self._check_trajectory(self._trajectory)
        clf = getattr(checkpoint, 'classifier', None)
        # input_mean 'fixed' / 'heading': the pose the classifier's input window lacks, (1, 24, 3).
        self._fixed_mean_m = (np.reshape(clf.config.fixed_mean_pose_m, (1, _J, 3))
                              if clf is not None and clf.config.input_mean in FIXED_POSE_MEANS
                              else None)
        self.counts: Counter = Counter()
        self.last_inference_s = 0.0
        self._pending = None  # the last forecast()'s outputs and what finish() reads
        self._check_model()

    def _check_trajectory(self, model: trajectory.TrajectoryModel) -> np.ndarray:
        """Return the trajectory's sigma (1, K, 1, 3); raise ValueError if it does not fit."""
        if not (model.output_frames == self.output_frames and abs(model.fps - self.fps) < 1e-6
                and model.config.input_frames <= self.input_frames):
            raise ValueError(f'{self.checkpoint.path}: the trajectory model reads '
                             f'{model.config.input_frames} frames and forecasts '
                             f'{model.output_frames} at {model.fps:g} Hz, the model '
                             f'{self.input_frames} -> {self.output_frames} at {self.fps:g} Hz; '
                             'refit it (motionte trajectory) or set root_motion')
        return model.sigma_m.astype(np.float32)[None, :, None, :]

    def _check_model(self) -> None:
        cfg = self.config
        has_features = hasattr(self.model, 'forward_with_features')
        if (cfg.feature_layers or cfg.classify) and not has_features:
            raise ValueError(f'model {self.model_name!r} has no hidden features; '
                             'feature_layers and classify need a temporal encoder')
        if cfg.classify and self.checkpoint.classifier is None:
            raise ValueError(f'{self.checkpoint.path}: classify is on but the checkpoint has '
                             'no action classifier')
        if cfg.uncertainty_samples and getattr(self.model, 'input_dropout', 0.0) <= 0.0:
            raise ValueError(f'model {self.model_name!r} has no input dropout; '
                             'uncertainty_samples needs one (set it to 0)')
        # One dummy forward checks the layers exist and warms up torch's kernels.
        x = torch.zeros(1, self.input_frames, _J, 3)
        with torch.inference_mode():
            if has_features:
                _, feats = self.model.forward_with_features(x, dropout=False)
                unknown = [name for name in cfg.feature_layers if name not in feats]
                if unknown:
                    raise ValueError(f'model {self.model_name!r} has no layers {unknown}; '
                                     f'it has {sorted(feats)}')
            else:
                self.model(x)

    # ---------------------------------------------------------------- input

    def _compiled(self, joint_names: tuple):
        """Return the compiled mapping of a name tuple, or why it has none; cached by bytes."""
        try:
            cached = self._names.get(joint_names)  # only tuples of strings are ever cached
        except TypeError:  # an unhashable name
            return 'unknown_joint_names'
        if cached is not None:
            self._names.move_to_end(joint_names)
            return cached[0]
        if not all(isinstance(n, str) for n in joint_names):
            return 'unknown_joint_names'
        if max(map(len, joint_names)) > self.config.max_joint_name_length:
            return 'joint_name_too_long'
        try:
            entry = trackers.compile_mapping(self._mapping, joint_names)
            size = entry.weights.nbytes + entry.uses.nbytes + entry.available.nbytes
        except trackers.MappingError as e:
            entry, size = e.reason, 0
        size += sum(map(len, joint_names)) + _STR_BYTES * len(joint_names)
        if size <= self.config.max_name_cache_bytes:  # else used once, not kept
            self._names[joint_names] = (entry, size)
            self._names_bytes += size
            while self._names_bytes > self.config.max_name_cache_bytes:
                self._names_bytes -= self._names.popitem(last=False)[1][1]
        return entry

    def name_cache_bytes(self) -> int:
        """Return the bytes held by the cache of joint-name tuples and their mappings."""
        return self._names_bytes

    def _drop(self, reason: str) -> str:
        self.counts['drop/' + reason] += 1
        return reason

    def add_frame(self, body_id: str, stamp_ns: int, frame_id: str,
                  joint_names: Sequence[str], positions_m, confidence=None,
                  now_ns: Optional[int] = None) -> str:
        """
        Buffer one observed frame; return ACCEPTED, a reset reason (accepted) or a drop reason.

        positions_m: (N, 3) metres in frame_id, one row per joint name;
        confidence: (N,) in [0, 1] or None (all valid); now_ns: arrival time
        on the caller's clock (defaults to stamp_ns), for the future-stamp
        check and staleness.
        """
        cfg = self.config
        if not isinstance(body_id, str) or len(body_id) > cfg.max_body_id_length:
            return self._drop('bad_body_id')
        if body_id not in self._bodies and len(self._bodies) >= cfg.max_bodies \
                and self._first_refusal(body_id):  # before the work on a flood's frames
            return self._drop('too_many_bodies')
        if not isinstance(frame_id, str) or len(frame_id) > cfg.max_frame_id_length:
            return self._drop('bad_frame_id')
        if len(joint_names) > cfg.max_joints:
            return self._drop('too_many_joints')
        names = tuple(joint_names)
        if not names:
            return self._drop('empty')
        try:
            positions = np.asarray(positions_m, dtype=np.float64)
            if confidence is not None:
                confidence = np.asarray(confidence, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            return self._drop('length_mismatch')
        if positions.shape != (len(names), 3):
            return self._drop('length_mismatch')
        if confidence is not None and confidence.size == 0:
            confidence = None
        if confidence is not None and confidence.shape != (len(names),):
            return self._drop('length_mismatch')
        stamp_ns = int(stamp_ns)
        now_ns = stamp_ns if now_ns is None else int(now_ns)
        if not 0 < stamp_ns < _MAX_STAMP_NS:
            return self._drop('bad_stamp')
        if stamp_ns > now_ns + cfg.max_future_s * NS_PER_S:
            return self._drop('future_stamp')
        mapping = self._compiled(names)
        if isinstance(mapping, str):
            return self._drop(mapping)
        with np.errstate(invalid='ignore'):
            valid = np.all(np.abs(positions) <= cfg.max_abs_position_m, axis=1)  # NaN: False
            if confidence is not None:
                valid &= confidence > cfg.min_confidence
        mapped, mapped_valid = mapping.apply(positions, valid)  # (24, 3), (24,)
        if not mapped_valid[0]:
            return self._drop('root_missing')

        verdict = ACCEPTED
        body = self._bodies.get(body_id)
        if body is not None and body.count:
            last = body.last_stamp_ns
            if frame_id != body.frame_id:
                verdict = 'reset_frame_id'
            elif stamp_ns == last:
                return self._drop('repeated_stamp')
            elif stamp_ns < last:
                verdict = 'reset_backwards'
            elif stamp_ns - last > cfg.max_gap_s * NS_PER_S:
                verdict = 'reset_gap'
            elif stamp_ns - last < self._min_step_ns:
                return self._drop('too_frequent')
        if body is None:
            if len(self._bodies) >= cfg.max_bodies and not self._make_room(body_id, now_ns):
                return self._drop('too_many_bodies')
            body = self._bodies[body_id] = _Body(self._capacity, frame_id)
        elif verdict != ACCEPTED:
            body.reset(frame_id)
            self.counts[verdict] += 1
        self._bodies.move_to_end(body_id)
        root = mapped[0].copy()
        centred = np.where(mapped_valid[:, None], mapped - root, 0.0)  # (24, 3)
        body.push(stamp_ns, centred, mapped_valid, root, cfg.mean_pose_max_frames)
        if body.intervals is not None:  # scored in the input frame, as published
            body.intervals.observe(stamp_ns, centred + root, mapped_valid)
        if body.blend is not None:  # scored after the next forecast (score_observations)
            body.unscored.append((stamp_ns, centred + root, mapped_valid))
        self._track_recent_mean(body, stamp_ns, centred, mapped_valid)
        body.last_seen_ns = now_ns
        self.counts['accepted'] += 1
        return verdict

    def _track_recent_mean(self, body: _Body, stamp_ns: int, centred: np.ndarray,
                           valid: np.ndarray) -> None:
        """Update the body's recent mean pose if the classifier reads its input less it."""
        clf = self.checkpoint.classifier
        if not (self.config.classify and clf.config.input_mean == 'recent'):
            return
        if body.recent is None:
            body.recent = RecentMeanPose(clf.config.recent_mean_s)
        body.recent.update(stamp_ns, centred, valid)

    def _established(self, body: _Body, now_ns: int) -> bool:
        """Return whether `body` has a track record: established_frames, none a gap ago."""
        return (body.frames >= self.config.established_frames
                and now_ns - body.last_seen_ns <= self.config.max_gap_s * NS_PER_S)

    def _first_refusal(self, body_id: str) -> bool:
        """Return True, remembering `body_id`, if it has not been refused a slot lately."""
        if body_id in self._refused:
            return False
        self._refused[body_id] = None
        if len(self._refused) > _MAX_REFUSED:
            self._refused.popitem(last=False)
        return True

    def _make_room(self, body_id: str, now_ns: int) -> bool:
        """
        Evict a body for the new `body_id`; return False (refused) if it may not have a slot.

        A new body gets a slot on its second frame among the last _MAX_REFUSED
        refused ones (a tracked person streams; a flood of ids, each sent once,
        never does).  The least recently seen body without a track record then
        goes (a body with one, idle for longer than max_gap_s, has lost it: its
        next frame would reset its buffer anyway).  Replacements are
        rate-limited (max_new_bodies_hz, a burst of max_bodies), so even ids
        that repeat cannot churn out a body still gathering its track record.
        """
        cfg = self.config
        if self._first_refusal(body_id):
            return False
        self._refused.move_to_end(body_id)
        if self._admissions_ns is not None:
            elapsed_s = max(now_ns - self._admissions_ns, 0) / NS_PER_S
            self._admissions = min(self._admissions + elapsed_s * cfg.max_new_bodies_hz,
                                   float(cfg.max_bodies))
        self._admissions_ns = now_ns
        if self._admissions < 1.0:
            return False
        victim = next((b for b, body in self._bodies.items()
                       if not self._established(body, now_ns)), None)
        if victim is None:
            return False
        self._admissions -= 1.0
        del self._refused[body_id]
        del self._bodies[victim]
        self._forgotten.append(victim)
        self.counts['evicted'] += 1
        return True

    def forget_stale(self, now_ns: int) -> List[str]:
        """Forget bodies unseen for stale_timeout_s; return them and those evicted since."""
        limit_ns = self.config.stale_timeout_s * NS_PER_S
        stale = [b for b, body in self._bodies.items() if now_ns - body.last_seen_ns > limit_ns]
        for body_id in stale:
            del self._bodies[body_id]
        self.counts['stale'] += len(stale)
        self.last_stale = tuple(stale)
        forgotten = list(self._forgotten) + stale
        self._forgotten.clear()
        return forgotten

    # ------------------------------------------------------------ inference

    def body_ids(self) -> Tuple[str, ...]:
        """Return the tracked body ids, least recently seen first."""
        return tuple(self._bodies)

    def _due(self, body: _Body) -> bool:
        if not body.dirty or not body.count:
            return False
        if body.last_forecast_stamp_ns is not None:
            # A quarter period of slack so input jitter does not skip a forecast.
            interval_ns = 0.75 * self.config.forecast_interval_s * NS_PER_S
            if body.last_stamp_ns - body.last_forecast_stamp_ns < interval_ns:
                return False
        span_s = (body.last_stamp_ns - body.first_stamp_ns) / NS_PER_S
        if self.config.warmup == 'wait':
            return span_s >= -self._query_s[0] - 1e-6
        return span_s >= min(self.config.min_warmup_s, -self._query_s[0])

    def _windows(self, bodies: Sequence[_Body]
                 ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """
        Return windows, mean poses, roots, padded and valid joints of some bodies.

        Windows (B, T, 24, 3), mean poses (B, 24, 3) and roots (B, T, 3) are
        float32, the model's and the messages' type; padded (B,) and valid
        (B, T, 24) are bool.

        Each buffer is resampled at the model's rate ending at its newest frame
        (linear interpolation, clamped at its oldest frame: the 'pad' warm-up);
        the blend, validity and normalisation then run once for all bodies.
        """
        lefts = np.empty((len(bodies), self.input_frames), dtype=np.intp)
        rights = np.empty_like(lefts)
        weights = np.empty(lefts.shape)
        padded = np.empty(len(bodies), dtype=bool)
        rows, offset = [], 0
        for b, body in enumerate(bodies):
            times_ns, body_rows = body.ordered(body.last_stamp_ns + self._window_ns)
            times_s = (times_ns - times_ns[-1]) / NS_PER_S  # (n,) <= 0, increasing
            padded[b] = times_s[0] > self._query_s[0] + 1e-9
            left, right, weight = interpolation_weights(
                times_s, np.maximum(self._query_s, times_s[0]))
            lefts[b], rights[b], weights[b] = left + offset, right + offset, weight
            rows.append(body_rows)
            offset += len(body_rows)
        stacked = np.concatenate(rows)  # (sum n, 99) float32
        left_rows, right_rows = stacked[lefts], stacked[rights]  # (B, T, 99)
        window = left_rows + weights[..., None].astype(np.float32) * (right_rows - left_rows)
        centred = window[..., :3 * _J].reshape(len(bodies), -1, _J, 3)
        valid = window[..., _VALID] > 1.0 - 1e-6  # (B, T, 24): both neighbours valid
        if self.config.mean_pose == 'running':
            mean_m = np.stack([body.mean_m for body in bodies]).astype(np.float32)
        else:
            counts = valid.sum(axis=1)  # (B, 24)
            sums = (centred * valid[..., None]).sum(axis=1)
            mean_m = sums / np.maximum(counts, 1)[..., None].astype(np.float32)
        x = (centred - mean_m[:, None]) * valid[..., None]  # missing joints: zero
        return x, mean_m, window[..., _ROOT], padded, valid

    def step(self, now_ns: int, body_ids: Optional[Sequence[str]] = None,
             score: bool = True) -> List[BodyOutput]:
        """
        Forecast every due body (new data, window ready), or only those of `body_ids`.

        forecast() then finish(): complete outputs.  With `score` the blend then
        scores the frames that arrived (score_observations).  A caller that
        publishes the forecasts first (the node) calls forecast(), publishes,
        then calls finish() and score_observations().
        """
        self.forecast(now_ns, body_ids)
        outputs = self.finish()
        if score:
            self.score_observations(body_ids)
        return outputs

    def forecast(self, now_ns: int, body_ids: Optional[Sequence[str]] = None
                 ) -> List[BodyOutput]:
        """
        Forecast the due bodies as step() does; their features and labels come from finish().

        The outputs hold the forecasts, their uncertainty and blend; their
        features are empty and action_probabilities and action None.  Call
        finish() before the next add_frame or forecast: the classifier reads
        each body's state as it is now.
        """
        if self._pending is not None:
            raise RuntimeError('Predictor.forecast: finish() the last forecast first')
        if body_ids is None:
            candidates = list(self._bodies.items())
        else:
            candidates = [(b, self._bodies[b]) for b in dict.fromkeys(body_ids)
                          if b in self._bodies]
        due = [(b, body) for b, body in candidates if self._due(body)]
        if not due:
            return []
        bodies = [body for _, body in due]
        x, mean_m, roots_m, padded, valid = self._windows(bodies)
        start = time.perf_counter()
        forecast, feats, spread = self._infer(torch.from_numpy(x))
        self.last_inference_s = time.perf_counter() - start
        self.counts['batches'] += 1
        finite = np.isfinite(forecast).reshape(len(due), -1).all(axis=1)
        if spread is not None:
            finite &= np.isfinite(spread).reshape(len(due), -1).all(axis=1)
        if not finite.all():  # never published: dropped and counted (an ERROR on /diagnostics)
            for i in np.flatnonzero(~finite):
                due[i][1].dirty = False
                due[i][1].last_forecast_stamp_ns = due[i][1].last_stamp_ns
                self._drop('non_finite_forecast')
            keep = np.flatnonzero(finite)
            if keep.size == 0:
                return []
            due, bodies = [due[i] for i in keep], [bodies[i] for i in keep]
            x, mean_m, roots_m, padded, valid = x[keep], mean_m[keep], roots_m[keep], \
                padded[keep], valid[keep]
            forecast, spread = forecast[keep], None if spread is None else spread[keep]
            feats = {name: values[keep] for name, values in feats.items()}
        self.counts['forecasts'] += len(due)
        # (B, K, 24, 3) metres in each body's frame, in float32 like the message
        relative = forecast + mean_m[:, None]  # about the root
        future_roots, turned = trajectory.forecast_roots(
            self.root_motion, roots_m, x + mean_m[:, None], self.output_frames, self._root_lag,
            self._trajectory)
        if turned is not None and self._trajectory.config.rotate_pose:
            relative = trajectory.turn_poses(relative, turned).astype(np.float32)
        positions = relative + future_roots[:, :, None].astype(np.float32)
        if spread is not None and self._root_sigma_m is not None:
            spread = np.sqrt(spread ** 2 + self._root_sigma_m ** 2)  # the pelvis's own added
        scales = self._adapt_uncertainty(bodies, positions, spread)  # the model's forecast
        positions, blends = self._blend(bodies, positions, x, mean_m, roots_m, valid)
        outputs = []
        for i, (body_id, body) in enumerate(due):
            outputs.append(BodyOutput(
                body_id=body_id, stamp_ns=body.last_stamp_ns, frame_id=body.frame_id,
                frame_period_ns=self.frame_period_ns, forecast_m=positions[i],
                uncertainty_m=None if spread is None else spread[i] * scales[i][:, None, None],
                features={}, action_probabilities=None,
                observed_m=body.observed_m.copy(), padded=bool(padded[i]),
                uncertainty_scale=None if spread is None else scales[i], blend=blends[i]))
            body.dirty = False
            body.last_forecast_stamp_ns = body.last_stamp_ns
        self._pending = (outputs, bodies, x, mean_m, valid, feats)
        return outputs

    def finish(self) -> List[BodyOutput]:
        """Return the last forecast()'s outputs with their features, probabilities and labels."""
        if self._pending is None:
            return []
        outputs, bodies, x, mean_m, valid, feats = self._pending
        self._pending = None
        for body, out in zip(bodies, outputs):  # kept to score the experts (blend)
            if out.blend is not None:
                body.blend.remember(out.stamp_ns, out.blend.model_m, out.blend.last_m,
                                    out.blend.velocity_mps)
        probs = None
        if self.config.classify:
            probs = self._classify(bodies, self._classifier_features(
                bodies, x, mean_m, valid, feats[self.checkpoint.classifier_feature]))
        actions = self._actions(bodies, probs)
        features = {name: feats[name].numpy().astype(np.float32)
                    for name in self.config.feature_layers}
        return [dataclasses.replace(
            out, features={name: values[i] for name, values in features.items()},
            action_probabilities=None if probs is None else probs[i].astype(np.float32),
            action=actions[i]) for i, out in enumerate(outputs)]

    def score_observations(self, body_ids: Optional[Sequence[str]] = None) -> int:
        """Score the frames that arrived against each body's kept forecasts (blend); count them."""
        scored = 0
        for body_id in self._bodies if body_ids is None else body_ids:
            body = self._bodies.get(body_id)
            if body is None or not body.unscored:
                continue
            while body.unscored:
                stamp_ns, pose_m, valid = body.unscored.popleft()
                body.blend.observe(stamp_ns, pose_m, valid)
                scored += 1
            body.blend.weights()  # the next forecast's, made now: after publishing
        return scored

    def _blend(self, bodies: Sequence[_Body], model_m: np.ndarray, x: np.ndarray,
               mean_m: np.ndarray, roots_m: np.ndarray, valid: np.ndarray
               ) -> Tuple[np.ndarray, List[Optional[BlendOutput]]]:
        """
        Return the published forecasts (B, K, 24, 3) and each body's BlendOutput (or None).

        The model's forecasts model_m are blended with zero and constant
        velocity of the windows x (B, T, 24, 3) (less mean_m, about roots_m),
        by each body's weights; finish() keeps the three to score them.
        """
        if not self.config.blend:
            return model_m, [None] * len(bodies)
        window_m = x + mean_m[:, None] + roots_m[:, :, None]
        last_m, velocity_mps = simple_forecasts(window_m, valid, self._root_lag, self._period_s)
        weights = []
        for body in bodies:
            if body.blend is None:
                body.blend = ExpertBlend(self.config.expert_blend, self.output_frames,
                                         self.frame_period_ns, _J)
            weights.append(body.blend.weights())
        weights = np.stack(weights)
        outputs = [BlendOutput(w, m, last, v)
                   for w, m, last, v in zip(weights, model_m, last_m, velocity_mps)]
        return blended(model_m, last_m, velocity_mps, weights, self._future_k), outputs

    def _adapt_uncertainty(self, bodies: Sequence[_Body], positions_m: np.ndarray,
                           spread: Optional[np.ndarray]) -> List[np.ndarray]:
        """Return each body's sigma scale (K,); keep its published forecast to score it."""
        ones = np.ones(self.output_frames, dtype=np.float32)
        if spread is None or not self.config.adapt_uncertainty:
            return [ones] * len(bodies)
        scales = []
        for body, forecast_m, sigma_m in zip(bodies, positions_m, spread):
            if body.intervals is None:
                body.intervals = IntervalAdaptation(self.config.uncertainty_adaptation,
                                                    self.output_frames, self.frame_period_ns,
                                                    _J)
            scales.append(body.intervals.scale.astype(np.float32))
            body.intervals.remember(body.last_stamp_ns, forecast_m, sigma_m[..., 0])
        return scales

    def _classifier_features(self, bodies: Sequence[_Body], x: np.ndarray, mean_m: np.ndarray,
                             valid: np.ndarray, forecast_features: torch.Tensor) -> np.ndarray:
        """
        Return the classifier's features (B, D) of windows x (B, T, 24, 3) less mean_m (B, 24, 3).

        Those of the forecast's own pass (`forecast_features`) where the
        classifier reads windows normalised as the forecast's are; else one more
        encoder pass on the windows less the mean pose the classifier was
        trained with (models/classifier.normalise_input, as in training).
        """
        clf = self.checkpoint.classifier.config
        if clf.input_mean == 'trial' or (clf.input_mean == 'window'
                                         and self.config.mean_pose == 'window'):
            return forecast_features.numpy()
        taken_m = None  # the mean pose to take off, less the windows' own (as x is)
        if clf.input_mean == 'recent':
            taken_m = np.stack([body.recent.mean_m for body in bodies]) - mean_m
        elif clf.input_mean == 'fixed':
            taken_m = self._fixed_mean_m - mean_m
        elif clf.input_mean == 'heading':  # turns the root-relative poses themselves
            x = x + mean_m[:, None]
            taken_m = np.broadcast_to(self._fixed_mean_m, mean_m.shape)
        own = normalise_input(x, clf.input_mean, taken_m, valid)
        with torch.inference_mode():
            _, feats = self.model.forward_with_features(torch.from_numpy(own), dropout=False)
        return feats[self.checkpoint.classifier_feature].numpy()

    def _classify(self, bodies: Sequence[_Body], features: np.ndarray) -> np.ndarray:
        """Return calibrated probabilities (B, M) of each body's pooled recent features (B, D)."""
        clf = self.checkpoint.classifier
        pooled = []
        for body, feature in zip(bodies, features):
            if body.history is None:
                body.history = FeatureHistory(clf.config.history_s, clf.config.history_pool)
            pooled.append(body.history.push(body.last_stamp_ns, feature))
        with torch.inference_mode():
            return clf.probabilities(torch.from_numpy(np.stack(pooled))).numpy()

    def _actions(self, bodies: Sequence[_Body], probs: Optional[np.ndarray]
                 ) -> List[Optional[label_filter.ActionLabel]]:
        """Return each body's label of calibrated probabilities (B, M), smoothed if configured."""
        if probs is None:
            return [None] * len(bodies)
        clf = self.checkpoint.classifier.config
        out = []
        for body, q in zip(bodies, probs):
            belief = index = None
            if self.config.smooth_labels:
                if body.labels is None:
                    body.labels = label_filter.LabelFilter(len(q) + 1, self.config.label_filter)
                belief = body.labels.update(label_filter.evidence(q, clf.unknown_threshold),
                                            body.last_stamp_ns)
                index = body.labels.index
            out.append(label_filter.action_label(q, self.class_names, clf.unknown_label,
                                                 clf.unknown_threshold, belief, index))
        return out

    @torch.inference_mode()
    def _infer(self, x: torch.Tensor):
        """Run the model on (B, T, 24, 3): (forecast (B, K, 24, 3) float32, feats, spread)."""
        feats = {}
        if self.config.feature_layers or self.config.classify:
            out, feats = self.model.forward_with_features(x, dropout=False)
        else:
            out = self.model(x)
        spread = None
        if self.config.uncertainty_samples:
            _, sigma_m = calibrated_sigma(self.model, x, self.config.uncertainty_samples,
                                          self._spread_calibration)
            # Isotropic per-axis std (B, K, 24), the same on every axis.
            per_axis = sigma_m.unsqueeze(-1).expand(*sigma_m.shape, 3)
            spread = per_axis.numpy().astype(np.float32)  # (B, K, 24, 3)
        return out.numpy(), feats, spread

    def uncertainty_scales(self) -> Dict[str, float]:
        """Return each body's largest sigma scale over its horizon (adapt_uncertainty)."""
        return {b: float(body.intervals.scale.max()) for b, body in self._bodies.items()
                if body.intervals is not None}

    def counters(self) -> Dict[str, int]:
        """Return a copy of the counters: accepted, drop/<reason>, reset_<reason>, forecasts."""
        return dict(self.counts)
