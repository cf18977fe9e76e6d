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

"""S-TE: the symmetric, fully connected temporal encoder of Bütepage et al. (2017)."""

from dataclasses import dataclass
from typing import Dict, Tuple

from motionte_ros.models.base import HeadConfig, NUM_COORDS, TemporalEncoder
import torch
from torch import nn


@dataclass(frozen=True)
class STEConfig:
    """Layer sizes of S-TE: 3 x 24 x T_in -> hidden... -> bottleneck -> upper -> output."""

    input_frames: int = 100              # Δt of the input window, frames at 60 Hz
    output_frames: int = 100             # frames predicted after the input window
    hidden_units: Tuple[int, ...] = (300,)  # encoder layers after the input (sigmoid)
    bottleneck_units: int = 100          # the linear bottleneck (the representation)
    upper_units: int = 300               # last hidden layer before the output (sigmoid)
    head: HeadConfig = HeadConfig()      # input treatment and output head (models/base.py)


class STE(TemporalEncoder):
    """Symmetric fully connected encoder/decoder on the flattened window."""

    def __init__(self, config: STEConfig):
        super().__init__(config.input_frames, config.output_frames, config.bottleneck_units,
                         config.upper_units, config.head)
        if not (len(config.hidden_units) >= 1):
            raise ValueError('S-TE needs at least one hidden layer')
        self.config = config
        sizes = (config.input_frames * NUM_COORDS,) + tuple(config.hidden_units)
        self.hidden = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        self.bottleneck = nn.Linear(sizes[-1], config.bottleneck_units)
        self.init_weights()

    def encode(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Encode (B, T_in, 24, 3) into 'lower', 'hidden<i>' and 'bottleneck' features."""
        h = x.reshape(x.shape[0], -1)  # (B, T_in * 72)
        feats = {}
        for i, layer in enumerate(self.hidden):
            h = self.act(layer(h))
            feats['lower' if i == 0 else f'hidden{i}'] = h
        feats['bottleneck'] = self.bottleneck(h)
        return feats
