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

"""One rank of test_ddp.py: train a tiny H-TE for a few steps and save its replica."""

import os
from pathlib import Path
import sys

from motionte_ros.config import from_dict
from motionte_ros.training import train
from motionte_ros.training.tiny import tiny_train_config
import torch


def main(out_dir: str) -> None:
    """Train under torchrun; write this rank's final weights to rank<r>.pt."""
    out = Path(out_dir)
    config = from_dict(train.TrainConfig, tiny_train_config(
        out / 'm.pt', epochs=2, synthetic_windows=128, batch_size=32, classifier_epochs=2))
    result = train.run(config, progress=False)
    torch.save(result.final_state, out / f"rank{os.environ['RANK']}.pt")


if __name__ == '__main__':
    main(sys.argv[1])
