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
C-TE: the convolutional temporal encoder of Bütepage et al. (2017).

Parallel 1-D convolutions over time only: each filter spans all 24 joints and
3 coordinates and `width` frames (3 x 24 x width).  Filters of several widths
run side by side without padding or pooling; their sigmoid outputs are
concatenated ('lower') and fed to a fully connected encoder/decoder.
"""

from dataclasses import dataclass
from typing import Dict, Tuple

from motionte_ros.models.base import HeadConfig, NUM_COORDS, TemporalEncoder
import torch
from torch import nn


@dataclass(frozen=True)
class CTEConfig:
    """Filter widths and layer sizes of C-TE."""

    input_frames: int = 100              # Δt of the input window, frames at 60 Hz
    output_frames: int = 100             # frames predicted after the input window
    filter_widths: Tuple[int, ...] = (5, 15, 35)  # temporal extent of each filter bank, frames
    filters_per_width: int = 8           # filters in each bank
    hidden_units: int = 300              # fully connected layer after the convolutions
    bottleneck_units: int = 100          # the linear bottleneck (the representation)
    upper_units: int = 300               # last hidden layer before the output (sigmoid)
    head: HeadConfig = HeadConfig()      # input treatment and output head (models/base.py)


class CTE(TemporalEncoder):
    """Parallel temporal convolutions over the whole body, then a dense encoder/decoder."""

    def __init__(self, config: CTEConfig):
        super().__init__(config.input_frames, config.output_frames, config.bottleneck_units,
                         config.upper_units, config.head)
        if not all(0 < w <= config.input_frames for w in config.filter_widths):
            raise ValueError(f'filter widths {config.filter_widths} must lie in '
                             f'1..{config.input_frames}')
        self.config = config
        self.convs = nn.ModuleList(
            nn.Conv1d(NUM_COORDS, config.filters_per_width, w) for w in config.filter_widths)
        conv_units = sum(config.filters_per_width * (config.input_frames - w + 1)
                         for w in config.filter_widths)
        self.hidden = nn.Linear(conv_units, config.hidden_units)
        self.bottleneck = nn.Linear(config.hidden_units, config.bottleneck_units)
        self.init_weights()

    def encode(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Encode (B, T_in, 24, 3) into 'lower' (convolutions), 'hidden', 'bottleneck'."""
        seq = x.reshape(x.shape[0], x.shape[1], NUM_COORDS).transpose(1, 2)  # (B, 72, T)
        lower = torch.cat([self.act(conv(seq)).flatten(1) for conv in self.convs], dim=1)
        hidden = self.act(self.hidden(lower))
        return {'lower': lower, 'hidden': hidden, 'bottleneck': self.bottleneck(hidden)}
