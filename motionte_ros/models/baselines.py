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

"""Baselines that every evaluation prints beside the models."""

from dataclasses import dataclass

from motionte_ros.body import skeleton
import torch
from torch import nn


@dataclass(frozen=True)
class BaselineConfig:
    """Window sizes of a parameter-free baseline."""

    input_frames: int = 100   # frames observed
    output_frames: int = 100  # frames predicted
    num_joints: int = skeleton.NUM_JOINTS  # joints per frame (a benchmark's native set)


class _Baseline(nn.Module):
    def __init__(self, config: BaselineConfig):
        super().__init__()
        self.config = config
        self.input_frames = config.input_frames
        self.output_frames = config.output_frames

    def _check(self, x: torch.Tensor) -> None:
        joints = self.config.num_joints
        if not (x.dim() == 4 and tuple(x.shape[2:]) == (joints, 3)):
            raise ValueError(f'expected input (B, T, {joints}, 3), got {tuple(x.shape)}')


class ZeroVelocity(_Baseline):
    """Repeat the last observed pose for every predicted frame."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Map (B, T_in, 24, 3) to (B, T_out, 24, 3) copies of x[:, -1]."""
        self._check(x)
        return x[:, -1:].expand(-1, self.output_frames, -1, -1).clone()


class ConstantVelocity(_Baseline):
    """Extrapolate the last frame-to-frame velocity linearly."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Map (B, T_in, 24, 3) to x[:, -1] + k (x[:, -1] - x[:, -2]), k = 1..T_out."""
        self._check(x)
        if not (x.shape[1] >= 2):
            raise ValueError('constant velocity needs at least two input frames')
        velocity = x[:, -1:] - x[:, -2:-1]  # (B, 1, J, 3) metres per frame
        steps = torch.arange(1, self.output_frames + 1, dtype=x.dtype, device=x.device)
        return x[:, -1:] + steps.view(1, -1, 1, 1) * velocity
