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
Prediction with a missing limb (the paper's Table 3).

`motionte represent limbs --checkpoint S.pt C.pt H.pt --json R.json`

One limb (skeleton.LIMBS: trunk, arms, legs) is zeroed in the normalised
input over the whole input window, i.e. its joints sit at the trial's mean
pose, as a lost marker set would be filled in.  The error is the package's
MPJPE (metrics.py) of all joints, scored with evaluate.score on the same
seeded test windows as `motionte evaluate`, beside the intact input.
"""

import argparse
from dataclasses import dataclass, field
from pathlib import Path
import sys
from typing import Any, Dict, Sequence, Tuple

from motionte_ros import cpu, metrics
from motionte_ros.body import skeleton
from motionte_ros.config import load_yaml, to_dict, write_json
from motionte_ros.models import checkpoint
from motionte_ros.models import registry
from motionte_ros.training import evaluate
import numpy as np
import torch
from torch import nn

INTACT = 'intact'


@dataclass(frozen=True)
class LimbsConfig:
    """Which limbs are removed and which windows are scored."""

    data: Dict[str, Any] = field(default_factory=dict)  # DataConfig fields (data/dataset.py)
    split: str = 'test'                  # the subject-disjoint split scored
    limbs: Tuple[str, ...] = skeleton.LIMB_NAMES  # limbs removed, one at a time
    horizons_ms: Tuple[int, ...] = metrics.HORIZONS_MS  # horizons reported, milliseconds
    windows_per_action: int = 500        # at most this many seeded windows per action
    seed: int = 0                        # seeds the choice of windows
    batch_size: int = 500                # windows per forward pass
    num_threads: int = 2                 # CPU threads


def zero_limb(x: torch.Tensor, limb: str) -> torch.Tensor:
    """Return normalised windows (B, T, 24, 3) with one limb's joints set to 0 in every frame."""
    if limb not in skeleton.LIMB_JOINT_INDICES:
        raise ValueError(f'unknown limb {limb!r}; expected one of {skeleton.LIMB_NAMES}')
    out = x.clone()
    out[:, :, list(skeleton.LIMB_JOINT_INDICES[limb])] = 0.0
    return out


class WithoutLimb(nn.Module):
    """A temporal encoder whose input has one limb removed."""

    def __init__(self, model: nn.Module, limb: str):
        super().__init__()
        zero_limb(torch.zeros(1, 1, skeleton.NUM_JOINTS, 3), limb)  # checks the name
        self.model = model
        self.limb = limb

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Predict (B, T_out, 24, 3) from the input (B, T_in, 24, 3) without the limb."""
        return self.model(zero_limb(x, self.limb))


def run(checkpoint_paths: Sequence, config: LimbsConfig = LimbsConfig(), windows=None,
        fps=None) -> Dict[str, Any]:
    """Score every checkpoint on intact inputs and with each limb removed."""
    cpu.use_cpu(config.num_threads)
    loaded = [checkpoint.load(p) for p in checkpoint_paths]
    assert loaded, 'need at least one checkpoint'
    if windows is None:
        eval_config = evaluate.EvalConfig(data=dict(config.data), split=config.split)
        windows, fps, _ = evaluate.load_test_windows(eval_config)
    assert fps is not None, 'pass the fps of the windows'
    indices = evaluate.select_windows(windows.labels, config.windows_per_action, config.seed)
    assert len(indices) > 0, 'no windows to score'
    out = {}
    for ckpt in loaded:
        model = evaluate.for_windows(ckpt.model, windows.input_frames)
        models = {INTACT: model}
        models.update({limb: WithoutLimb(model, limb) for limb in config.limbs})
        scored = evaluate.score(models, windows, indices, fps, config.horizons_ms,
                                config.batch_size)
        name = Path(ckpt.path).stem
        while name in out:
            name += "'"
        out[name] = {cond: {'average': r['average'], 'per_action': r['per_action']}
                     for cond, r in scored.items()}
        out[name]['path'] = str(ckpt.path)
    # The zero-velocity baseline on the intact input, as `motionte evaluate` prints it.
    zero = registry.build('zero_velocity', {'input_frames': windows.input_frames,
                                            'output_frames': windows.output_frames})
    baseline = evaluate.score({'zero_velocity': zero}, windows, indices, fps,
                              config.horizons_ms, config.batch_size)['zero_velocity']
    out['zero_velocity'] = {INTACT: {'average': baseline['average'],
                                     'per_action': baseline['per_action']}}
    labels = np.asarray(windows.labels)[indices]
    counts = {evaluate.action_name(int(k)): int((labels == k).sum()) for k in np.unique(labels)}
    return {'config': to_dict(config), 'fps': fps, 'windows': int(len(indices)),
            'windows_per_action': counts, 'models': out}


def format_table(result: Dict[str, Any]) -> str:
    """Return MPJPE (mm) per model and removed limb, averaged over actions."""
    horizons = list(result['config']['horizons_ms'])
    lines = [f"MPJPE (mm), average over actions, {result['windows']} windows; horizon (ms):",
             f"{'model':<22s}{'missing':<12s}" + ''.join(f'{h:>8}' for h in horizons)]
    for name, conds in result['models'].items():
        for cond, r in conds.items():
            if cond == 'path':
                continue
            lines.append(f'{name:<22s}{cond:<12s}'
                         + ''.join(f"{r['average'][h]:8.1f}" for h in horizons))
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run `motionte represent limbs --checkpoint A.pt [B.pt ...] [--json PATH]`."""
    parser = argparse.ArgumentParser(prog='motionte represent limbs',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', nargs='+', required=True, help='temporal encoders')
    parser.add_argument('--config', help='YAML with a limbs: section (config/represent.yaml)')
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    config = (load_yaml(LimbsConfig, args.config, section='limbs') if args.config
              else LimbsConfig())
    result = run(args.checkpoint, config)
    print(format_table(result))
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
