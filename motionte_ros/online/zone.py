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
A robot zone read against a body's forecast: when it may enter, how close it comes.

The zone is a box (axis-aligned) or a vertical cylinder in the forecast's
frame (the predictor's fixed_frame).  A forecast joint enters the zone at
confidence c when its forecast mean lies within margin_m + z_c * sigma of
the zone, z_c the one-sided Gaussian quantile of c (1.645 at 0.95) and
sigma the joint's published per-axis std (the largest axis): for a convex
zone the chance that a Gaussian joint lies in it is at most the chance that
it crosses the plane touching the zone at its nearest point, 1 - Phi(d /
sigma), so the rule flags every entry whose chance exceeds 1 - c, and some
below it (conservative).  Without a published sigma it is the mean alone
(plus the margin).  The time to entry is from the forecast's stamp to the
first forecast frame in which any joint enters; 0 when an observed joint is
already in the zone.  Numpy only.
"""

from dataclasses import dataclass
from statistics import NormalDist
from typing import Optional, Tuple

import numpy as np

SHAPES: Tuple[str, ...] = ('box', 'cylinder')


@dataclass(frozen=True)
class ZoneConfig:
    """The zone and the confidence its entries are stated at."""

    shape: str = 'cylinder'                         # 'box' or 'cylinder'
    center_m: Tuple[float, float, float] = (0.0, 0.0, 1.0)  # box centre; cylinder mid-axis
    size_m: Tuple[float, float, float] = (1.0, 1.0, 2.0)    # box x y z extents; [2]: height
    radius_m: float = 0.5                           # cylinder radius
    margin_m: float = 0.0                           # distance that counts as in the zone
    confidence: float = 0.95                        # stated confidence of an entry

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        checks = [(self.shape in SHAPES, f'shape must be one of {SHAPES}'),
                  (len(self.center_m) == 3 and np.all(np.isfinite(self.center_m)),
                   'center_m must be 3 finite numbers'),
                  (len(self.size_m) == 3 and np.all(np.asarray(self.size_m) > 0)
                   and np.all(np.isfinite(self.size_m)), 'size_m must be 3 numbers > 0'),
                  (np.isfinite(self.radius_m) and self.radius_m > 0, 'radius_m must be > 0'),
                  (np.isfinite(self.margin_m) and self.margin_m >= 0, 'margin_m must be >= 0'),
                  (0.5 <= self.confidence < 1, 'confidence must lie in [0.5, 1)')]
        for ok, message in checks:
            if not ok:
                raise ValueError(f'ZoneConfig: {message}')

    @property
    def sigma_multiple(self) -> float:
        """Return z_c, the one-sided Gaussian quantile of the confidence."""
        return NormalDist().inv_cdf(self.confidence)


@dataclass(frozen=True)
class ZoneReading:
    """One forecast read against the zone."""

    entering: bool              # a joint enters within the forecast (or is in the zone now)
    time_to_entry_s: float      # from the forecast's stamp; inf when none enters
    entry_joint: int            # the joint that enters first, -1 when none
    min_distance_m: float       # least distance of a forecast joint's mean to the zone
    min_distance_time_s: float  # when (from the stamp; 0: the observed pose)


def distance_m(config: ZoneConfig, points_m: np.ndarray) -> np.ndarray:
    """Return the distance (...) of points (..., 3) to the zone, 0 inside it."""
    p = np.asarray(points_m, dtype=np.float64) - np.asarray(config.center_m)
    half = np.asarray(config.size_m) / 2
    if config.shape == 'box':
        return np.linalg.norm(np.maximum(np.abs(p) - half, 0.0), axis=-1)
    radial = np.maximum(np.hypot(p[..., 0], p[..., 1]) - config.radius_m, 0.0)
    vertical = np.maximum(np.abs(p[..., 2]) - half[2], 0.0)
    return np.hypot(radial, vertical)


def read_forecast(config: ZoneConfig, forecast_m: np.ndarray, frame_period_s: float,
                  sigma_m: Optional[np.ndarray] = None,
                  observed_m: Optional[np.ndarray] = None) -> ZoneReading:
    """
    Read one forecast (K, J, 3) and its per-axis sigma (K, J, 3) or None against the zone.

    Frame k is frame_period_s * (k + 1) after the stamp; observed_m (J, 3),
    NaN where missing, is the pose at the stamp.  Non-finite forecast joints
    are left out.
    """
    d = distance_m(config, forecast_m)  # (K, J)
    d = np.where(np.isfinite(d), d, np.inf)
    reach = np.full(d.shape, config.margin_m)
    if sigma_m is not None:
        sigma = np.nan_to_num(np.max(sigma_m, axis=-1), nan=0.0, posinf=0.0)
        reach = reach + config.sigma_multiple * np.maximum(sigma, 0.0)
    times_s = frame_period_s * np.arange(1, len(d) + 1)
    k_min, j_min = np.unravel_index(int(np.argmin(d)), d.shape)
    min_distance, min_time = float(d[k_min, j_min]), float(times_s[k_min])
    if observed_m is not None:
        now = distance_m(config, observed_m)
        now = np.where(np.isfinite(now), now, np.inf)
        if now.min() <= config.margin_m:
            return ZoneReading(True, 0.0, int(np.argmin(now)), float(now.min()), 0.0)
        if now.min() < min_distance:
            min_distance, min_time = float(now.min()), 0.0
    inside = d <= reach
    frames = np.flatnonzero(inside.any(axis=1))
    if not len(frames):
        return ZoneReading(False, float('inf'), -1, min_distance, min_time)
    k = int(frames[0])
    joint = int(np.argmin(np.where(inside[k], d[k], np.inf)))
    return ZoneReading(True, float(times_s[k]), joint, min_distance, min_time)
