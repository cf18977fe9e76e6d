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
Per-body online expert blend of the model's forecast with the two simple ones.

Three experts forecast every body, in its frame, pelvis included: the model
('model'), the last pose held ('zero_velocity') and every joint moved on at
its recent velocity ('constant_velocity').  Each body keeps a few recent
forecasts of all three (one every sample_interval_s) and scores them as their
truth arrives: each new observed frame is compared with each kept forecast
read at its own lag (the nearest horizon frame), giving each expert's mean
per-joint position error (MPJPE, pelvis included) at that horizon.  Each
score's loss is the expert's error over the three experts' mean error in it,
l_e in [0, 3]: dimensionless and bounded, so one learning rate serves
horizons whose errors differ tenfold.  Per horizon frame k the weights are
updated at each score by fixed share (Herbster and Warmuth 1998), exponential
weights that keep a share for every expert:

    w_e,k  <-  w_e,k * exp(-learning_rate * l_e) / sum,
    w_e,k  <-  (1 - share) * w_e,k + share / 3,   share = 1 - exp(-interval / memory_s),

interval being sample_interval_s, the time between two scores of a frame.
A gap that lasts drives the worse expert's weight down by exp(-learning_rate
* gap) per score, to a floor of about share / 3, so a body's published
forecast comes within that share of its best expert however correlated the
experts are (fixed share's regret against the best expert, and against the
best sequence of experts, is bounded); the share brings an expert back from
the floor within about ln(3 / share) / (learning_rate * gap) scores of its
being best again.  (Hedge on a discounted mean of the losses, the rule before, held
the worse of two experts whose loss gap g persists at 1 / (1 + exp(rate *
g)) for as long as it persisted: docs/studies/blend.md.)  Horizon frames not
yet scored borrow the weights of the nearest scored ones (early in a body
the long horizons follow the short); before anything is scored the model is
published alone.  Numpy only.
"""

from dataclasses import dataclass
import math
from typing import Optional, Tuple

from motionte_ros.online.interval_adaptation import due_slot, NS_PER_S
import numpy as np

EXPERTS: Tuple[str, ...] = ('model', 'zero_velocity', 'constant_velocity')


@dataclass(frozen=True)
class BlendConfig:
    """How each body's experts are scored and weighted (see the module docstring)."""

    # Chosen on the validation split with bench/bench_blend.py (docs/studies/blend.md).
    learning_rate: float = 1.0        # eta per score on the loss (error / experts' mean error)
    memory_s: float = 1.0             # time constant of the weights' share (fixed share)
    sample_interval_s: float = 0.1    # a forecast is kept for scoring at most this often

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        checks = [(math.isfinite(self.learning_rate) and self.learning_rate >= 0,
                   'learning_rate must be >= 0'),
                  (self.memory_s > 0, 'memory_s must be > 0'),
                  (self.sample_interval_s > 0, 'sample_interval_s must be > 0')]
        for ok, message in checks:
            if not ok:
                raise ValueError(f'BlendConfig: {message}')


