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
Clean motion capture made to look like a camera body tracker's output, seeded.

`degrade(positions_m, fps, TrackerDegradation(...), seed)` returns what the
tracker would report and the truth in the same (tilted) frame.  Per
recording, in this order:

1. Camera tilt: the whole recording (root included) is turned about a
   random horizontal axis by an angle drawn in [0, tilt_max_deg]; truth and
   observation share it (the camera frame is what both are expressed in).
2. Tracker rate: the motion is sampled at `rate_hz` (linear interpolation)
   and, after 3-4, interpolated back to `fps`, as the predictor interpolates
   a 30 Hz stream; the frames past the last tracker sample are cut.
3. Jitter: independent Gaussian noise on every joint of every tracker frame.
   A recording's median bone-length standard deviation is drawn in
   [bone_std_low_m, bone_std_high_m] (Kinect v2: 2-16 mm per recording);
   two joints with per-axis noise sigma give a bone-length std of about
   sigma * sqrt(2), so sigma = that std / sqrt(2).  Distal joints (wrists,
   hands, ankles, feet) get `distal_scale` times the sigma, so the worst
   bones reach about distal_scale times the median (Kinect v2: 14-70 mm).
4. Dropped or inferred joints: each joint of each tracker frame is, with
   probability `lost_fraction`, either dropped (it keeps the tracker's
   previous value for it: a stale joint) or inferred (`inferred_scale`
   times its jitter), one or the other with equal odds.

A frozen config, so training augmentation can reuse it.
"""

from dataclasses import dataclass
from typing import Tuple

from motionte_ros.body import skeleton
from motionte_ros.data import preprocess
import numpy as np

DISTAL_JOINTS: Tuple[str, ...] = ('left_wrist', 'right_wrist', 'left_hand', 'right_hand',
                                  'left_ankle', 'right_ankle', 'left_foot', 'right_foot')


@dataclass(frozen=True)
class TrackerDegradation:
    """How clean motion is degraded to look like a body tracker's (module docstring)."""

    rate_hz: float = 30.0            # the tracker's frame rate; 0 keeps the source rate
    bone_std_low_m: float = 0.002    # a recording's median bone-length std, drawn in
    bone_std_high_m: float = 0.016   # [low, high] metres
    distal_scale: float = 4.0        # jitter of wrists, hands, ankles and feet, x
    lost_fraction: float = 0.05      # joints per frame dropped or inferred
    inferred_scale: float = 3.0      # jitter of an inferred joint, x
    tilt_max_deg: float = 15.0       # camera tilt about a random horizontal axis, at most

    def __post_init__(self):
        """Reject settings that cannot be applied."""
        if not (self.rate_hz >= 0 and 0 <= self.bone_std_low_m <= self.bone_std_high_m
                and self.distal_scale >= 0 and 0 <= self.lost_fraction <= 1
                and self.inferred_scale >= 0 and 0 <= self.tilt_max_deg <= 90):
            raise ValueError(f'invalid tracker degradation {self}')


def tilt_matrix(axis_angle_rad: float, tilt_rad: float) -> np.ndarray:
    """Return the rotation (3, 3) by `tilt_rad` about the horizontal axis at `axis_angle_rad`."""
    axis = np.array([np.cos(axis_angle_rad), np.sin(axis_angle_rad), 0.0])
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(tilt_rad) * k + (1.0 - np.cos(tilt_rad)) * (k @ k)


def degrade(positions_m: np.ndarray, fps: float, config: TrackerDegradation, seed: int
            ) -> Tuple[np.ndarray, np.ndarray]:
    """
    Degrade one recording (F, 24, 3) at `fps`: (observed, truth), both (F', 24, 3) at `fps`.

    `truth` is the clean motion in the tilted frame; F' <= F frames.
    """
    positions_m = np.asarray(positions_m, dtype=np.float64)
    if not (positions_m.ndim == 3 and positions_m.shape[1:] == (skeleton.NUM_JOINTS, 3)):
        raise ValueError(f'expected (F, {skeleton.NUM_JOINTS}, 3) positions, got '
                         f'{positions_m.shape}')
    rng = np.random.default_rng(seed)
    tilt = tilt_matrix(rng.uniform(0.0, 2 * np.pi),
                       np.deg2rad(rng.uniform(0.0, config.tilt_max_deg)))
    truth = positions_m @ tilt.T
    times_s = np.arange(len(truth)) / fps
    rate = config.rate_hz if config.rate_hz > 0 else fps
    tracker_times_s = np.arange(int(np.floor(times_s[-1] * rate + 1e-9)) + 1) / rate
    tracked = preprocess.interpolate_at(times_s, truth, tracker_times_s)   # (K, 24, 3)
    sigma_m = rng.uniform(config.bone_std_low_m, config.bone_std_high_m) / np.sqrt(2.0)
    joint_sigma = np.full(skeleton.NUM_JOINTS, sigma_m)
    joint_sigma[[skeleton.JOINT_INDEX[j] for j in DISTAL_JOINTS]] *= config.distal_scale
    lost = rng.random(tracked.shape[:2]) < config.lost_fraction          # (K, 24)
    dropped = lost & (rng.random(tracked.shape[:2]) < 0.5)
    inferred = lost & ~dropped
    scale = np.where(inferred, config.inferred_scale, 1.0) * joint_sigma  # (K, 24)
    observed = tracked + rng.normal(size=tracked.shape) * scale[..., None]
    for k in range(1, len(observed)):
        observed[k, dropped[k]] = observed[k - 1, dropped[k]]
    keep = times_s <= tracker_times_s[-1] + 1e-9
    observed = preprocess.interpolate_at(tracker_times_s, observed, times_s[keep])
    return observed, truth[keep]
