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
Monte-Carlo dropout: the spread of a temporal encoder's predictions.

N stochastic passes with the model's input dropout switched on (at its
configured, final probability), run as one batched forward of B x N windows.
The spread is per frame and joint: the square root of the summed per-axis
variances, i.e. the RMS Euclidean distance of a sample from the mean
prediction, in metres.  `motionte represent calibrate` stores how the
published per-axis sigma follows from it (SpreadCalibration: a per-frame
scale and a power of the observed motion's roughness) and, per coverage
level, the multiple of sigma that holds that share of the truth.
"""

from dataclasses import dataclass
import math
from typing import Dict, Mapping, Optional, Tuple

import torch


@torch.no_grad()
def mc_dropout_predict(model, x: torch.Tensor, num_samples: int
                       ) -> Tuple[torch.Tensor, torch.Tensor]:
    """Return the mean (B, T_out, 24, 3) and spread (B, T_out, 24) of N dropout passes."""
    if not (num_samples >= 2):
        raise ValueError(f'need at least 2 samples for a spread, got {num_samples}')
    if not (getattr(model, 'input_dropout', 0.0) > 0.0):
        raise ValueError('Monte-Carlo dropout needs a model with input dropout > 0')
    b = x.shape[0]
    repeated = x.repeat_interleave(num_samples, dim=0)  # (B * N, T_in, J, 3)
    samples = model(repeated, dropout=True)
    samples = samples.view(b, num_samples, *samples.shape[1:])  # (B, N, T_out, J, 3)
    mean = samples.mean(dim=1)
    spread_m = samples.var(dim=1, unbiased=True).sum(dim=-1).sqrt()  # (B, T_out, J)
    return mean, spread_m


# Key of the fitted calibration in a checkpoint's 'extra' dict
# (representation/calibration.py writes it; `motionte represent calibrate`).
CALIBRATION_KEY = 'mc_dropout_calibration'
# Floors of the roughness' acceleration and speed, so a still body has a finite one.
ACCELERATION_FLOOR_M_S2 = 0.1
SPEED_FLOOR_M_S = 0.02


def input_roughness_per_s(x, fps: float, acceleration_floor_m_s2: float = ACCELERATION_FLOOR_M_S2,
                          speed_floor_m_s: float = SPEED_FLOOR_M_S):
    """
    Return the roughness (B,) of observed windows x (B, T_in, J, 3), metres: 1/s.

    (mean |second difference| * fps^2 + acceleration floor) / (mean |first
    difference| * fps + speed floor), means over all frames and joints: how
    much the motion changes direction or pace for its speed.  Works on
    torch tensors and numpy arrays alike.
    """
    if not (x.ndim == 4 and x.shape[1] >= 3 and x.shape[-1] == 3):
        raise ValueError(f'expected (B, T_in >= 3, J, 3) windows, got {tuple(x.shape)}')
    velocity = x[:, 1:] - x[:, :-1]
    acceleration = velocity[:, 1:] - velocity[:, :-1]
    speed_m_s = (velocity ** 2).sum(-1) ** 0.5  # (B, T_in - 1, J)
    accel_m_s2 = (acceleration ** 2).sum(-1) ** 0.5  # (B, T_in - 2, J)
    speed_m_s = speed_m_s.reshape(speed_m_s.shape[0], -1).mean(1) * fps
    accel_m_s2 = accel_m_s2.reshape(accel_m_s2.shape[0], -1).mean(1) * fps ** 2
    return (accel_m_s2 + acceleration_floor_m_s2) / (speed_m_s + speed_floor_m_s)


def roughness_factor(roughness_per_s, exponent: float, reference_per_s: float):
    """Return the spread factor (roughness / reference) ** exponent (B,) (numpy or torch)."""
    return (roughness_per_s / reference_per_s) ** exponent


@dataclass(frozen=True)
class SpreadCalibration:
    """
    How the published sigma follows from the spread, for one number of passes N.

    sigma_m (B, T_out, J) = scale_per_frame[t] * spread / sqrt(3) *
    roughness_factor(input_roughness_per_s(x)); the p-interval is
    forecast +- interval_multipliers[p][t] * sigma.
    """

    scale_per_frame: torch.Tensor          # (T_out,) s_t
    roughness_exponent: float = 0.0        # 0: the spread does not depend on the input's motion
    roughness_reference_per_s: float = 1.0  # roughness at which the factor is 1, 1/s
    acceleration_floor_m_s2: float = ACCELERATION_FLOOR_M_S2
    speed_floor_m_s: float = SPEED_FLOOR_M_S
    fps: float = 60.0                      # frame rate of the observed windows
    interval_multipliers: Optional[Dict[float, torch.Tensor]] = None  # {p: (T_out,)}

    def sigma_m(self, spread_m: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """Return the per-axis sigma (B, T_out, J) of spreads (B, T_out, J) for inputs x."""
        scale = torch.as_tensor(self.scale_per_frame, dtype=spread_m.dtype)
        if not (scale.shape == (spread_m.shape[1],)):
            raise ValueError(f'expected a scale per output frame ({spread_m.shape[1]},), got '
                             f'{tuple(scale.shape)}')
        sigma = spread_m / math.sqrt(3.0) * scale[None, :, None]
        if self.roughness_exponent:
            rough = input_roughness_per_s(x.to(spread_m.dtype), self.fps,
                                          self.acceleration_floor_m_s2, self.speed_floor_m_s)
            sigma = sigma * roughness_factor(rough, self.roughness_exponent,
                                             self.roughness_reference_per_s)[:, None, None]
        return sigma


def _closest(fitted: Mapping, num_samples: int):
    fitted = {int(n): v for n, v in fitted.items()}
    return fitted[min(fitted, key=lambda n: (abs(n - num_samples), n))]


def _fitted(extra: Optional[Mapping], key: str, num_samples: int):
    entry = (extra or {}).get(CALIBRATION_KEY)
    if not entry or not entry.get(key):
        return None
    return _closest(entry[key], num_samples)


def spread_calibration(extra: Optional[Mapping], num_samples: int
                       ) -> Optional[SpreadCalibration]:
    """
    Return the SpreadCalibration stored for the N closest to `num_samples`, or None.

    `extra` is a checkpoint's 'extra' dict.  A calibration without a
    roughness term (exponent 0) publishes s_t times the raw sigma.
    """
    scale = _fitted(extra, 'scale_per_frame', num_samples)
    if scale is None:
        return None
    entry = extra[CALIBRATION_KEY]
    rough = entry.get('roughness') or {}
    exponent = _closest(rough['exponent'], num_samples) if rough.get('exponent') else 0.0
    reference = (_closest(rough['reference_per_s'], num_samples)
                 if rough.get('reference_per_s') else 1.0)
    return SpreadCalibration(
        scale_per_frame=torch.tensor(scale, dtype=torch.float32),
        roughness_exponent=float(exponent), roughness_reference_per_s=float(reference),
        acceleration_floor_m_s2=float(rough.get('acceleration_floor_m_s2',
                                                ACCELERATION_FLOOR_M_S2)),
        speed_floor_m_s=float(rough.get('speed_floor_m_s', SPEED_FLOOR_M_S)),
        fps=float(entry.get('fps', 60.0)),
        interval_multipliers=interval_multipliers(extra, num_samples))


def interval_multipliers(extra: Optional[Mapping], num_samples: int
                         ) -> Optional[Dict[float, torch.Tensor]]:
    """
    Return {coverage p: k_t (T_out,)}: forecast +- k_t * sigma holds p of the truth.

    Fitted with the scale (k = 1 for p = 0.6827); None if none is stored.
    sigma is the published per-axis uncertainty.
    """
    fitted = _fitted(extra, 'interval_multipliers', num_samples)
    if fitted is None:
        return None
    return {float(p): torch.tensor(k, dtype=torch.float32) for p, k in fitted.items()}


@torch.no_grad()
def calibrated_sigma(model, x: torch.Tensor, num_samples: int,
                     calibration: Optional[SpreadCalibration] = None
                     ) -> Tuple[torch.Tensor, torch.Tensor]:
    """
    Return the mean (B, T_out, 24, 3) of N passes and the published sigma (B, T_out, 24), m.

    x (B, T_in, 24, 3) is what the model observes; without a calibration
    sigma is the raw spread / sqrt(3).
    """
    mean, spread_m = mc_dropout_predict(model, x, num_samples)
    if calibration is None:
        return mean, spread_m / math.sqrt(3.0)
    return mean, calibration.sigma_m(spread_m, x)
