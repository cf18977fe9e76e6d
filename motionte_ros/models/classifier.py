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

"""The N-50-20-M action classifier on a temporal encoder's features (softmax over classes)."""

from dataclasses import dataclass
from typing import Tuple

import torch
from torch import nn


@dataclass(frozen=True)
class ClassifierConfig:
    """Sizes of the action classifier: N inputs -> 50 -> 20 -> M classes."""

    input_units: int = 100                 # N: size of the feature layer it reads
    hidden_units: Tuple[int, ...] = (50, 20)  # sigmoid hidden layers
    num_classes: int = 10                  # M: len(labels.CLASS_NAMES)
    feature: str = 'bottleneck'            # which encoder feature it classifies


class ActionClassifier(nn.Module):
    """Fully connected sigmoid classifier returning logits (B, M); softmax gives probabilities."""

    def __init__(self, config: ClassifierConfig):
        super().__init__()
        self.config = config
        sizes = (config.input_units,) + tuple(config.hidden_units)
        layers = []
        for a, b in zip(sizes[:-1], sizes[1:]):
            layers += [nn.Linear(a, b), nn.Sigmoid()]
        layers.append(nn.Linear(sizes[-1], config.num_classes))
        self.net = nn.Sequential(*layers)
        # Bottleneck units are linear and unbounded: standardise them with the
        # training features' statistics (set by the trainer, saved in the state).
        self.register_buffer('feature_mean', torch.zeros(config.input_units))
        self.register_buffer('feature_std', torch.ones(config.input_units))

    def set_feature_statistics(self, features: torch.Tensor) -> None:
        """Standardise inputs with the mean and std of training features (B, N)."""
        self.feature_mean.copy_(features.mean(dim=0))
        self.feature_std.copy_(features.std(dim=0).clamp_min(1e-6))

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        """Map features (B, N) to class logits (B, M)."""
        if not (features.dim() == 2 and features.shape[1] == self.config.input_units):
            raise ValueError(f'expected features (B, {self.config.input_units}), got '
                             f'{tuple(features.shape)}')
        return self.net((features - self.feature_mean) / self.feature_std)

    def probabilities(self, features: torch.Tensor) -> torch.Tensor:
        """Return the softmax over classes, (B, M) probabilities."""
        return torch.softmax(self.forward(features), dim=-1)
