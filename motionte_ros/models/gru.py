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
Residual GRU sequence-to-sequence baseline (Martinez, Black and Romero, CVPR 2017).

Implemented from the paper's description: one GRU cell reads the observed
frames 1..T_in-1 (the encoder); the decoder starts from the last observed
pose and, at every step, feeds the cell its own previous prediction
("sampling-based loss": no ground truth is ever fed to the decoder, so
training and testing see the same inputs) and predicts the next pose as the
previous one plus a linear read-out of the cell state (the residual
connection that models velocities).  The paper ties the encoder and
decoder weights and uses 1024 units; both are config fields here.

Poses are (B, T, J, 3) normalised positions in metres; they are scaled by
`position_scale` before entering the cell so that its inputs are near unit
size.  The paper runs at 25 Hz; at 60 Hz (the package's rate) 200 recurrent
steps a window are slow on a CPU, so `frame_step` k > 1 runs the recurrence
on every k-th frame (the last observed one included) and interpolates the
predicted poses linearly in between (k = 3 at 60 Hz is 20 Hz).

The registry builds it as 'gru'; it trains with `motionte train` like every
model (input dropout, scheduled by the trainer, drops whole joints).
"""

from dataclasses import dataclass
from typing import Dict

from motionte_ros.body import skeleton
from motionte_ros.models.base import drop_joints
import torch
from torch import nn


@dataclass(frozen=True)
class GRUConfig:
    """Sizes of the residual GRU seq2seq baseline."""

    input_frames: int = 100              # frames observed (encoder steps + 1)
    output_frames: int = 100             # frames predicted (decoder steps)
    num_joints: int = skeleton.NUM_JOINTS  # joints per frame (24: the standard body)
    hidden_units: int = 256              # GRU state size (the paper: 1024)
    tied: bool = True                    # one cell for encoder and decoder (the paper's)
    position_scale: float = 10.0         # metres -> cell input units (decimetres)
    input_dropout: float = 0.0           # whole-joint input dropout (trainer schedules it)
    frame_step: int = 1                  # recurrent steps every k frames (1: every frame)


def interpolation_matrix(output_frames: int, step: int) -> torch.Tensor:
    """
    Return W (T_out, ceil(T_out / step) + 1) mapping coarse poses to every frame.

    Coarse pose c sits `c * step` frames after the last observed one (c = 0
    is that frame); output frame f (1-based) is the linear interpolation of
    the two coarse poses around it.
    """
    assert output_frames > 0 and step > 0, f'bad sizes {output_frames}, {step}'
    coarse = -(-output_frames // step)
    w = torch.zeros(output_frames, coarse + 1)
    for f in range(1, output_frames + 1):
        c, r = divmod(f, step)
        w[f - 1, c] = 1.0 - r / step
        if r:
            w[f - 1, c + 1] = r / step
    return w


class ResidualGRU(nn.Module):
    """Encoder-decoder GRU that predicts pose differences and feeds back its own output."""

    def __init__(self, config: GRUConfig):
        super().__init__()
        if not (config.input_frames >= 2):
            raise ValueError('the GRU needs at least two input frames')
        if not (config.output_frames > 0 and config.num_joints > 0 and config.hidden_units > 0):
            raise ValueError(f'output_frames, num_joints and hidden_units must be positive, '
                             f'got {config}')
        if not (1 <= config.frame_step < config.input_frames):
            raise ValueError(f'frame_step must lie in 1..input_frames - 1, got '
                             f'{config.frame_step}')
        self.config = config
        self.input_frames = config.input_frames
        self.output_frames = config.output_frames
        self.num_joints = config.num_joints
        self.input_dropout = config.input_dropout
        coords = 3 * config.num_joints
        self.encoder = nn.GRUCell(coords, config.hidden_units)
        self.decoder = self.encoder if config.tied else nn.GRUCell(coords, config.hidden_units)
        self.readout = nn.Linear(config.hidden_units, coords)
        self.register_buffer('interpolation', interpolation_matrix(
            config.output_frames, config.frame_step), persistent=False)  # (T_out, C + 1)
        with torch.no_grad():  # start as the zero-velocity baseline
            self.readout.weight.mul_(0.01)
            self.readout.bias.zero_()

    def check_input(self, x: torch.Tensor) -> None:
        """Raise if `x` is not (B, input_frames, num_joints, 3) floating point."""
        expected = (self.input_frames, self.num_joints, 3)
        if not (x.dim() == 4 and tuple(x.shape[1:]) == expected):
            raise ValueError(f'expected input (B, {expected[0]}, {expected[1]}, 3), got '
                             f'{tuple(x.shape)}')
        if not x.is_floating_point():
            raise ValueError(f'expected a floating point input, got {x.dtype}')

    def _encode(self, x: torch.Tensor, dropout) -> torch.Tensor:
        self.check_input(x)
        active = self.training if dropout is None else dropout
        x_in = drop_joints(x, self.input_dropout) if active else x
        step = self.config.frame_step
        seq = x_in.reshape(x.shape[0], self.input_frames, -1) * self.config.position_scale
        seq = seq[:, (self.input_frames - 1) % step::step]  # ends on the last observed frame
        h = seq.new_zeros(x.shape[0], self.config.hidden_units)  # (B, H)
        for t in range(seq.shape[1] - 1):
            h = self.encoder(seq[:, t], h)
        return h

    def forward(self, x: torch.Tensor, dropout: bool = None) -> torch.Tensor:
        """Map the observed window (B, T_in, J, 3) to the next T_out poses (B, T_out, J, 3)."""
        h = self._encode(x, dropout)
        scale = self.config.position_scale
        pose = x[:, -1].reshape(x.shape[0], -1) * scale  # (B, 3 J), the last observed pose
        coarse = [pose]
        for _ in range(self.interpolation.shape[1] - 1):
            h = self.decoder(pose, h)
            pose = pose + self.readout(h)
            coarse.append(pose)
        out = torch.einsum('fc,bcd->bfd', self.interpolation, torch.stack(coarse, dim=1))
        return (out / scale).view(
            x.shape[0], self.output_frames, self.num_joints, 3)  # (B, T_out, J, 3)

    def features(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Return the encoder's final state (B, H) as 'bottleneck'."""
        return {'bottleneck': self._encode(x, dropout=False)}
