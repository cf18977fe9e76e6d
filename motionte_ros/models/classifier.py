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
The N-50-20-M action classifier on a temporal encoder's features (softmax over classes).

Its config describes it: the class names, the temperature that calibrates
its softmax (fitted on validation, `motionte classifier`), the threshold
below which the calibrated top probability publishes `unknown_label`, and
the temporal context of its input: the feature of every window of the last
`history_s` seconds, pooled (FeatureHistory, the one implementation that
training and the Predictor share), and how the window the encoder reads
for those features is normalised (`input_mean`, normalise_input, shared
the same way).
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import Optional, Sequence, Tuple

from motionte_ros.body import skeleton
import numpy as np
import torch
from torch import nn
import torch.nn.functional as F

NS_PER_S = 1_000_000_000
# How the windows of the history are pooled: their mean; or the mean, then the newest window.
HISTORY_POOLS: Tuple[str, ...] = ('mean', 'mean_last')
# The mean pose subtracted from the classifier's input window: the trial's (offline; online
# the Predictor's own mean), the window's own, the moving mean of the last `recent_mean_s`
# seconds (RecentMeanPose), a fixed one (the training recordings' average mean pose), or,
# 'heading', the window turned about Z to face +X (face_forward) less a fixed pose facing +X.
INPUT_MEANS: Tuple[str, ...] = ('trial', 'window', 'recent', 'fixed', 'heading')
# The joint pairs (left, right) whose horizontal sum gives a window's left-right axis.
LATERAL_PAIRS: Tuple[Tuple[str, str], ...] = (
    ('left_hip', 'right_hip'), ('left_shoulder', 'right_shoulder'))
# Below this length (m) of that axis a window has no heading and is not turned.
MIN_LATERAL_M = 1e-3
FIXED_POSE_MEANS: Tuple[str, ...] = ('fixed', 'heading')  # those with fixed_mean_pose_m


@dataclass(frozen=True)
class ClassifierConfig:
    """Sizes of the action classifier: N inputs -> 50 -> 20 -> M classes."""

    input_units: int = 100                 # N: size of the feature layer it reads
    hidden_units: Tuple[int, ...] = (50, 20)  # sigmoid hidden layers
    num_classes: int = 10                  # M: len(labels.CLASS_NAMES)
    feature: str = 'bottleneck'            # which encoder feature it classifies
    class_names: Tuple[str, ...] = ()      # the M classes; () = the checkpoint's class_names
    temperature: float = 1.0               # logits are divided by it (1 = uncalibrated)
    unknown_threshold: float = 0.0         # calibrated top probability below it: unknown
    unknown_label: str = 'unknown'         # the label published then
    history_s: float = 0.0                 # windows ending this far back are pooled; 0: one
    history_pool: str = 'mean'             # HISTORY_POOLS: how those windows are pooled
    input_mean: str = 'trial'              # INPUT_MEANS: the mean pose its input window lacks
    recent_mean_s: float = 0.0             # 'recent': RecentMeanPose's time constant
    fixed_mean_pose_m: Tuple[float, ...] = ()  # 'fixed', 'heading': that pose (24 x 3, row-major)

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        if not self.history_s >= 0:
            raise ValueError(f'ClassifierConfig: history_s must be >= 0, got {self.history_s}')
        check_input_mean(self.input_mean, self.recent_mean_s, 'ClassifierConfig: ')
        if (self.input_mean in FIXED_POSE_MEANS) != bool(self.fixed_mean_pose_m):
            raise ValueError('ClassifierConfig: fixed_mean_pose_m is needed by input_mean '
                             f'{" and ".join(map(repr, FIXED_POSE_MEANS))} and by no other')
        if self.history_pool not in HISTORY_POOLS:
            raise ValueError(f'ClassifierConfig: history_pool must be one of {HISTORY_POOLS}, '
                             f'got {self.history_pool!r}')
        if self.class_names and len(self.class_names) != self.num_classes:
            raise ValueError(f'ClassifierConfig: {len(self.class_names)} class_names for '
                             f'num_classes={self.num_classes}')
        if not self.temperature > 0:
            raise ValueError(f'ClassifierConfig: temperature must be > 0, got '
                             f'{self.temperature}')
        if not 0.0 <= self.unknown_threshold <= 1.0:
            raise ValueError('ClassifierConfig: unknown_threshold must lie in [0, 1], got '
                             f'{self.unknown_threshold}')


