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
prediction, in metres.  The calibration (`motionte represent calibrate`)
turns it into sqrt((s_t * spread) ** 2 + f_t ** 2), a per-frame scale s_t
and floor f_t (metres) fitted on validation; the published per-axis
standard deviation is that divided by sqrt(3).
"""

from typing import Mapping, Optional, Tuple

import torch


@torch.no_grad()
def mc_dropout_predict(model, x: torch.Tensor, num_samples: int
                       ) -> Tuple[torch.Tensor, torch.Tensor]:
    """Return the mean (B, T_out, 24, 3) and spread (B, T_out, 24) of N dropout passes."""
    assert num_samples >= 2, f'need at least 2 samples for a spread, got {num_samples}'
    assert getattr(model, 'input_dropout', 0.0) > 0.0, \
        'Monte-Carlo dropout needs a model with input dropout > 0'
    b = x.shape[0]
    repeated = x.repeat_interleave(num_samples, dim=0)  # (B * N, T_in, J, 3)
    samples = model(repeated, dropout=True)
    samples = samples.view(b, num_samples, *samples.shape[1:])  # (B, N, T_out, J, 3)
    mean = samples.mean(dim=1)
    spread_m = samples.var(dim=1, unbiased=True).sum(dim=-1).sqrt()  # (B, T_out, J)
    return mean, spread_m


# Key of the fitted spread scale in a checkpoint's 'extra' dict
# (representation/calibration.py writes it; `motionte represent calibrate`).
CALIBRATION_KEY = 'mc_dropout_calibration'


def _fitted(extra: Optional[Mapping], key: str, num_samples: int) -> Optional[torch.Tensor]:
    entry = (extra or {}).get(CALIBRATION_KEY)
    if not entry or not entry.get(key):
        return None
    fitted = {int(n): s for n, s in entry[key].items()}
    closest = min(fitted, key=lambda n: (abs(n - num_samples), n))
    return torch.tensor(fitted[closest], dtype=torch.float32)


def calibration_scale(extra: Optional[Mapping], num_samples: int) -> Optional[torch.Tensor]:
    """
    Return the per-frame spread scale (T_out,) fitted for N passes, or None if none is stored.

    `extra` is a checkpoint's 'extra' dict; of the scales fitted for several
    N the one for the N closest to `num_samples` is returned.
    """
    return _fitted(extra, 'scale_per_frame', num_samples)


def calibration_floor(extra: Optional[Mapping], num_samples: int) -> Optional[torch.Tensor]:
    """Return the per-frame spread floor (T_out,) in metres fitted for N passes, or None."""
    return _fitted(extra, 'floor_m_per_frame', num_samples)


def calibrated_spread(spread_m: torch.Tensor, scale_per_frame=None, floor_m_per_frame=None
                      ) -> torch.Tensor:
    """Return sqrt((scale_t * spread) ** 2 + floor_t ** 2) of a spread (B, T_out, J)."""
    t = spread_m.shape[1]
    if scale_per_frame is not None:
        scale = torch.as_tensor(scale_per_frame, dtype=spread_m.dtype)
        assert scale.shape == (t,), \
            f'expected a scale per output frame ({t},), got {tuple(scale.shape)}'
        spread_m = spread_m * scale[None, :, None]
    if floor_m_per_frame is not None:
        floor = torch.as_tensor(floor_m_per_frame, dtype=spread_m.dtype)
        assert floor.shape == (t,), \
            f'expected a floor per output frame ({t},), got {tuple(floor.shape)}'
        spread_m = torch.sqrt(spread_m ** 2 + floor[None, :, None] ** 2)
    return spread_m


@torch.no_grad()
def calibrated_mc_dropout_predict(model, x: torch.Tensor, num_samples: int,
                                  scale_per_frame: Optional[torch.Tensor] = None,
                                  floor_m_per_frame: Optional[torch.Tensor] = None
                                  ) -> Tuple[torch.Tensor, torch.Tensor]:
    """Return the mean (B, T_out, 24, 3) and the calibrated spread (B, T_out, 24)."""
    mean, spread_m = mc_dropout_predict(model, x, num_samples)
    return mean, calibrated_spread(spread_m, scale_per_frame, floor_m_per_frame)
