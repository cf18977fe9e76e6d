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
Where the pelvis goes: the root motion added to the pose forecast about the root.

Three root motions (`ROOT_MOTIONS`): 'held' keeps the pelvis where it was
last seen, 'constant_velocity' moves it on at its velocity over the last
`lag` frames, and 'learned' forecasts it with a `TrajectoryModel`, a ridge
regression from the observed window to the pelvis's future horizontal
displacement, height change and heading change, in the body's own ground
frame (Z up, X the way the body faces at the window's last frame), so one
model serves every direction.  Its inputs are the pelvis displacements and
heading changes over a few lags and, optionally, the last root-relative pose
and its recent change, both turned to face +X.  The model is plain data
(lists of numbers) kept in a checkpoint's `extra['trajectory']`
(training/trajectory.py fits it), with its validation residuals per horizon
(`sigma_m`), the pelvis's own spread added to the published uncertainty.

Numpy, and torch for the one matrix product (torch's thread setting holds; numpy's
BLAS would spread a 10-body product over every core of a busy host, 5-10 times
slower): the online predictor and the offline scoring share it.
"""

from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

from motionte_ros.body import skeleton
from motionte_ros.models.classifier import LATERAL_PAIRS, MIN_LATERAL_M
import numpy as np
import torch

ROOT_MOTIONS: Tuple[str, ...] = ('learned', 'held', 'constant_velocity')
FORMAT = 'motionte_trajectory'
FORMAT_VERSION = 1
_LEFT = np.array([skeleton.JOINT_INDEX[a] for a, _ in LATERAL_PAIRS])
_RIGHT = np.array([skeleton.JOINT_INDEX[b] for _, b in LATERAL_PAIRS])


@dataclass(frozen=True)
class TrajectoryConfig:
    """Which features the trajectory model reads and how strongly its fit is regularised."""

    input_frames: int = 10                   # newest frames of the window read (<= the model's)
    lags: Tuple[int, ...] = (1, 3, 6, 9)     # frames back of each displacement and heading change
    heading_frames: int = 3                  # newest frames whose lateral axis gives the heading
    pose: bool = True                        # read the last pose and its change (facing +X)
    ridge: float = 10.0                      # L2 weight on the standardised root features
    pose_ridge: float = 1000.0               # L2 weight on the standardised pose features
    rotate_pose: bool = False                # turn the pose forecast by the heading change
    # Scale the pose features by the pelvis's speed over the longest lag (m/s): a still
    # pelvis is then forecast from its own motion alone, whatever the pose looks like.
    gate_pose: bool = False

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        if not (self.lags and min(self.lags) >= 1 and max(self.lags) < self.input_frames):
            raise ValueError(f'TrajectoryConfig: lags {self.lags} must be in 1..input_frames-1 '
                             f'({self.input_frames - 1})')
        if not (1 <= self.heading_frames <= self.input_frames and self.ridge >= 0
                and self.pose_ridge >= 0):
            raise ValueError('TrajectoryConfig: heading_frames must be in 1..input_frames and '
                             'ridge, pose_ridge >= 0')


def wrap_rad(angle: np.ndarray) -> np.ndarray:
    """Return angles wrapped to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def lateral_axis(relative_m: np.ndarray) -> np.ndarray:
    """Return the horizontal left-right axis (..., 2) of root-relative poses (..., J, 3)."""
    return (relative_m[..., _LEFT, :2] - relative_m[..., _RIGHT, :2]).sum(axis=-2)


def heading_rad(lateral: np.ndarray) -> np.ndarray:
    """Return the heading (...,) of lateral axes (..., 2): 0 faces +X, pi/2 faces +Y."""
    return np.arctan2(-lateral[..., 0], lateral[..., 1])


def rotate_z(vectors: np.ndarray, angle_rad: np.ndarray) -> np.ndarray:
    """Turn vectors (..., 3) or (..., 2) about Z by angle_rad, broadcast over the leading axes."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    x, y = vectors[..., 0], vectors[..., 1]
    first = c * x - s * y
    # Written into one array: two concatenations cost more than the rotation (node, per forecast).
    turned = np.empty(first.shape + vectors.shape[-1:], np.result_type(first, vectors[..., 2:]))
    turned[..., 0] = first
    turned[..., 1] = s * x + c * y
    turned[..., 2:] = vectors[..., 2:]
    return turned


def held(roots_m: np.ndarray, output_frames: int) -> np.ndarray:
    """Return the last observed pelvis (B, T, 3) repeated over output_frames, (B, K, 3)."""
    return np.repeat(roots_m[:, -1:], output_frames, axis=1)


def constant_velocity(roots_m: np.ndarray, output_frames: int, lag: int) -> np.ndarray:
    """Return the pelvis moved on at its velocity over the last `lag` frames, (B, K, 3)."""
    lag = int(np.clip(lag, 1, roots_m.shape[1] - 1))
    velocity = (roots_m[:, -1] - roots_m[:, -1 - lag]) / lag  # (B, 3) per frame
    steps = np.arange(1, output_frames + 1)
    return roots_m[:, -1:] + steps[None, :, None] * velocity[:, None]


def window_heading(relative_m: np.ndarray, heading_frames: int) -> np.ndarray:
    """Return each window's heading (B,) over its newest frames, 0 where the axis vanishes."""
    axis = lateral_axis(relative_m[:, -heading_frames:]).sum(axis=1)  # (B, 2)
    ok = np.hypot(axis[:, 0], axis[:, 1]) >= MIN_LATERAL_M
    return np.where(ok, heading_rad(axis), 0.0)


def features(config: TrajectoryConfig, roots_m: np.ndarray, relative_m: np.ndarray
             ) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the feature rows (B, F) and headings (B,) of roots (B, T, 3) and poses (B, T, J, 3).

    `relative_m` holds root-relative poses (the mean pose added back); only
    the newest `config.input_frames` frames are read.
    """
    roots_m = np.asarray(roots_m, dtype=np.float64)[:, -config.input_frames:]
    relative_m = np.asarray(relative_m, dtype=np.float64)[:, -config.input_frames:]
    heading = window_heading(relative_m, config.heading_frames)  # (B,)
    # All lags at once, on the frames they read only (the node runs this per forecast).
    lags = np.array(config.lags)
    read = [-1 - lag for lag in config.lags] + [-1]                # each lag's frame, the last
    frame_heading = heading_rad(lateral_axis(relative_m[:, read]))  # (B, L + 1)
    last = roots_m[:, -1]
    moved = rotate_z(last[:, None] - roots_m[:, read[:-1]], -heading[:, None]) / lags[:, None]
    turned = wrap_rad(frame_heading[:, -1:] - frame_heading[:, :-1]) / lags  # (B, L)
    # Per lag: its move (3) per frame, then its heading change per frame.
    parts = [np.concatenate([moved, turned[..., None]], axis=2).reshape(len(last), -1)]
    if config.pose:
        lag = max(config.lags)
        facing = rotate_z(relative_m[:, [-1 - lag, -1]], -heading[:, None, None])
        pose = np.concatenate([facing[:, -1].reshape(len(last), -1),
                               (facing[:, -1] - facing[:, 0]).reshape(len(last), -1)
                               / lag], axis=1)
        if config.gate_pose:
            speed = np.hypot(*(last - roots_m[:, -1 - lag])[:, :2].T) / lag  # m per frame
            pose = pose * speed[:, None]
        parts.append(pose)
    return np.concatenate(parts, axis=1), heading


def targets(roots_m: np.ndarray, relative_m: np.ndarray, future_roots_m: np.ndarray,
            future_relative_m: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Return the rows fitted (B, 4K): future pelvis moves (facing +X) and heading changes."""
    moved = rotate_z(future_roots_m - roots_m[:, -1:], -heading[:, None])  # (B, K, 3)
    future = heading_rad(lateral_axis(future_relative_m))                 # (B, K)
    turned = np.unwrap(np.concatenate([heading[:, None], future], axis=1), axis=1)
    return np.concatenate([moved.reshape(len(moved), -1), turned[:, 1:] - heading[:, None]],
                          axis=1)


class TrajectoryModel:
    """The learned root motion: a ridge regression on standardised window features."""

    def __init__(self, config: TrajectoryConfig, output_frames: int, fps: float,
                 mean: np.ndarray, scale: np.ndarray, weights: np.ndarray,
                 sigma_m: Optional[np.ndarray] = None, info: Optional[Dict[str, Any]] = None):
        """Wrap fitted arrays: feature mean and scale (F,), weights (F + 1, 4K), sigma (K, 3)."""
        self.config = config
        self.output_frames = int(output_frames)
        self.fps = float(fps)
        self.mean = np.asarray(mean, dtype=np.float64)
        self.scale = np.asarray(scale, dtype=np.float64)
        self.weights = np.asarray(weights, dtype=np.float64)
        if self.weights.shape != (self.mean.size + 1, 4 * self.output_frames):
            raise ValueError(f'trajectory weights {self.weights.shape} do not fit '
                             f'{self.mean.size} features and {self.output_frames} frames')
        self._weights_t = torch.from_numpy(self.weights.astype(np.float32))
        self.sigma_m = (np.zeros((self.output_frames, 3)) if sigma_m is None
                        else np.asarray(sigma_m, dtype=np.float64).reshape(-1, 3))
        self.info = dict(info or {})

    def predict(self, roots_m: np.ndarray, relative_m: np.ndarray
                ) -> Tuple[np.ndarray, np.ndarray]:
        """Return future pelvis positions (B, K, 3) and heading changes (B, K) of windows."""
        x, heading = features(self.config, roots_m, relative_m)
        z = np.concatenate([(x - self.mean) / self.scale, np.ones((len(x), 1))], axis=1)
        with torch.inference_mode():
            out = (torch.from_numpy(z.astype(np.float32)) @ self._weights_t).double().numpy()
        k = self.output_frames
        moved = rotate_z(out[:, :3 * k].reshape(len(x), k, 3), heading[:, None])
        last = np.asarray(roots_m, dtype=np.float64)[:, -1:]
        return last + moved, out[:, 3 * k:]

    def to_extra(self) -> Dict[str, Any]:
        """Return the model as plain data for a checkpoint's extra['trajectory']."""
        from dataclasses import asdict
        return {'format': FORMAT, 'format_version': FORMAT_VERSION,
                'config': {k: (list(v) if isinstance(v, tuple) else v)
                           for k, v in asdict(self.config).items()},
                'output_frames': self.output_frames, 'fps': self.fps,
                'mean': self.mean.tolist(), 'scale': self.scale.tolist(),
                'weights': self.weights.tolist(), 'sigma_m': self.sigma_m.tolist(),
                'info': self.info}

    @classmethod
    def from_extra(cls, blob: Dict[str, Any]) -> 'TrajectoryModel':
        """Rebuild a model from to_extra()'s data; raise ValueError if it is not one."""
        if not (isinstance(blob, dict) and blob.get('format') == FORMAT
                and blob.get('format_version') == FORMAT_VERSION):
            raise ValueError(f'not a {FORMAT} version {FORMAT_VERSION} entry')
        values = dict(blob['config'])
        values['lags'] = tuple(values['lags'])
        return cls(TrajectoryConfig(**values), blob['output_frames'], blob['fps'],
                   np.array(blob['mean']), np.array(blob['scale']), np.array(blob['weights']),
                   np.array(blob['sigma_m']), blob.get('info'))


def of_checkpoint(checkpoint) -> Optional[TrajectoryModel]:
    """Return the trajectory model kept in a LoadedCheckpoint's extra, or None."""
    blob = (getattr(checkpoint, 'extra', None) or {}).get('trajectory')
    return None if blob is None else TrajectoryModel.from_extra(blob)


def fit(config: TrajectoryConfig, roots_m: np.ndarray, relative_m: np.ndarray,
        future_roots_m: np.ndarray, future_relative_m: np.ndarray, fps: float,
        info: Optional[Dict[str, Any]] = None) -> TrajectoryModel:
    """Fit the ridge regression on windows (B, T, ...) and their futures (B, K, ...)."""
    x, heading = features(config, roots_m, relative_m)
    y = targets(np.asarray(roots_m, dtype=np.float64), relative_m, future_roots_m,
                future_relative_m, heading)
    mean, scale = x.mean(axis=0), x.std(axis=0)
    scale = np.where(scale > 1e-9, scale, 1.0)
    z = np.concatenate([(x - mean) / scale, np.ones((len(x), 1))], axis=1)
    root_features = 4 * len(config.lags)  # the pose features follow them
    penalty = np.diag(np.r_[np.full(root_features, config.ridge),
                            np.full(x.shape[1] - root_features, config.pose_ridge), 0.0])
    weights = np.linalg.solve(z.T @ z + penalty, z.T @ y)
    return TrajectoryModel(config, future_roots_m.shape[1], fps, mean, scale, weights,
                           info=info)


def residual_sigma_m(predicted_m: np.ndarray, true_m: np.ndarray) -> np.ndarray:
    """Return the per-axis std (K, 3) of pelvis errors (B, K, 3): X and Y pooled, then Z."""
    error = np.asarray(predicted_m) - np.asarray(true_m)
    horizontal = np.sqrt(0.5 * (error[..., :2] ** 2).sum(axis=-1).mean(axis=0))
    vertical = np.sqrt((error[..., 2] ** 2).mean(axis=0))
    return np.stack([horizontal, horizontal, vertical], axis=1)


def forecast_roots(root_motion: str, roots_m: np.ndarray, relative_m: np.ndarray,
                   output_frames: int, lag: int, model: Optional[TrajectoryModel] = None
                   ) -> Tuple[np.ndarray, Optional[np.ndarray]]:
    """Return a root motion's future pelvis (B, K, 3) and heading change (B, K) or None."""
    if root_motion == 'held':
        return held(roots_m, output_frames), None
    if root_motion == 'constant_velocity':
        return constant_velocity(roots_m, output_frames, lag), None
    if root_motion != 'learned':
        raise ValueError(f'root_motion must be one of {ROOT_MOTIONS}, got {root_motion!r}')
    if model is None:
        raise ValueError("root_motion 'learned' needs a checkpoint with a trajectory model "
                         '(motionte trajectory fit); or set root_motion held|constant_velocity')
    return model.predict(roots_m, relative_m)


def turn_poses(relative_m: np.ndarray, turned_rad: Optional[np.ndarray]) -> np.ndarray:
    """Return root-relative forecasts (B, K, J, 3) turned about Z by heading changes (B, K)."""
    if turned_rad is None:
        return relative_m
    return rotate_z(relative_m, np.asarray(turned_rad)[..., None])


def global_positions(relative_m: np.ndarray, roots_m: np.ndarray,
                     turned_rad: Optional[np.ndarray] = None,
                     rotate_pose: bool = False) -> np.ndarray:
    """Return positions (B, K, J, 3) in the fixed frame: the pose (turned if asked) + pelvis."""
    pose = turn_poses(relative_m, turned_rad) if rotate_pose else relative_m
    return pose + np.asarray(roots_m)[:, :, None]
