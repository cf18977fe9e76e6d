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
3. Jitter: Gaussian noise on every joint of every tracker frame, smooth in
   time: white noise low-passed by a Gaussian kernel of `jitter_smoothing_s`
   (standard deviation) and scaled back to its sigma.  Kinect v2's jitter is
   slow: on the recordings of ../shared/data/kinect_v2 the torso joints' median
   second difference at 30 Hz is 0.5-0.9 mm, which white noise of their
   measured bone-length std would make 10-20 mm (0.1 s of smoothing: about
   0.5 mm).  A recording's median bone-length standard deviation is drawn in
   [bone_std_low_m, bone_std_high_m] (Kinect v2: 2-16 mm per recording);
   two joints with per-axis noise sigma give a bone-length std of about
   sigma * sqrt(2), so sigma = that std / sqrt(2).  Distal joints (wrists,
   hands, ankles, feet) get `distal_scale` times the sigma, so the worst
   bones reach about distal_scale times the median (Kinect v2: 14-70 mm).
4. Dropped or inferred joints: each joint of each tracker frame is, with
   probability `lost_fraction`, either dropped (it keeps the tracker's
   previous value for it: a stale joint) or inferred (`inferred_scale`
   times its jitter), one or the other with equal odds.

`degrade_windows` is the same model applied to a batch of normalised
training windows (data/windows.py: root removed per frame, the trial's mean
pose subtracted), the training augmentation `motionte train` uses: every
step is linear in the positions or acts per joint, so it commutes with that
normalisation (a tilt R of a trial turns its mean pose by R too; bone
scaling is linear in the bone vectors, so the scaled trial's mean pose is
the scaled mean pose).  Per window: the tilt and bone-length scales are
drawn; the input frames are sampled at `rate_hz` back from the last frame
(the Predictor's window ends at the newest tracker frame), jittered,
dropped or inferred, and interpolated back; the targets get the tilt and
the scales only (the clean future the model should forecast).  The jitter
is the joint's own minus the pelvis's (root-relative coordinates, where the
tracker's pelvis noise moves every joint); a dropped joint keeps its
previous root-relative value.
"""

from dataclasses import dataclass
from typing import Optional, Tuple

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
    jitter_smoothing_s: float = 0.1  # the jitter's Gaussian low-pass (std, s); 0 = white
    tilt_max_deg: float = 15.0       # camera tilt about a random horizontal axis, at most

    def __post_init__(self):
        """Reject settings that cannot be applied."""
        if not (self.rate_hz >= 0 and 0 <= self.bone_std_low_m <= self.bone_std_high_m
                and self.distal_scale >= 0 and 0 <= self.lost_fraction <= 1
                and self.inferred_scale >= 0 and 0 <= self.tilt_max_deg <= 90
                and self.jitter_smoothing_s >= 0):
            raise ValueError(f'invalid tracker degradation {self}')


def smooth_noise(rng: np.random.Generator, shape: Tuple[int, ...], smoothing_samples: float
                 ) -> np.ndarray:
    """
    Return unit-variance Gaussian noise of `shape`, low-passed along axis 1.

    White noise convolved with a Gaussian kernel of `smoothing_samples`
    (standard deviation, in samples), normalised so that every value keeps
    variance 1; 0 (or under a tenth of a sample) is white noise.
    """
    if smoothing_samples < 0.1:
        return rng.normal(size=shape)
    half = int(np.ceil(4 * smoothing_samples))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / smoothing_samples) ** 2)
    kernel /= np.sqrt(np.sum(kernel ** 2))
    padded = rng.normal(size=shape[:1] + (shape[1] + 2 * half,) + shape[2:])
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1, axis=1)
    return windows @ kernel  # (shape): each sample the kernel's sum over its neighbours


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
    noise = smooth_noise(rng, (1,) + tracked.shape, config.jitter_smoothing_s * rate)[0]
    observed = tracked + noise * scale[..., None]
    for k in range(1, len(observed)):
        observed[k, dropped[k]] = observed[k - 1, dropped[k]]
    keep = times_s <= tracker_times_s[-1] + 1e-9
    observed = preprocess.interpolate_at(tracker_times_s, observed, times_s[keep])
    return observed, truth[keep]


def scale_bones(windows: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """
    Return root-relative poses (b, T, 24, 3) with each bone vector times `scales` (b, 24).

    Linear in the positions (a bone's vector to its parent is scaled and the
    chain summed again from the root), so it applies to normalised windows.
    """
    bones = windows - np.where(np.arange(skeleton.NUM_JOINTS)[:, None] > 0,
                               windows[:, :, np.maximum(skeleton.PARENTS, 0)], 0.0)
    bones = bones * scales[:, None, :, None]
    out = np.empty_like(windows)
    out[:, :, 0] = bones[:, :, 0]
    for j in range(1, skeleton.NUM_JOINTS):  # parents precede children
        out[:, :, j] = out[:, :, skeleton.PARENTS[j]] + bones[:, :, j]
    return out


def degrade_windows(inputs: np.ndarray, targets: np.ndarray, fps: float,
                    config: TrackerDegradation, rng: np.random.Generator,
                    bone_scale: float = 0.0, scales: Optional[np.ndarray] = None
                    ) -> Tuple[np.ndarray, np.ndarray]:
    """
    Degrade normalised windows like a tracker: (inputs, targets), shapes kept, float32.

    inputs (b, T_in, 24, 3) and targets (b, T_out, 24, 3) at `fps`; each
    window's bones are scaled by factors drawn in [1 - bone_scale, 1 +
    bone_scale] (or the given `scales` (b, 24)).  See the module docstring.
    """
    x = np.asarray(inputs, dtype=np.float64)
    y = np.asarray(targets, dtype=np.float64)
    b, t_in = x.shape[:2]
    axes = rng.uniform(0.0, 2 * np.pi, b)
    tilts = np.deg2rad(rng.uniform(0.0, config.tilt_max_deg, b))
    rot = np.stack([tilt_matrix(a, t) for a, t in zip(axes, tilts)])      # (b, 3, 3)
    x = np.einsum('btjk,blk->btjl', x, rot)
    y = np.einsum('btjk,blk->btjl', y, rot)
    if scales is None and bone_scale > 0:
        scales = rng.uniform(1.0 - bone_scale, 1.0 + bone_scale, (b, skeleton.NUM_JOINTS))
    if scales is not None:
        x, y = scale_bones(x, scales), scale_bones(y, scales)
    # Tracker samples back from the last frame, one before frame 0 (extrapolated from
    # frames 0 and 1, as the motion went on before the window).
    if t_in < 2:
        raise ValueError(f'degrade_windows needs at least 2 input frames, got {t_in}')
    step = fps / config.rate_hz if config.rate_hz > 0 else 1.0
    count = int(np.floor((t_in - 1) / step + 1e-9)) + 2
    sample_frames = (t_in - 1) - step * np.arange(count)[::-1]              # (K,) increasing
    left = np.clip(np.floor(sample_frames).astype(int), 0, t_in - 2)
    w = (sample_frames - left)[None, :, None, None]                         # < 0 before 0
    right = left + 1
    tracked = x[:, left] * (1.0 - w) + x[:, right] * w                    # (b, K, 24, 3)
    sigma_m = rng.uniform(config.bone_std_low_m, config.bone_std_high_m, b) / np.sqrt(2.0)
    distal = np.zeros(skeleton.NUM_JOINTS, dtype=bool)
    distal[[skeleton.JOINT_INDEX[j] for j in DISTAL_JOINTS]] = True
    joint_sigma = sigma_m[:, None] * np.where(distal, config.distal_scale, 1.0)  # (b, 24)
    lost = rng.random(tracked.shape[:3]) < config.lost_fraction            # (b, K, 24)
    dropped = lost & (rng.random(tracked.shape[:3]) < 0.5)
    inferred = lost & ~dropped
    scale = np.where(inferred, config.inferred_scale, 1.0) * joint_sigma[:, None, :]
    noise = smooth_noise(rng, tracked.shape, config.jitter_smoothing_s * fps / step
                         ) * scale[..., None]
    observed = tracked + noise - noise[:, :, :1]  # root-relative: the pelvis noise moves all
    for k in range(1, count):
        observed[:, k][dropped[:, k]] = observed[:, k - 1][dropped[:, k]]
    # Back at the frames: each between its two neighbouring samples.
    frames = np.arange(t_in, dtype=np.float64)
    after = np.clip(np.searchsorted(sample_frames, frames - 1e-9), 1, count - 1)
    before = after - 1
    u = ((frames - sample_frames[before]) / (sample_frames[after] - sample_frames[before])
         )[None, :, None, None]
    x = observed[:, before] * (1.0 - u) + observed[:, after] * u
    return x.astype(np.float32), y.astype(np.float32)
