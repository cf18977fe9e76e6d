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
The deep sparse autoencoder (DSAE) baseline of the paper's Table 1.

It reconstructs a short clip (0.2 s, 12 frames at 60 Hz) of normalised
poses, standardised per coordinate, through clip -> w -> w/2 -> code ->
w/2 -> w -> clip; the code is sigmoid and a KL penalty keeps the mean
activity of each code unit near a small target (Ng's sparse autoencoder).
The other hidden layers are ReLU: with sigmoid ones and no layer-wise
pre-training, a few minutes of Adam left the reconstruction error at 82-94%
of the clips' variance (ReLU: 43%, 5000 clips, 8 epochs, 256/128 units).
`hidden_units_for_parameters` picks w so the network has as many
parameters as a given temporal encoder.
"""

from dataclasses import dataclass
import math
from typing import Tuple

from motionte_ros.body import skeleton
import numpy as np
import torch
from torch import nn
import torch.nn.functional as F

NUM_COORDS = skeleton.NUM_JOINTS * 3


@dataclass(frozen=True)
class DSAEConfig:
    """Sizes and training of the deep sparse autoencoder."""

    clip_frames: int = 12                  # frames reconstructed (0.2 s at 60 Hz)
    hidden_units: Tuple[int, ...] = (900, 450)  # encoder layers (mirrored in the decoder)
    code_units: int = 100                  # the code (sigmoid), the features classified
    activation: str = 'relu'               # other hidden layers: 'relu' or 'sigmoid'
    sparsity_target: float = 0.05          # target mean activity of each hidden unit
    sparsity_weight: float = 0.01          # weight of the KL sparsity penalty on the code
    epochs: int = 8                        # passes over the training clips
    batch_size: int = 256                  # clips per step
    lr: float = 1e-3                       # Adam learning rate


def parameter_count(input_units: int, hidden_units: Tuple[int, ...], code_units: int) -> int:
    """Return the weights and biases of a mirrored autoencoder with these layer sizes."""
    sizes = (input_units,) + tuple(hidden_units) + (code_units,)
    encoder = sum(a * b + b for a, b in zip(sizes[:-1], sizes[1:]))
    decoder = sum(b * a + a for a, b in zip(sizes[:-1], sizes[1:]))
    return encoder + decoder


def hidden_units_for_parameters(target_parameters: int, input_units: int,
                                code_units: int) -> Tuple[int, int]:
    """Return (w, w // 2) hidden sizes whose autoencoder is closest to `target_parameters`."""
    assert target_parameters > 0, f'target parameters must be positive, got {target_parameters}'
    best = min(range(2, 20000, 2), key=lambda w: abs(
        parameter_count(input_units, (w, w // 2), code_units) - target_parameters))
    return best, best // 2


class DeepSparseAutoencoder(nn.Module):
    """Sigmoid autoencoder of (B, clip_frames, 24, 3) clips with a sparse code."""

    def __init__(self, config: DSAEConfig):
        super().__init__()
        self.config = config
        sizes = (config.clip_frames * NUM_COORDS,) + tuple(config.hidden_units) \
            + (config.code_units,)
        self.encoder = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        rev = sizes[::-1]
        self.decoder = nn.ModuleList(nn.Linear(a, b) for a, b in zip(rev[:-1], rev[1:]))
        # Clips are standardised per coordinate (statistics of the training clips):
        # raw positions vary by a few cm, which leaves sigmoid layers near 0.5.
        self.register_buffer('clip_mean', torch.zeros(sizes[0]))
        self.register_buffer('clip_std', torch.ones(sizes[0]))

    def set_clip_statistics(self, clips: torch.Tensor) -> None:
        """Standardise inputs with the mean and std of training clips (N, frames, 24, 3)."""
        flat = clips.flatten(1)
        self.clip_mean.copy_(flat.mean(dim=0))
        self.clip_std.copy_(flat.std(dim=0).clamp_min(1e-6))

    def encode_layers(self, clips: torch.Tensor) -> Tuple[torch.Tensor, ...]:
        """Return every encoder layer's activity, the last one the code (B, code_units)."""
        expected = (self.config.clip_frames, skeleton.NUM_JOINTS, 3)
        assert clips.dim() == 4 and tuple(clips.shape[1:]) == expected, \
            f'expected clips (B, {expected[0]}, {expected[1]}, 3), got {tuple(clips.shape)}'
        h = (clips.flatten(1) - self.clip_mean) / self.clip_std
        layers = []
        for i, layer in enumerate(self.encoder):
            h = layer(h)
            h = torch.sigmoid(h) if i == len(self.encoder) - 1 else self._act(h)
            layers.append(h)
        return tuple(layers)

    def _act(self, h: torch.Tensor) -> torch.Tensor:
        return torch.relu(h) if self.config.activation == 'relu' else torch.sigmoid(h)

    def encode(self, clips: torch.Tensor) -> torch.Tensor:
        """Return the code (B, code_units) of clips (B, clip_frames, 24, 3)."""
        return self.encode_layers(clips)[-1]

    def forward(self, clips: torch.Tensor) -> Tuple[torch.Tensor, Tuple[torch.Tensor, ...]]:
        """Return the reconstruction (B, clip_frames, 24, 3) and the hidden activities."""
        layers = list(self.encode_layers(clips))
        h = layers[-1]
        for i, layer in enumerate(self.decoder):
            h = layer(h)
            if i < len(self.decoder) - 1:
                h = self._act(h)
                layers.append(h)
        return (h * self.clip_std + self.clip_mean).view(clips.shape), tuple(layers)


def sparsity_penalty(layers: Tuple[torch.Tensor, ...], target: float) -> torch.Tensor:
    """Return the summed KL(target || mean activity) of the units of (B, D) layers in [0, 1]."""
    total = 0.0
    for h in layers:
        rho = h.mean(dim=0).clamp(1e-6, 1 - 1e-6)  # (units,)
        total = total + (target * torch.log(target / rho)
                         + (1 - target) * torch.log((1 - target) / (1 - rho))).sum()
    return total


def train_dsae(clips: np.ndarray, config: DSAEConfig, seed: int = 0
               ) -> Tuple[DeepSparseAutoencoder, float]:
    """
    Train a DSAE on clips (N, clip_frames, 24, 3); return it and its last-epoch MSE.

    The MSE is of standardised coordinates: 1.0 means nothing is reconstructed.
    """
    assert clips.ndim == 4 and clips.shape[1] == config.clip_frames, \
        f'expected clips (N, {config.clip_frames}, 24, 3), got {clips.shape}'
    torch.manual_seed(seed)
    model = DeepSparseAutoencoder(config)
    data = torch.from_numpy(np.ascontiguousarray(clips, dtype=np.float32))
    model.set_clip_statistics(data)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    gen = torch.Generator().manual_seed(seed)
    mse = math.nan
    for _ in range(config.epochs):
        perm = torch.randperm(len(data), generator=gen)
        total, steps = 0.0, 0
        for i in range(0, len(perm), config.batch_size):
            x = data[perm[i:i + config.batch_size]]
            recon, layers = model(x)
            # The loss is taken on standardised coordinates, so every one counts alike.
            loss_mse = F.mse_loss((recon - x).flatten(1) / model.clip_std,
                                  torch.zeros_like(model.clip_std).expand(len(x), -1))
            code = layers[len(model.encoder) - 1]  # the sigmoid code is kept sparse
            loss = loss_mse + config.sparsity_weight * sparsity_penalty(
                (code,), config.sparsity_target)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            total, steps = total + loss_mse.item(), steps + 1
        mse = total / max(steps, 1)
    return model.eval(), mse
