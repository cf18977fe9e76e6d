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
The N-50-20-M action classifier on a temporal encoder's features (softmax over classes).

Its config describes it: the class names, the temperature that calibrates
its softmax (fitted on validation, `motionte classifier`) and the threshold
below which the calibrated top probability publishes `unknown_label`.
"""

from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn
import torch.nn.functional as F


@dataclass(frozen=True)
class ClassifierConfig:
    """Sizes of the action classifier: N inputs -> 50 -> 20 -> M classes."""

    input_units: int = 100                 # N: size of the feature layer it reads
    hidden_units: Tuple[int, ...] = (50, 20)  # sigmoid hidden layers
    num_classes: int = 10                  # M: len(labels.CLASS_NAMES)
    feature: str = 'bottleneck'            # which encoder feature it classifies
    class_names: Tuple[str, ...] = ()      # the M classes; () = the checkpoint's class_names
    temperature: float = 1.0               # logits are divided by it (1 = uncalibrated)
    unknown_threshold: float = 0.0         # calibrated top probability below it: unknown
    unknown_label: str = 'unknown'         # the label published then

    def __post_init__(self):
        """Check the values; raise ValueError naming the bad one."""
        if self.class_names and len(self.class_names) != self.num_classes:
            raise ValueError(f'ClassifierConfig: {len(self.class_names)} class_names for '
                             f'num_classes={self.num_classes}')
        if not self.temperature > 0:
            raise ValueError(f'ClassifierConfig: temperature must be > 0, got '
                             f'{self.temperature}')
        if not 0.0 <= self.unknown_threshold <= 1.0:
            raise ValueError('ClassifierConfig: unknown_threshold must lie in [0, 1], got '
                             f'{self.unknown_threshold}')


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
        """Return the calibrated softmax over classes (logits / temperature), (B, M)."""
        return torch.softmax(self.forward(features) / self.config.temperature, dim=-1)


def decide(probabilities: np.ndarray, unknown_threshold: float) -> np.ndarray:
    """Return class indices (B,) of probabilities (B, M); M (unknown) where the top < threshold."""
    probabilities = np.asarray(probabilities)
    best = probabilities.argmax(axis=-1)
    return np.where(probabilities.max(axis=-1) < unknown_threshold,
                    probabilities.shape[-1], best)


def fit_classifier(features: np.ndarray, labels: np.ndarray, num_classes: int,
                   hidden_units: Tuple[int, ...] = (50, 20), epochs: int = 40,
                   lr: float = 3e-3, batch_size: int = 256, seed: int = 0,
                   feature: str = 'bottleneck', class_names: Sequence[str] = (),
                   outliers: Optional[np.ndarray] = None, outlier_weight: float = 0.0
                   ) -> ActionClassifier:
    """
    Train an N-50-20-M classifier on features (N, D) with class-balanced cross-entropy.

    `outliers` (N_o, D): features of motions in none of the classes; with
    outlier_weight > 0 their cross-entropy to the uniform distribution is
    added (outlier exposure, Hendrycks et al. 2019), so such motion gets a
    low top probability and can be published as unknown.
    """
    assert features.ndim == 2 and len(features) == len(labels) > 1, \
        f'expected (N, D) features and N labels, got {features.shape} and {len(labels)}'
    assert labels.min() >= 0 and labels.max() < num_classes, \
        f'labels must lie in 0..{num_classes - 1}'
    torch.manual_seed(seed)
    x = torch.from_numpy(np.ascontiguousarray(features, dtype=np.float32))
    y = torch.from_numpy(np.asarray(labels, dtype=np.int64))
    clf = ActionClassifier(ClassifierConfig(input_units=x.shape[1], hidden_units=hidden_units,
                                            num_classes=num_classes, feature=feature,
                                            class_names=tuple(class_names)))
    clf.set_feature_statistics(x)
    counts = torch.bincount(y, minlength=num_classes).float()
    # Classes absent from training get weight 0; the others weigh the same in total.
    weight = torch.where(counts > 0, counts.sum() / (counts.clamp_min(1) * (counts > 0).sum()),
                         torch.zeros_like(counts))
    use_outliers = outliers is not None and len(outliers) > 0 and outlier_weight > 0
    if use_outliers:
        x_out = torch.from_numpy(np.ascontiguousarray(outliers, dtype=np.float32))
    optimizer = torch.optim.Adam(clf.parameters(), lr=lr)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        perm = torch.randperm(len(x), generator=gen)
        steps = range(0, len(perm), batch_size)
        if use_outliers:  # one outlier batch beside each batch of the classes
            perm_out = torch.randint(len(x_out), (len(steps), batch_size), generator=gen)
        for step, i in enumerate(steps):
            idx = perm[i:i + batch_size]
            loss = F.cross_entropy(clf(x[idx]), y[idx], weight=weight)
            if use_outliers:
                log_p = torch.log_softmax(clf(x_out[perm_out[step]]), dim=-1)
                loss = loss - outlier_weight * log_p.mean()
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
    return clf.eval()
