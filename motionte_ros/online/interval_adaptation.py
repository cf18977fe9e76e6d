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
Per-body online recalibration of the forecast's sigma from its own past errors.

The stored calibration (models/uncertainty.SpreadCalibration) is fitted on
other people; a person whose motion is harder to forecast for its spread
gets intervals that are too short.  Once the future of a forecast has been
observed, its error is known, so each body keeps a few recent forecasts and
scores every new observed frame against them: the share of coordinates
outside the current `scale_t * sigma` steers log(scale_t) towards the level
that +-1 sigma states (68.27%), an online quantile estimate (adaptive
conformal inference, Gibbs and Candes 2021).  log(scale_t) is a shared term,
moved by every scored forecast, plus one per band of horizon frames, moved
by the forecasts read in that band: the shared term follows a person
quickly, the bands the way their errors grow with the horizon.  The
published sigma is `scale_t * sigma`; the stated p-intervals stay `k_p,t *
sigma` with it, so every level moves with the one tracked.  Errors are
root-relative: sigma describes the pose about the root, not the root's own
motion.  Numpy only.
"""

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np

GAUSSIAN_1SD = math.erf(1 / math.sqrt(2))  # 0.6827: the level of +-1 published sigma
NS_PER_S = 1_000_000_000


def due_slot(stamps_ns: np.ndarray, used: np.ndarray, last_kept_ns: Optional[int],
             stamp_ns: int, interval_s: float) -> Optional[int]:
    """
    Return the slot to keep a forecast stamped `stamp_ns` in, or None if one was kept too lately.

    A forecast is kept at most every `interval_s` (with a quarter of slack
    for jittered stamps), in a free slot, else in the oldest one's.
    """
    if last_kept_ns is not None and stamp_ns - last_kept_ns < 0.75 * interval_s * NS_PER_S:
        return None
    return int(np.argmin(np.where(used, stamps_ns, np.iinfo(np.int64).min)))


@dataclass(frozen=True)
class IntervalAdaptationConfig:
    """How fast and how far each body's sigma scale follows its forecasts' errors."""

    # Chosen on the validation split with bench/bench_coverage.py (docs/representation.md).
    gain_per_s: float = 4.8              # d log(scale) / dt per unit of miss rate, shared term
    horizon_gain_per_s: float = 1.2      # the same for each band's term
    horizon_bands: int = 10              # bands of equally many horizon frames
    target_coverage: float = GAUSSIAN_1SD  # share of coordinates within +-scale * sigma
    sample_interval_s: float = 0.1       # a forecast is kept for scoring at most this often
    max_factor: float = 4.0              # the scale stays within [1 / this, this]

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        checks = [(self.gain_per_s >= 0, 'gain_per_s must be >= 0'),
                  (self.horizon_gain_per_s >= 0, 'horizon_gain_per_s must be >= 0'),
                  (self.horizon_bands >= 1, 'horizon_bands must be >= 1'),
                  (0 < self.target_coverage < 1, 'target_coverage must lie in (0, 1)'),
                  (self.sample_interval_s > 0, 'sample_interval_s must be > 0'),
                  (self.max_factor >= 1, 'max_factor must be >= 1')]
        for ok, message in checks:
            if not ok:
                raise ValueError(f'IntervalAdaptationConfig: {message}')


class IntervalAdaptation:
    """One body's sigma scale and the recent forecasts it is scored on."""

    def __init__(self, config: IntervalAdaptationConfig, output_frames: int,
                 frame_period_ns: int, num_joints: int):
        """Hold forecasts of `output_frames` frames `frame_period_ns` apart."""
        self.config = config
        self.frame_period_ns = int(frame_period_ns)
        horizon_ns = output_frames * self.frame_period_ns
        capacity = int(math.ceil(horizon_ns / (config.sample_interval_s * NS_PER_S))) + 2
        self.stamps_ns = np.zeros(capacity, dtype=np.int64)
        self.used = np.zeros(capacity, dtype=bool)
        self.forecasts_m = np.zeros((capacity, output_frames, num_joints, 3), np.float32)
        self.sigmas_m = np.ones((capacity, output_frames, num_joints), np.float32)
        self.log_shared = 0.0
        bands = min(config.horizon_bands, output_frames)
        self.band_of_frame = np.arange(output_frames) * bands // output_frames  # (K,)
        self.log_band = np.zeros(bands)
        self.scored = 0          # observed frames that moved the scale
        self._last_kept_ns: Optional[int] = None
        self._last_observed_ns: Optional[int] = None
        self._limit = math.log(config.max_factor)

    @property
    def scale(self) -> np.ndarray:
        """Return the factor (K,) on the stored calibration's sigma, per horizon frame."""
        log_scale = np.clip(self.log_shared + self.log_band[self.band_of_frame],
                            -self._limit, self._limit)
        return np.exp(log_scale)

    def remember(self, stamp_ns: int, forecast_m: np.ndarray, sigma_m: np.ndarray) -> bool:
        """
        Keep a published forecast (K, J, 3) and its unscaled sigma (K, J); False if not due.

        Frame k of it is the pose at stamp_ns + (k + 1) frame periods.
        """
        slot = due_slot(self.stamps_ns, self.used, self._last_kept_ns, stamp_ns,
                        self.config.sample_interval_s)
        if slot is None:
            return False
        self.stamps_ns[slot] = stamp_ns
        self.forecasts_m[slot] = forecast_m
        self.sigmas_m[slot] = np.maximum(sigma_m, 1e-9)
        self.used[slot] = True
        self._last_kept_ns = stamp_ns
        return True

    def observe(self, stamp_ns: int, pose_m: np.ndarray, valid: np.ndarray) -> int:
        """
        Score the observed pose (J, 3), in the forecasts' frame, against them; update the scale.

        valid (J,): joints observed (the root, joint 0, is never scored).
        Each kept forecast is read at the observation's time, linearly
        between its frames; forecasts whose last frame has passed are
        dropped.  The terms move by their gain times the time since the last
        observation (at most sample_interval_s), so the input rate does not
        change how fast they adapt.  Return how many forecasts were scored.
        """
        since_ns = (self.frame_period_ns if self._last_observed_ns is None
                    else stamp_ns - self._last_observed_ns)
        self._last_observed_ns = stamp_ns
        dt_s = min(max(since_ns, 0), self.config.sample_interval_s * NS_PER_S) / NS_PER_S
        lag = (stamp_ns - self.stamps_ns) / self.frame_period_ns - 1.0  # (P,) frames
        last = self.forecasts_m.shape[1] - 1
        self.used &= lag <= last
        live = np.flatnonzero(self.used & (lag >= 0))
        joints = np.asarray(valid, dtype=bool).copy()
        joints[0] = False
        if not len(live) or not joints.any():
            return 0
        k = lag[live]
        lo = np.minimum(np.floor(k).astype(np.intp), last)
        hi = np.minimum(lo + 1, last)
        w = (k - lo)[:, None, None]
        forecast = (1 - w) * self.forecasts_m[live, lo] + w * self.forecasts_m[live, hi]
        sigma = (1 - w[..., 0]) * self.sigmas_m[live, lo] + w[..., 0] * self.sigmas_m[live, hi]
        nearest = np.minimum(np.rint(k).astype(np.intp), last)
        scale = self.scale[nearest]  # (n,)
        error = np.abs(pose_m[None, joints] - forecast[:, joints])  # (n, j, 3)
        miss = (error > scale[:, None, None] * sigma[:, joints, None]).mean(axis=(1, 2))
        excess = miss - (1.0 - self.config.target_coverage)  # (n,)
        self.log_shared = float(np.clip(
            self.log_shared + self.config.gain_per_s * dt_s * excess.mean(),
            -self._limit, self._limit))
        if self.config.horizon_gain_per_s:
            bands = self.band_of_frame[nearest]
            sums = np.bincount(bands, excess, minlength=len(self.log_band))
            hits = np.bincount(bands, minlength=len(self.log_band))
            step = self.config.horizon_gain_per_s * dt_s * sums / np.maximum(hits, 1)
            self.log_band = np.clip(self.log_band + step, -self._limit, self._limit)
        self.scored += 1
        return len(live)
