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
prediction, in metres.  `motionte represent calibrate` stores a per-frame
scale of the spread and, per coverage level, the multiple of the published
sigma = scaled spread / sqrt(3) that holds that share of the truth.
"""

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


# Key of the fitted spread scale in a checkpoint's 'extra' dict
# (representation/calibration.py writes it; `motionte represent calibrate`).
CALIBRATION_KEY = 'mc_dropout_calibration'


def _fitted(extra: Optional[Mapping], key: str, num_samples: int):
    entry = (extra or {}).get(CALIBRATION_KEY)
    if not entry or not entry.get(key):
        return None
    fitted = {int(n): s for n, s in entry[key].items()}
    return fitted[min(fitted, key=lambda n: (abs(n - num_samples), n))]


def calibration_scale(extra: Optional[Mapping], num_samples: int) -> Optional[torch.Tensor]:
    """
    Return the per-frame spread scale (T_out,) fitted for N passes, or None if none is stored.

    `extra` is a checkpoint's 'extra' dict; of the scales fitted for several
    N the one for the N closest to `num_samples` is returned.
    """
    scale = _fitted(extra, 'scale_per_frame', num_samples)
    return None if scale is None else torch.tensor(scale, dtype=torch.float32)


def interval_multipliers(extra: Optional[Mapping], num_samples: int
                         ) -> Optional[Dict[float, torch.Tensor]]:
    """
    Return {coverage p: k_t (T_out,)}: forecast +- k_t * sigma holds p of the truth.

    Fitted on validation with the scale (k = 1 for p = 0.6827); None if none
    is stored.  sigma is the published per-axis uncertainty.
    """
    fitted = _fitted(extra, 'interval_multipliers', num_samples)
    if fitted is None:
        return None
    return {float(p): torch.tensor(k, dtype=torch.float32) for p, k in fitted.items()}


@torch.no_grad()
def calibrated_mc_dropout_predict(model, x: torch.Tensor, num_samples: int,
                                  scale_per_frame: Optional[torch.Tensor] = None
                                  ) -> Tuple[torch.Tensor, torch.Tensor]:
    """Return the mean (B, T_out, 24, 3) and the spread (B, T_out, 24) times a per-frame scale."""
    mean, spread_m = mc_dropout_predict(model, x, num_samples)
    if scale_per_frame is not None:
        scale = torch.as_tensor(scale_per_frame, dtype=spread_m.dtype)
        if not (scale.shape == (spread_m.shape[1],)):
            raise ValueError(f'expected a scale per output frame ({spread_m.shape[1]},), got '
                             f'{tuple(scale.shape)}')
        spread_m = spread_m * scale[None, :, None]
    return mean, spread_m
