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
siMLPe-style baseline (Guo et al., WACV 2023): DCT over time, MLP blocks, residual.

Implemented from the paper's description: the observed window (B, T_in, J, 3)
is flattened to (B, T_in, D = 3 J), moved into the frequency domain with the
orthonormal DCT over time (motionte_ros.models.dct), passed through a linear layer
on the pose dimension, `blocks` MLP blocks and a second linear layer, moved
back with the inverse DCT, and added to the last observed pose.  Each block
mixes time (a fully connected layer across the T_in coefficients) and then
joints (one across the D coordinates), each followed by LayerNorm over D and
wrapped in a residual connection; there is no activation, as in siMLPe.

siMLPe predicts at most T_in frames (the first T_out of the inverse DCT);
here a linear map over time T_in -> T_out does that, initialised to exactly
that truncation (or, when T_out > T_in, to repeating the last frame), so
short inputs such as the CMU benchmark's 10 frames can predict 25.  The output
layer starts near zero, so an untrained model is the zero-velocity baseline.
"""

from dataclasses import dataclass
from typing import Dict

from motionte_ros.body import skeleton
from motionte_ros.models import dct
from motionte_ros.models.base import drop_joints
import torch
from torch import nn


@dataclass(frozen=True)
class SiMLPeConfig:
    """Sizes of the siMLPe-style MLP."""

    input_frames: int = 100              # frames observed (DCT length)
    output_frames: int = 100             # frames predicted
    num_joints: int = skeleton.NUM_JOINTS  # joints per frame (24: the standard body)
    blocks: int = 12                     # MLP blocks (the paper: 48)
    position_scale: float = 10.0         # metres -> network units (decimetres)
    input_dropout: float = 0.0           # whole-joint input dropout (trainer schedules it)


class MixerBlock(nn.Module):
    """Temporal then spatial fully connected mixing, each with LayerNorm and a residual."""

    def __init__(self, frames: int, coords: int):
        super().__init__()
        self.temporal = nn.Linear(frames, frames)
        self.temporal_norm = nn.LayerNorm(coords)
        self.spatial = nn.Linear(coords, coords)
        self.spatial_norm = nn.LayerNorm(coords)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Mix (B, T, D) over T, then over D."""
        x = x + self.temporal_norm(self.temporal(x.transpose(1, 2)).transpose(1, 2))
        return x + self.spatial_norm(self.spatial(x))


class SiMLPe(nn.Module):
    """DCT -> linear -> mixer blocks -> linear -> inverse DCT -> time map, plus the last pose."""

    def __init__(self, config: SiMLPeConfig):
        super().__init__()
        if not (config.input_frames > 0 and config.output_frames > 0 and config.num_joints > 0):
            raise ValueError(f'input_frames, output_frames and num_joints must be positive, '
                             f'got {config}')
        if not (config.blocks >= 0):
            raise ValueError(f'blocks must be >= 0, got {config.blocks}')
        self.config = config
        self.input_frames = config.input_frames
        self.output_frames = config.output_frames
        self.num_joints = config.num_joints
        self.input_dropout = config.input_dropout
        coords = 3 * config.num_joints
        t_in, t_out = config.input_frames, config.output_frames
        self.register_buffer('dct_m', dct.dct_matrix(t_in), persistent=False)  # (T_in, T_in)
        self.fc_in = nn.Linear(coords, coords)
        self.blocks = nn.ModuleList(MixerBlock(t_in, coords) for _ in range(config.blocks))
        self.fc_out = nn.Linear(coords, coords)
        self.time_map = nn.Linear(t_in, t_out)
        with torch.no_grad():
            self.fc_out.weight.mul_(1e-3)  # start as the zero-velocity baseline
            self.fc_out.bias.zero_()
            rows = torch.clamp(torch.arange(t_out, device='cpu'), max=t_in - 1)  # on the CPU,
            eye = torch.eye(t_in, device='cpu')  # as models/dct.py says why
            self.time_map.weight.copy_(eye[rows])  # (T_out, T_in) truncation
            self.time_map.bias.zero_()

    def check_input(self, x: torch.Tensor) -> None:
        """Raise if `x` is not (B, input_frames, num_joints, 3) floating point."""
        expected = (self.input_frames, self.num_joints, 3)
        if not (x.dim() == 4 and tuple(x.shape[1:]) == expected):
            raise ValueError(f'expected input (B, {expected[0]}, {expected[1]}, 3), got '
                             f'{tuple(x.shape)}')
        if not x.is_floating_point():
            raise ValueError(f'expected a floating point input, got {x.dtype}')

    def _hidden(self, x: torch.Tensor, dropout) -> torch.Tensor:
        self.check_input(x)
        active = self.training if dropout is None else dropout
        x_in = drop_joints(x, self.input_dropout) if active else x
        seq = x_in.reshape(x.shape[0], self.input_frames, -1) * self.config.position_scale
        h = self.fc_in(torch.matmul(self.dct_m, seq))  # (B, T_in, D) coefficients
        for block in self.blocks:
            h = block(h)
        return h

    def forward(self, x: torch.Tensor, dropout: bool = None) -> torch.Tensor:
        """Map the observed window (B, T_in, J, 3) to the next T_out poses (B, T_out, J, 3)."""
        h = self.fc_out(self._hidden(x, dropout))
        delta = torch.matmul(self.dct_m.T, h)  # (B, T_in, D) back in time
        delta = self.time_map(delta.transpose(1, 2)).transpose(1, 2)  # (B, T_out, D)
        out = delta / self.config.position_scale + x[:, -1:].reshape(x.shape[0], 1, -1)
        return out.view(x.shape[0], self.output_frames, self.num_joints, 3)

    def features(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Return the flattened last block's coefficients (B, T_in D) as 'bottleneck'."""
        return {'bottleneck': self._hidden(x, dropout=False).flatten(1)}