def check_input_mean(input_mean: str, recent_mean_s: float, where: str = '') -> None:
    """Raise ValueError (prefixed by `where`) unless the input normalisation is valid."""
    if input_mean not in INPUT_MEANS:
        raise ValueError(f'{where}input_mean must be one of {INPUT_MEANS}, got {input_mean!r}')
    if input_mean == 'recent' and not recent_mean_s > 0:
        raise ValueError(f"{where}input_mean 'recent' needs recent_mean_s > 0, got "
                         f'{recent_mean_s}')


class RecentMeanPose:
    """
    One body's exponential moving mean pose with a time constant of `time_constant_s`.

    update() blends each observed joint in with weight 1 - exp(-dt / time
    constant), dt the time since the previous frame, so a stream at any rate
    averages the same span; a joint's first observation sets its mean.
    Missing joints keep theirs.
    """

    def __init__(self, time_constant_s: float):
        """Average over about the last `time_constant_s` seconds (> 0)."""
        if not time_constant_s > 0:
            raise ValueError(f'RecentMeanPose: time_constant_s must be > 0, got '
                             f'{time_constant_s}')
        self.time_constant_ns = time_constant_s * NS_PER_S
        self.mean_m: Optional[np.ndarray] = None  # (J, 3) float64
        self._seen: Optional[np.ndarray] = None   # (J,) joints observed at least once
        self._last_ns: Optional[int] = None

    def update(self, stamp_ns: int, pose_m: np.ndarray, valid: Optional[np.ndarray] = None
               ) -> np.ndarray:
        """Blend in one frame's pose (J, 3) with its observed joints (J,); return the mean."""
        pose_m = np.asarray(pose_m, dtype=np.float64)
        valid = np.ones(len(pose_m), bool) if valid is None else np.asarray(valid, bool)
        if self.mean_m is None:
            self.mean_m = np.zeros_like(pose_m)
            self._seen = np.zeros(len(pose_m), bool)
        dt_ns = 0 if self._last_ns is None else max(int(stamp_ns) - self._last_ns, 0)
        rate = np.where(self._seen, -math.expm1(-dt_ns / self.time_constant_ns), 1.0) * valid
        self.mean_m += rate[:, None] * (pose_m - self.mean_m)
        self._seen |= valid
        self._last_ns = int(stamp_ns)
        return self.mean_m


def recent_mean_poses(poses_m: np.ndarray, fps: float, time_constant_s: float) -> np.ndarray:
    """Return the RecentMeanPose (F, J, 3) after each frame of a recording (F, J, 3) at fps."""
    tracker = RecentMeanPose(time_constant_s)
    out = np.empty(np.shape(poses_m), dtype=np.float32)
    for i, pose in enumerate(poses_m):
        out[i] = tracker.update(int(round(i * NS_PER_S / fps)), pose)
    return out


