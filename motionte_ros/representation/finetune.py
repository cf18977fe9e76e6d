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
Fine-tune a trained temporal encoder (H-TE-F): `motionte represent finetune`.

The encoder is trained further on the training windows of one action (or
of all, `action: ''`), with the same loss as train.py and its input
dropout at the final probability; optionally with limb dropout, which
zeroes one random limb (skeleton.LIMBS) of the input window, so the model
learns to predict with a missing limb (missing_limbs.py).  The error table
before and after, on the seeded test windows of `motionte evaluate`, is
reported for the action and averaged over all actions.  The fine-tuned
model is saved as a new checkpoint (without the action classifier, whose
features it changed).
"""

import argparse
import copy
from dataclasses import dataclass, field
import sys
import time
from typing import Any, Dict, Tuple

from motionte_ros import cpu, metrics
from motionte_ros.body import skeleton
from motionte_ros.config import from_dict, load_yaml, to_dict, write_json
from motionte_ros.data import labels
from motionte_ros.models import checkpoint
from motionte_ros.models import registry
from motionte_ros.training import evaluate
from motionte_ros.training.train import prediction_loss
import numpy as np
import torch

MODELS = ('before', 'after', 'zero_velocity')  # rows of the error table


@dataclass(frozen=True)
class FinetuneConfig:
    """What the encoder is fine-tuned on, how long, and how it is scored."""

    data: Dict[str, Any] = field(default_factory=dict)  # DataConfig fields (data/dataset.py)
    action: str = 'walking'              # class trained on; '' = every training window
    limb_dropout: float = 0.0            # probability a window loses one random limb
    train_stride_frames: int = 2         # frames between training windows (as train_*.yaml)
    epochs: int = 4                      # passes over the (capped) training windows
    max_train_windows: int = 6000        # seeded cap on training windows (0: all)
    batch_size: int = 200                # windows per step
    lr: float = 3e-4                     # Adam learning rate
    velocity_loss_weight: float = 0.0    # as train.py
    loss_norm: str = 'squared'           # as train.py: the recipe the checkpoint was trained with
    time_budget_s: float = 240.0         # stop after the epoch that passes this time (0: none)
    windows_per_action: int = 500        # seeded test windows per action scored
    horizons_ms: Tuple[int, ...] = metrics.HORIZONS_MS  # horizons reported, milliseconds
    seed: int = 0                        # seeds the subset, shuffling and dropout
    num_threads: int = 2                 # CPU threads


def drop_limbs(x: torch.Tensor, p: float, generator: torch.Generator) -> torch.Tensor:
    """Zero one random limb of each window (B, T, 24, 3) with probability `p`."""
    assert 0.0 <= p <= 1.0, f'limb dropout must lie in [0, 1], got {p}'
    if p == 0.0:
        return x
    limbs = list(skeleton.LIMB_JOINT_INDICES.values())
    hit = torch.rand(x.shape[0], generator=generator) < p
    choice = torch.randint(len(limbs), (x.shape[0],), generator=generator)
    mask = torch.ones(x.shape[0], 1, skeleton.NUM_JOINTS, 1, dtype=x.dtype)
    for b in torch.nonzero(hit).flatten().tolist():
        mask[b, 0, list(limbs[int(choice[b])])] = 0.0
    return x * mask


def finetune_model(model, windows, indices: np.ndarray, config: FinetuneConfig):
    """
    Train `model` in place on the windows at `indices`; return the per-epoch losses.

    A model that observes fewer frames than the windows hold sees their last ones.
    """
    torch.manual_seed(config.seed)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    gen = torch.Generator().manual_seed(config.seed)
    steps = max(1, len(indices) // config.batch_size)
    history, start = [], time.monotonic()
    for epoch in range(config.epochs):
        model.train()
        perm = indices[torch.randperm(len(indices), generator=gen).numpy()]
        total = 0.0
        for s in range(steps):
            x, y = windows.gather(perm[s * config.batch_size:(s + 1) * config.batch_size])
            x = torch.from_numpy(x[:, -model.input_frames:])  # (b, T_in, J, 3)
            y = torch.from_numpy(y)
            pred = model(drop_limbs(x, config.limb_dropout, gen))
            loss = prediction_loss(pred, y, x[:, -1:], config.velocity_loss_weight,
                                   norm=config.loss_norm)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            total += loss.item()
        history.append({'epoch': epoch + 1, 'loss': total / steps,
                        'elapsed_s': time.monotonic() - start})
        if config.time_budget_s > 0 and time.monotonic() - start > config.time_budget_s:
            break
    return model.eval(), history


def run(checkpoint_path, config: FinetuneConfig = FinetuneConfig(), output=None,
        train_windows=None, test_windows=None, fps=None) -> Dict[str, Any]:
    """Fine-tune a checkpoint's encoder; return the error tables before and after."""
    cpu.use_cpu(config.num_threads)
    if config.action and config.action not in labels.CLASS_NAMES:
        raise ValueError(f'unknown action {config.action!r}; expected one of '
                         f"{labels.CLASS_NAMES} or ''")
    ckpt = checkpoint.load(checkpoint_path)
    if train_windows is None or test_windows is None:
        from motionte_ros.data.dataset import build_dataset, DataConfig
        data_config = from_dict(DataConfig, dict(config.data), where='data')
        ds = build_dataset(data_config)
        train_windows = ds.windows('train', stride_frames=config.train_stride_frames)
        test_windows, fps = ds.windows('test'), float(data_config.fps)
    assert fps is not None, 'pass the fps of the windows'
    label = labels.class_index(config.action) if config.action else None
    idx = np.arange(len(train_windows))
    if label is not None:
        idx = np.flatnonzero(np.asarray(train_windows.labels) == label)
    if len(idx) < config.batch_size:
        raise ValueError(f'{len(idx)} training windows of {config.action or "all actions"}, '
                         f'fewer than one batch of {config.batch_size}')
    if 0 < config.max_train_windows < len(idx):
        rng = np.random.default_rng(config.seed)
        idx = np.sort(rng.choice(idx, size=config.max_train_windows, replace=False))
    test_idx = evaluate.select_windows(test_windows.labels, config.windows_per_action,
                                       config.seed)
    if label is not None and not np.any(np.asarray(test_windows.labels)[test_idx] == label):
        raise ValueError(f'no test windows of {config.action!r} to score the fine-tuning on')
    tuned, history = finetune_model(copy.deepcopy(ckpt.model), train_windows, idx, config)
    zero = registry.build('zero_velocity', {'input_frames': test_windows.input_frames,
                                            'output_frames': test_windows.output_frames})
    fitted = (lambda model: evaluate.for_windows(model, test_windows.input_frames))
    scored = evaluate.score({'before': fitted(ckpt.model), 'after': fitted(tuned),
                             'zero_velocity': zero},
                            test_windows, test_idx, fps, config.horizons_ms)
    action = config.action
    result = {'config': to_dict(config), 'checkpoint': str(ckpt.path), 'fps': fps,
              'train_windows': int(len(idx)), 'history': history,
              'test_windows': int(len(test_idx)),
              'average': {k: scored[k]['average'] for k in MODELS},
              'per_action': {k: scored[k]['per_action'] for k in MODELS}}
    if action:
        result['action'] = {k: scored[k]['per_action'][action] for k in MODELS}
    if output:
        metrics_out = {'finetune': {'action': action, 'limb_dropout': config.limb_dropout,
                                    'source': str(ckpt.path), 'history': history},
                       'test_after': result['average']['after']}
        checkpoint.save(output, tuned, fps=ckpt.fps,
                        train_config={**ckpt.train_config, 'finetune': to_dict(config)},
                        metrics=metrics_out, data_fingerprint=ckpt.data_fingerprint,
                        data_summary=ckpt.data_summary,
                        extra={'finetuned_from': str(ckpt.path)}, class_names=ckpt.class_names)
        result['written'] = str(output)
    return result