def simple_forecasts(window_m: np.ndarray, valid: np.ndarray, lag: int,
                     period_s: float) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the last pose (B, 24, 3) and each joint's velocity (B, 24, 3) m/s of windows.

    window_m (B, T, 24, 3): resampled poses at the model's rate, pelvis
    included; valid (B, T, 24).  The velocity is over the last `lag` frames
    (the Predictor's root_velocity_window_s), the pelvis's for a joint missing
    at either end.  Zero velocity holds the last pose; constant velocity is
    last + velocity * t (`expert_forecasts`).
    """
    last = window_m[:, -1]
    lag = min(max(int(lag), 1), window_m.shape[1] - 1)
    velocity = (last - window_m[:, -1 - lag]) / (lag * period_s)
    both = valid[:, -1] & valid[:, -1 - lag]
    velocity = np.where(both[..., None], velocity, velocity[:, :1])
    return last, velocity.astype(np.float32)


def expert_forecasts(model_m: np.ndarray, last_m: np.ndarray, velocity_mps: np.ndarray,
                     future_s: np.ndarray) -> np.ndarray:
    """
    Return the experts' forecasts (..., E, K, 24, 3) of the model's (..., K, 24, 3).

    last_m, velocity_mps (..., 24, 3); future_s: each frame's time ahead, (K,) or (..., K).
    """
    held = np.broadcast_to(last_m[..., None, :, :], model_m.shape)
    moving = last_m[..., None, :, :] + future_s[..., None, None] * velocity_mps[..., None, :, :]
    return np.stack([model_m, held, moving.astype(model_m.dtype)], axis=-4)


def blended(model_m: np.ndarray, last_m: np.ndarray, velocity_mps: np.ndarray,
            weights: np.ndarray, future_s: np.ndarray) -> np.ndarray:
    """
    Return the experts' forecasts weighted (B, K, 24, 3), without making each one.

    model_m (B, K, 24, 3); last_m, velocity_mps (B, 24, 3); weights (B, E, K);
    future_s (K,): model * w_model + last * (w_zero + w_const) + velocity *
    t * w_const, the sum of expert_forecasts weighted.
    """
    w = weights.astype(model_m.dtype)[..., None, None]  # (B, E, K, 1, 1)
    held = last_m[:, None] * (w[:, 1] + w[:, 2])
    moving = velocity_mps[:, None] * (w[:, 2] * future_s.astype(model_m.dtype)[:, None, None])
    return model_m * w[:, 0] + held + moving


@dataclass(frozen=True)
class BlendOutput:
    """One body's blend: the experts' weights and what their forecasts are made of."""

    weights: np.ndarray       # (E, K) float32 in EXPERTS order; each column sums to 1
    model_m: np.ndarray       # (K, 24, 3) the model's own forecast
    last_m: np.ndarray        # (24, 3) the last pose (zero velocity)
    velocity_mps: np.ndarray  # (24, 3) each joint's velocity (constant velocity)

    def experts_m(self, future_s: np.ndarray) -> np.ndarray:
        """Return the experts' forecasts (E, K, 24, 3); future_s (K,) each frame's time ahead."""
        return expert_forecasts(self.model_m, self.last_m, self.velocity_mps, future_s)


class ExpertBlend:
    """One body's experts' recent losses per horizon frame and the forecasts they are scored on."""

    def __init__(self, config: BlendConfig, output_frames: int, frame_period_ns: int,
                 num_joints: int):
        """Hold forecasts of `output_frames` frames `frame_period_ns` apart."""
        self.config = config
        self.frame_period_ns = int(frame_period_ns)
        self._future_s = np.arange(1, output_frames + 1) * self.frame_period_ns / NS_PER_S
        horizon_ns = output_frames * self.frame_period_ns
        capacity = int(math.ceil(horizon_ns / (config.sample_interval_s * NS_PER_S))) + 2
        self.stamps_ns = np.zeros(capacity, dtype=np.int64)
        self.used = np.zeros(capacity, dtype=bool)
        self.model_m = np.zeros((capacity, output_frames, num_joints, 3), np.float32)
        self.last_m = np.zeros((capacity, num_joints, 3), np.float32)
        self.velocity_mps = np.zeros((capacity, num_joints, 3), np.float32)
        self.updates = np.zeros(output_frames, dtype=np.int64)  # scores per horizon frame
        self.scored = 0          # observed frames that scored a forecast
        self.share = 1.0 - math.exp(-config.sample_interval_s / config.memory_s)
        self._last_kept_ns: Optional[int] = None
        self._default = np.zeros((len(EXPERTS), output_frames))
        self._default[0] = 1.0
        self.w = self._default.copy()  # (E, K) weights of the scored frames
        # Made once per score, and kept until the next: _weights() and weights(); never
        # written to.  (A score's caller can make them then: Predictor.score_observations,
        # after publishing.)
        self._filled: Optional[np.ndarray] = None
        self._published: Optional[np.ndarray] = None

    def weights(self) -> np.ndarray:
        """Return the experts' weights per horizon frame, (E, K); each column sums to 1."""
        if self._published is None:
            self._published = self._weights().astype(np.float32)
        return self._published

    def _weights(self) -> np.ndarray:
        if self._filled is None:
            self._filled = self._filled_weights()
        return self._filled

    def _filled_weights(self) -> np.ndarray:
        """Return the weights (E, K), unscored frames' borrowed from the nearest scored ones."""
        seen = np.flatnonzero(self.updates)
        if not len(seen) or len(seen) == self.w.shape[1]:
            return self.w.copy()
        k = np.arange(self.w.shape[1])
        w = np.stack([np.interp(k, seen, row[seen]) for row in self.w])
        return w / w.sum(axis=0)

    def remember(self, stamp_ns: int, model_m: np.ndarray, last_m: np.ndarray,
                 velocity_mps: np.ndarray) -> bool:
        """
        Keep a forecast: the model's (K, J, 3), last pose and velocity (J, 3); False if not due.

        Frame k of it is the pose at stamp_ns + (k + 1) frame periods.
        """
        slot = due_slot(self.stamps_ns, self.used, self._last_kept_ns, stamp_ns,
                        self.config.sample_interval_s)
        if slot is None:
            return False
        self.stamps_ns[slot] = stamp_ns
        self.model_m[slot] = model_m
        self.last_m[slot] = last_m
        self.velocity_mps[slot] = velocity_mps
        self.used[slot] = True
        self._last_kept_ns = stamp_ns
        return True

    def observe(self, stamp_ns: int, pose_m: np.ndarray, valid: np.ndarray) -> int:
        """
        Score the observed pose (J, 3), pelvis included, against the kept forecasts.

        valid (J,): the joints observed.  Each kept forecast is read at its
        nearest horizon frame to the observation's time; forecasts whose last
        frame has passed are dropped.  Return how many forecasts were scored.
        """
        lag = (stamp_ns - self.stamps_ns) / self.frame_period_ns - 1.0  # (P,) frames
        last = self.model_m.shape[1] - 1
        self.used &= lag <= last + 0.5
        live = np.flatnonzero(self.used & (lag >= -0.5))
        joints = np.asarray(valid, dtype=bool)
        if not len(live) or not joints.any():
            return 0
        # Forecasts kept 0.1 s apart read distinct frames: one score per frame.
        k = np.clip(np.rint(lag[live]).astype(np.intp), 0, last)  # (n,)
        held = self.last_m[live] - pose_m  # (n, J, 3) errors of zero velocity
        moving = held + self._future_s[k][:, None, None] * self.velocity_mps[live]
        model = self.model_m[live, k] - pose_m
        diffs = np.stack([model, held, moving])  # (E, n, J, 3)
        norms = np.sqrt(np.einsum('enjc,enjc->enj', diffs, diffs))
        error = (norms @ joints) / joints.sum()  # (E, n) metres, over the observed joints
        loss = error / np.maximum(error.mean(axis=0), 1e-9)  # (E, n) in [0, E]
        if not self.updates[k].all():  # a frame's first score starts from what it borrowed
            self.w[:, k] = self._weights()[:, k]
        self._filled = self._published = None
        self.updates[k] += 1
        w = self.w[:, k] * np.exp(-self.config.learning_rate * (loss - loss.min(axis=0)))
        self.w[:, k] = (1.0 - self.share) * w / w.sum(axis=0) + self.share / len(EXPERTS)
        self.scored += 1
        return len(live)
