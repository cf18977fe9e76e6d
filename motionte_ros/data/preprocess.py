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
Preprocessing: resampling, root removal and per-trial mean-pose normalisation.

The one implementation of resampling in the package; the dataset and the
online predictor both call it.  Time is always axis 0.
"""

from fractions import Fraction
from typing import Tuple

import numpy as np

# Largest denominator tried when turning a rate ratio into up/down factors.
_MAX_RATIO_DENOMINATOR = 1000


def resample(positions: np.ndarray, fps_in: float, fps_out: float) -> np.ndarray:
    """
    Resample a sequence (F, ...) from `fps_in` to `fps_out` along time.

    Downsampling (e.g. 120 -> 60 Hz) low-passes below the new Nyquist rate
    and decimates (scipy.signal.resample_poly, ends extended smoothly so a
    trend such as the root's walk does not ring).  Upsampling (25, 30, 50 ->
    60 Hz) interpolates linearly, so the original samples are kept where the
    two time grids meet.  Output frame k is at time k / fps_out.
    """
    positions = np.asarray(positions)
    if not (fps_in > 0 and fps_out > 0):
        raise ValueError(f'frame rates must be positive, got {fps_in}, {fps_out}')
    if not (positions.ndim >= 1 and positions.shape[0] >= 1):
        raise ValueError(f'expected (F, ...) with F >= 1, got {positions.shape}')
    if fps_in == fps_out:
        return positions.copy()
    num_frames = positions.shape[0]
    if fps_out < fps_in:
        ratio = Fraction(fps_out / fps_in).limit_denominator(_MAX_RATIO_DENOMINATOR)
        if num_frames < 2:
            return positions[:1].copy()
        # Imported here: scipy.signal costs the predictor node, which only
        # interpolates, 0.6 s of start-up and ~90 MB of memory.
        from scipy import signal
        out = signal.resample_poly(positions.astype(np.float64), ratio.numerator,
                                   ratio.denominator, axis=0, padtype='smooth')
        return out.astype(positions.dtype if positions.dtype.kind == 'f' else np.float64)
    duration_s = (num_frames - 1) / fps_in
    count = int(np.floor(duration_s * fps_out + 1e-9)) + 1
    query_s = np.arange(count) / fps_out
    return interpolate_at(np.arange(num_frames) / fps_in, positions, query_s)


def interpolate_at(times_s: np.ndarray, positions: np.ndarray,
                   query_times_s: np.ndarray) -> np.ndarray:
    """
    Linearly interpolate samples (F, ...) taken at increasing `times_s` (F,) at query times.

    Queries outside [times_s[0], times_s[-1]] raise ValueError: extrapolating
    motion is prediction, not preprocessing.
    """
    times_s = np.asarray(times_s, dtype=np.float64)
    query_times_s = np.asarray(query_times_s, dtype=np.float64)
    positions = np.asarray(positions)
    if times_s.ndim != 1 or positions.shape[:1] != times_s.shape:
        raise ValueError(f'expected one time per sample, got {times_s.shape} times for '
                         f'{positions.shape} samples')
    if times_s.size == 0:
        raise ValueError('no samples to interpolate')
    if np.any(np.diff(times_s) <= 0):
        raise ValueError('sample times must be strictly increasing')
    eps = 1e-9 * max(1.0, abs(times_s[-1]))
    if query_times_s.size and (query_times_s.min() < times_s[0] - eps
                               or query_times_s.max() > times_s[-1] + eps):
        raise ValueError(f'query times [{query_times_s.min()}, {query_times_s.max()}] s '
                         f'outside the samples [{times_s[0]}, {times_s[-1]}] s')
    if times_s.size == 1:
        return np.repeat(positions[:1], query_times_s.size, axis=0).astype(np.float64)
    left, right, weight = interpolation_weights(times_s, query_times_s)
    weight = weight.reshape((-1,) + (1,) * (positions.ndim - 1))
    return (1.0 - weight) * positions[left] + weight * positions[right]


def interpolation_weights(times_s: np.ndarray, query_times_s: np.ndarray
                          ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return (left, right, weight), each (Q,): query q is (1 - w) x[left] + w x[right].

    The unchecked core of interpolate_at, for callers whose times are already
    known to be strictly increasing (the predictor's ring buffers): queries
    outside the samples are clamped to the nearest end.
    """
    if times_s.size == 1:
        zeros = np.zeros(query_times_s.shape, dtype=np.intp)
        return zeros, zeros, np.zeros(query_times_s.shape)
    right = np.clip(np.searchsorted(times_s, query_times_s, side='right'), 1, times_s.size - 1)
    left = right - 1
    weight = (query_times_s - times_s[left]) / (times_s[right] - times_s[left])
    return left, right, np.clip(weight, 0.0, 1.0)


def remove_root(positions_m: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Subtract the pelvis per frame: (centred (F, J, 3), root_m (F, 3)); rotation is kept."""
    if not (positions_m.ndim == 3 and positions_m.shape[-1] == 3):
        raise ValueError(f'expected (F, J, 3) positions, got {positions_m.shape}')
    root_m = positions_m[:, 0].copy()  # (F, 3)
    return positions_m - root_m[:, None], root_m


def normalize(positions_m: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Remove the root and the trial's mean pose: (normalised (F, J, 3), root_m, mean_pose_m).

    `denormalize(normalised, root_m, mean_pose_m)` undoes it exactly.
    """
    centred, root_m = remove_root(positions_m)
    mean_pose_m = centred.mean(axis=0)  # (J, 3)
    return centred - mean_pose_m, root_m, mean_pose_m


def denormalize(normalized: np.ndarray, root_m, mean_pose_m: np.ndarray) -> np.ndarray:
    """
    Add back the mean pose (J, 3) and, unless `root_m` is None, the root (F, 3).

    Works on any leading shape (..., J, 3); `root_m` broadcasts as (..., 3).
    """
    normalized = np.asarray(normalized)
    if not (mean_pose_m.shape == normalized.shape[-2:]):
        raise ValueError(f'mean pose {mean_pose_m.shape} does not match poses {normalized.shape}')
    out = normalized + mean_pose_m
    if root_m is not None:
        out = out + np.asarray(root_m)[..., None, :]
    return out