def face_forward(windows: np.ndarray, valid: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Return root-relative windows (B, T, J, 3) turned about Z so each faces +X (left: +Y).

    A window's left-right axis is the horizontal sum of its observed
    LATERAL_PAIRS (left less right joint) over its frames; a window where it
    is shorter than MIN_LATERAL_M (joints missing, a degenerate body) stays
    as it is.  `valid` (B, T, J): observed joints.
    """
    if valid is None:
        valid = np.ones(windows.shape[:3], dtype=bool)
    axis = np.zeros((windows.shape[0], 2))
    for left, right in LATERAL_PAIRS:
        li, ri = skeleton.JOINT_INDEX[left], skeleton.JOINT_INDEX[right]
        both = (valid[:, :, li] & valid[:, :, ri])[..., None]
        axis += ((windows[:, :, li, :2] - windows[:, :, ri, :2]) * both).sum(axis=1)
    norm = np.hypot(axis[:, 0], axis[:, 1])
    turn = norm >= MIN_LATERAL_M
    # The rotation taking the axis to +Y: cos = ay / |a|, sin = ax / |a| (none: cos 1, sin 0).
    norm = np.where(turn, norm, 1.0)
    c = np.where(turn, axis[:, 1] / norm, 1.0)
    s = np.where(turn, axis[:, 0] / norm, 0.0)
    x, y = windows[..., 0], windows[..., 1]
    cb, sb = c[:, None, None], s[:, None, None]
    out = np.empty_like(windows)
    out[..., 0] = cb * x - sb * y
    out[..., 1] = sb * x + cb * y
    out[..., 2] = windows[..., 2]
    return out


def normalise_input(windows: np.ndarray, input_mean: str, mean_m=None,
                    valid: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Return windows (B, T, J, 3) less the mean pose `input_mean` names: the classifier's input.

    The windows are root-relative poses less any constant (per window and
    joint) mean pose, `mean_m` (B, J, 3) the mean pose to take off ('recent':
    the RecentMeanPose, 'fixed': the fixed pose) less the same constant, which
    cancels.  'trial': unchanged; 'window': less the mean over the window's
    frames; 'recent' and 'fixed': less `mean_m`.  'heading' turns the
    window (face_forward), so nothing may be taken off: the windows are the
    root-relative poses themselves and `mean_m` is the fixed pose facing +X.
    `valid` (B, T, J): observed joints; only they enter the window's mean and
    heading, the others are zero in the result (the Predictor's missing joints).
    """
    assert windows.ndim == 4 and windows.shape[-1] == 3, \
        f'expected windows (B, T, J, 3), got {windows.shape}'
    if input_mean == 'trial':
        return windows
    if valid is None:
        valid = np.ones(windows.shape[:3], dtype=bool)
    if input_mean == 'window':
        counts = np.maximum(valid.sum(axis=1), 1)[..., None]  # (B, J, 1)
        mean = (windows * valid[..., None]).sum(axis=1) / counts  # (B, J, 3)
    else:
        mean = np.asarray(mean_m)
        assert mean.shape == (windows.shape[0],) + windows.shape[2:], \
            f'expected mean poses {(windows.shape[0],) + windows.shape[2:]}, got ' \
            f'{mean.shape}'
    if input_mean == 'heading':
        windows = face_forward(windows, valid)
    return ((windows - mean[:, None]) * valid[..., None]).astype(windows.dtype)


class ActionClassifier(nn.Module):
    """Fully connected sigmoid classifier returning logits (B, M); softmax gives probabilities."""

    def __init__(self, config: ClassifierConfig):
        super().__init__()
        self.config = config
        sizes = (config.input_units,) + tuple(config.hidden_units)
        layers = []
        for a, b in zip(sizes[:-1], sizes[1:]):
            layers += [nn.Linear(a, b), nn.Sigmoid()]
        layers.append(nn.Linear(sizes[-1], config.num_classes))
        self.net = nn.Sequential(*layers)
        # Bottleneck units are linear and unbounded: standardise them with the
        # training features' statistics (set by the trainer, saved in the state).
        self.register_buffer('feature_mean', torch.zeros(config.input_units))
        self.register_buffer('feature_std', torch.ones(config.input_units))

    def set_feature_statistics(self, features: torch.Tensor) -> None:
        """Standardise inputs with the mean and std of training features (B, N)."""
        self.feature_mean.copy_(features.mean(dim=0))
        self.feature_std.copy_(features.std(dim=0).clamp_min(1e-6))

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        """Map features (B, N) to class logits (B, M)."""
        if not (features.dim() == 2 and features.shape[1] == self.config.input_units):
            raise ValueError(f'expected features (B, {self.config.input_units}), got '
                             f'{tuple(features.shape)}')
        return self.net((features - self.feature_mean) / self.feature_std)

    def probabilities(self, features: torch.Tensor) -> torch.Tensor:
        """Return the calibrated softmax over classes (logits / temperature), (B, M)."""
        return torch.softmax(self.forward(features) / self.config.temperature, dim=-1)


class FeatureHistory:
    """
    One body's recent encoder features, kept by time, pooled into the classifier's input.

    push() adds a window's feature (D,) at its stamp and returns the pool of
    every window with a stamp in (stamp - history_s, stamp]: their mean
    (D,), or for 'mean_last' the mean then the newest feature (2 D,).
    Kept by time, not by count, so a stream at any window rate pools the
    same span.  Stamps must increase (a new history after a reset).
    """

    def __init__(self, history_s: float = 0.0, pool: str = 'mean'):
        """Pool the windows of the last `history_s` seconds with `pool` (HISTORY_POOLS)."""
        if pool not in HISTORY_POOLS:
            raise ValueError(f'history pool must be one of {HISTORY_POOLS}, got {pool!r}')
        self.history_ns = int(round(history_s * NS_PER_S))
        self.pool = pool
        self._stamps_ns: deque = deque()
        self._features: deque = deque()
        self._sum: Optional[np.ndarray] = None  # float64 sum of the kept features

    def push(self, stamp_ns: int, feature: np.ndarray) -> np.ndarray:
        """Add one window's feature (D,) at `stamp_ns`; return the pooled input (float32)."""
        feature = np.asarray(feature, dtype=np.float64).reshape(-1)
        if self._stamps_ns and stamp_ns <= self._stamps_ns[-1]:
            raise ValueError(f'FeatureHistory: stamp {stamp_ns} ns is not after '
                             f'{self._stamps_ns[-1]} ns')
        while self._stamps_ns and self._stamps_ns[0] <= stamp_ns - self.history_ns:
            self._stamps_ns.popleft()
            self._sum -= self._features.popleft()
        if not self._stamps_ns:
            self._sum = np.zeros_like(feature)  # no drift carried across an emptied history
        self._stamps_ns.append(int(stamp_ns))
        self._features.append(feature)
        self._sum += feature
        mean = self._sum / len(self._features)
        pooled = mean if self.pool == 'mean' else np.concatenate([mean, feature])
        return pooled.astype(np.float32)


def pool_history(stamps_ns: np.ndarray, features: np.ndarray, history_s: float = 0.0,
                 pool: str = 'mean') -> np.ndarray:
    """Return the pooled inputs (N, D or 2 D) of one stream's features (N, D) at stamps (N,)."""
    features = np.asarray(features)
    assert features.ndim == 2 and len(features) == len(stamps_ns), \
        f'expected (N, D) features and N stamps, got {features.shape} and {len(stamps_ns)}'
    history = FeatureHistory(history_s, pool)
    width = features.shape[1] * (1 if pool == 'mean' else 2)
    out = np.empty((len(features), width), dtype=np.float32)
    for i, (stamp, feature) in enumerate(zip(stamps_ns, features)):
        out[i] = history.push(int(stamp), feature)
    return out


def fit_classifier(features: np.ndarray, labels: np.ndarray, num_classes: int,
                   hidden_units: Tuple[int, ...] = (50, 20), epochs: int = 40,
                   lr: float = 3e-3, batch_size: int = 256, seed: int = 0,
                   feature: str = 'bottleneck', class_names: Sequence[str] = (),
                   outliers: Optional[np.ndarray] = None, outlier_weight: float = 0.0
                   ) -> ActionClassifier:
    """
    Train an N-50-20-M classifier on features (N, D) with class-balanced cross-entropy.

    `outliers` (N_o, D): features of motions in none of the classes; with
    outlier_weight > 0 their cross-entropy to the uniform distribution is
    added (outlier exposure, Hendrycks et al. 2019), so such motion gets a
    low top probability and can be published as unknown.
    """
    assert features.ndim == 2 and len(features) == len(labels) > 1, \
        f'expected (N, D) features and N labels, got {features.shape} and {len(labels)}'
    assert labels.min() >= 0 and labels.max() < num_classes, \
        f'labels must lie in 0..{num_classes - 1}'
    torch.manual_seed(seed)
    x = torch.from_numpy(np.ascontiguousarray(features, dtype=np.float32))
    y = torch.from_numpy(np.asarray(labels, dtype=np.int64))
    clf = ActionClassifier(ClassifierConfig(input_units=x.shape[1], hidden_units=hidden_units,
                                            num_classes=num_classes, feature=feature,
                                            class_names=tuple(class_names)))
    clf.set_feature_statistics(x)
    counts = torch.bincount(y, minlength=num_classes).float()
    # Classes absent from training get weight 0; the others weigh the same in total.
    weight = torch.where(counts > 0, counts.sum() / (counts.clamp_min(1) * (counts > 0).sum()),
                         torch.zeros_like(counts))
    use_outliers = outliers is not None and len(outliers) > 0 and outlier_weight > 0
    if use_outliers:
        x_out = torch.from_numpy(np.ascontiguousarray(outliers, dtype=np.float32))
    optimizer = torch.optim.Adam(clf.parameters(), lr=lr)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        perm = torch.randperm(len(x), generator=gen)
        steps = range(0, len(perm), batch_size)
        if use_outliers:  # one outlier batch beside each batch of the classes
            perm_out = torch.randint(len(x_out), (len(steps), batch_size), generator=gen)
        for step, i in enumerate(steps):
            idx = perm[i:i + batch_size]
            loss = F.cross_entropy(clf(x[idx]), y[idx], weight=weight)
            if use_outliers:
                log_p = torch.log_softmax(clf(x_out[perm_out[step]]), dim=-1)
                loss = loss - outlier_weight * log_p.mean()
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
    return clf.eval()
