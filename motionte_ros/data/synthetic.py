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
Synthetic motion: smooth periodic windows around the rest pose, for training smoke runs and tests.

`synthetic_windows(n)` stands in for real windows wherever a config sets
`synthetic_windows` (the tiny checkpoint of `training.tiny`, the tests).
"""

from dataclasses import dataclass
from typing import Tuple

from motionte_ros.body import skeleton
import numpy as np

SYNTHETIC_FPS = 60.0


@dataclass(frozen=True)
class Windows:
    """Input/target window pairs: the fields the trainer and evaluator read."""

    inputs: np.ndarray   # (N, T_in, 24, 3) float32, normalised, metres
    targets: np.ndarray  # (N, T_out, 24, 3) float32, the next window
    labels: np.ndarray   # (N,) int64 class index, -1 = other

    def __len__(self) -> int:
        """Return the number of windows."""
        return int(self.inputs.shape[0])

    @property
    def input_frames(self) -> int:
        """Return the frames of an input window."""
        return int(self.inputs.shape[1])

    @property
    def output_frames(self) -> int:
        """Return the frames of a target window."""
        return int(self.targets.shape[1])

    def gather(self, indices) -> Tuple[np.ndarray, np.ndarray]:
        """Return (inputs, targets) of the windows at `indices`, as data.windows.WindowSet."""
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        return self.inputs[indices], self.targets[indices]


def synthetic_windows(num_windows: int, seed: int = 0, input_frames: int = 100,
                      output_frames: int = 100, num_classes: int = 3,
                      fps: float = SYNTHETIC_FPS) -> Windows:
    """
    Return windows of smooth periodic motion around the rest pose.

    Every joint of a window swings sinusoidally with one shared frequency
    (its class: 0.5, 1.0, 1.5 Hz, ...) and per-joint amplitude and phase; the
    root stays at zero and the pose mean is removed, as in real windows.
    """
    assert num_windows > 0, f'need at least one window, got {num_windows}'
    rng = np.random.default_rng(seed)
    frames = input_frames + output_frames
    t_s = np.arange(frames) / fps  # (T,)
    labels = rng.integers(0, num_classes, size=num_windows)
    freq_hz = 0.5 * (1 + labels) * rng.uniform(0.9, 1.1, size=num_windows)
    amp_m = rng.uniform(0.02, 0.15, size=(num_windows, 1, skeleton.NUM_JOINTS, 3))
    phase = rng.uniform(0, 2 * np.pi, size=(num_windows, 1, skeleton.NUM_JOINTS, 3))
    angle = 2 * np.pi * freq_hz[:, None, None, None] * t_s[None, :, None, None] + phase
    motion = amp_m * np.sin(angle)  # (N, T, J, 3)
    motion[:, :, 0] = 0.0  # root removed
    pose = skeleton.rest_pose_m() - skeleton.rest_pose_m().mean(axis=0)
    pose[0] = 0.0
    positions = (motion + 0.3 * pose).astype(np.float32)
    return Windows(inputs=positions[:, :input_frames].copy(),
                   targets=positions[:, input_frames:].copy(),
                   labels=labels.astype(np.int64))