def format_table(result: Dict[str, Any]) -> str:
    """Return the before/after MPJPE (mm) of the action and averaged over actions."""
    horizons = list(result['config']['horizons_ms'])
    lines = [f"MPJPE (mm) on {result['test_windows']} test windows; horizon (ms):",
             f"{'scored on':<24s}{'model':<15s}" + ''.join(f'{h:>8}' for h in horizons)]
    blocks = []
    if 'action' in result:
        blocks.append((result['config']['action'], result['action']))
    blocks.append(('average over actions', result['average']))
    for title, rows in blocks:
        for name in MODELS:
            lines.append(f'{title:<24s}{name:<15s}'
                         + ''.join(f'{rows[name][h]:8.1f}' for h in horizons))
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run `motionte represent finetune --checkpoint C.pt --output F.pt [--json PATH]`."""
    parser = argparse.ArgumentParser(prog='motionte represent finetune',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--checkpoint', required=True, help='trained temporal encoder')
    parser.add_argument('--output', help='write the fine-tuned checkpoint here')
    parser.add_argument('--config', help='YAML with a finetune: section '
                        '(config/represent.yaml)')
    parser.add_argument('--section', default='finetune', help='YAML section to read')
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    config = (load_yaml(FinetuneConfig, args.config, section=args.section) if args.config
              else FinetuneConfig())
    result = run(args.checkpoint, config, output=args.output)
    print(format_table(result))
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == '__main__':
    sys.exit(main())
