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

from motionte_ros.models.base import NUM_COORDS, TemporalEncoder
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
    residual: bool = False               # True: predict offsets from the last input frame
    residual_gate: bool = False          # with residual: learn each output's weight on it
    output_dct_coefficients: int = 0     # > 0: output the K lowest DCT coefficients over time
    input_dropout: float = 0.3           # dropout on the input (trainer schedules it)
    init: str = 'sparse_gaussian'        # 'sparse_gaussian' (paper) or 'xavier'
    input_scale: float = 1.0             # network units per metre, of inputs and outputs
    activation: str = 'sigmoid'          # hidden layers: 'sigmoid' (paper) or 'tanh'
    relative_input: bool = False         # encoder sees the window minus its last pose
    relative_anchor: bool = False        # with relative_input: last frame = the pose
    anchor_scale: float = 0.0            # network units per metre of that pose; 0 = input_scale
    velocity_residual: bool = False      # with residual: + learnt damped constant velocity
    velocity_damping_frames: float = 10.0  # its gains start at tau (1 - exp(-t / tau))
    fallback_gate: bool = False          # with residual: learnt trust, else the last pose


class STE(TemporalEncoder):
    """Symmetric fully connected encoder/decoder on the flattened window."""

    def __init__(self, config: STEConfig):
        super().__init__(config.input_frames, config.output_frames, config.bottleneck_units,
                         config.upper_units, config.residual, config.input_dropout,
                         input_scale=config.input_scale, activation=config.activation,
                         relative_input=config.relative_input, residual_gate=config.residual_gate,
                         output_dct_coefficients=config.output_dct_coefficients,
                         relative_anchor=config.relative_anchor,
                         anchor_scale=config.anchor_scale,
                         velocity_residual=config.velocity_residual,
                         velocity_damping_frames=config.velocity_damping_frames,
                         fallback_gate=config.fallback_gate)
        if not (len(config.hidden_units) >= 1):
            raise ValueError('S-TE needs at least one hidden layer')
        self.config = config
        sizes = (config.input_frames * NUM_COORDS,) + tuple(config.hidden_units)
        self.hidden = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        self.bottleneck = nn.Linear(sizes[-1], config.bottleneck_units)
        self.init_weights(config.init)

    def encode(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Encode (B, T_in, 24, 3) into 'lower', 'hidden<i>' and 'bottleneck' features."""
        h = x.reshape(x.shape[0], -1)  # (B, T_in * 72)
        feats = {}
        for i, layer in enumerate(self.hidden):
            h = self.act(layer(h))
            feats['lower' if i == 0 else f'hidden{i}'] = h
        feats['bottleneck'] = self.bottleneck(h)
        return feats
