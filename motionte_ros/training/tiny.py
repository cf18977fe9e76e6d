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
A tiny trained checkpoint with the shipped model's window, for tests and the demo's smoke mode.

`make_tiny_checkpoint(path)` trains a small H-TE on synthetic motion
(`data.synthetic`) in a few seconds on one CPU thread; node tests and
subprocess tests call it.
"""

from pathlib import Path

from motionte_ros.config import from_dict
from motionte_ros.training import train


def tiny_train_config(output_path, **overrides) -> dict:
    """Return the config dict of the tiny synthetic training run."""
    values = {
        'model': 'h_te',
        'model_config': {'joint_units': 4, 'limb_units': 8, 'node_units': 8, 'body_units': 16,
                         'bottleneck_units': 8, 'upper_units': 16, 'init': 'xavier',
                         'residual': True},
        'recipe': 'modern', 'optimizer': 'adam', 'lr': 3e-3, 'momentum': 0.9,
        'weight_decay': 0.0, 'synthetic_windows': 256, 'epochs': 3, 'batch_size': 64,
        'max_val_windows': 64, 'classifier_epochs': 20, 'num_threads': 1, 'seed': 0,
        'output': str(output_path),
    }
    values.update(overrides)
    return values


# The shipped model's window: it observes 10 frames and forecasts 100 (60 Hz).
SHIPPED_INPUT_FRAMES = 10
SHIPPED_OUTPUT_FRAMES = 100


def make_tiny_checkpoint(path, input_frames: int = 100,
                         output_frames: int = SHIPPED_OUTPUT_FRAMES) -> Path:
    """Train a tiny H-TE on synthetic motion (a few seconds) and save it to `path`."""
    values = tiny_train_config(path)
    values['model_config'] = dict(values['model_config'], input_frames=int(input_frames),
                                  output_frames=int(output_frames))
    config = from_dict(train.TrainConfig, values)
    train.run(config, progress=False)
    return Path(path)
