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
Train a temporal encoder and its action classifier: `motionte train --config C.yaml`.

Seeded; a tqdm bar shows the loss; the validation MPJPE is computed every
epoch and the best weights are kept in the checkpoint (`output`), with the
optimizer and epoch state beside it (`<output>.state.pt`) for `--resume`.
Under `torchrun` the model is wrapped in DistributedDataParallel (gloo on
CPU, nccl on GPU); each rank trains on its own shard of every epoch.
After the encoder, the N-50-20-M action classifier is trained on the best
encoder's bottleneck features of the training windows (label -1, 'other',
is ignored) and stored in the same checkpoint; `motionte classifier`
(action_classifier.py) replaces it by the calibrated one with `unknown`.
"""

import argparse
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
import sys
import time
from typing import Any, Dict, List, Optional, Tuple

from motionte_ros import cpu, metrics
from motionte_ros.body import skeleton
from motionte_ros.config import from_dict, load_yaml, to_dict, write_json
from motionte_ros.data.labels import CLASS_NAMES
from motionte_ros.data.synthetic import SYNTHETIC_FPS, synthetic_windows
from motionte_ros.models import checkpoint
from motionte_ros.models import registry
from motionte_ros.models.classifier import ActionClassifier, fit_classifier
import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as F
from tqdm import tqdm


MAX_CLASSIFIER_WINDOWS = 20000  # training windows the action classifier sees at most


@dataclass(frozen=True)
class TrainConfig:
    """Everything one training run needs; YAML files in config/ load into it."""

    model: str = 'h_te'                  # registry name: s_te, c_te or h_te
    model_config: Dict[str, Any] = field(default_factory=dict)  # the model config's fields
    recipe: str = 'paper'                # label recorded with the model: 'paper' or 'modern'
    data: Dict[str, Any] = field(default_factory=dict)  # DataConfig fields (data/dataset.py)
    synthetic_windows: int = 0           # > 0: train on this many synthetic windows instead
    epochs: int = 20                     # passes over the training windows
    batch_size: int = 400                # windows per step, summed over all ranks
    optimizer: str = 'sgd'               # 'sgd' (paper: momentum, weight decay) or 'adam'
    lr: float = 0.01                     # learning rate
    momentum: float = 0.9                # SGD momentum
    weight_decay: float = 5e-4           # L2 penalty (SGD) / decoupled decay (Adam: AdamW)
    lr_final_fraction: float = 1.0       # cosine decay to lr * this over the epochs; 1 = none
    input_dropout_start: float = 0.1     # input dropout in the first epoch
    input_dropout_end: float = 0.3       # input dropout in the last epoch (and for MC dropout)
    velocity_loss_weight: float = 0.0    # weight of the frame-difference (velocity) term
    # 'sum': 1/2 squared error summed over a window's 3 x 24 x T numbers, averaged over
    # windows (Caffe's Euclidean loss, the paper's); 'mean': mean over every number.
    loss_reduction: str = 'sum'
    # 'squared': squared error of each coordinate (the paper's); 'euclidean': the
    # Euclidean distance of each joint, the error the benchmarks report (MPJPE).
    loss_norm: str = 'squared'
    augment_yaw: bool = False            # rotate each training window about Z at random
    augment_mirror: bool = False         # mirror half the training windows left <-> right
    # Time-warp each training window to a speed drawn uniformly from [min, max] (0.5:
    # half as fast); 1, 1 = off.
    augment_speed_min: float = 1.0
    augment_speed_max: float = 1.0
    # This share of each batch's windows degraded like a camera body tracker
    # (data/tracker_degradation.degrade_windows: camera tilt, its frame rate, jitter,
    # dropped and inferred joints on the input; tilt on the target); 0 = off.
    # augment_tracker: TrackerDegradation fields ({}: its defaults, the tracker set's).
    augment_tracker_fraction: float = 0.0
    augment_tracker: Dict[str, Any] = field(default_factory=dict)
    # The degraded windows' bone lengths scaled by factors drawn in [1 - this, 1 + this].
    augment_bone_scale: float = 0.0
    # Weight of output frame t in the loss proportional to t ** -p (mean 1); 0 = uniform.
    loss_horizon_power: float = 0.0
    # Start from this checkpoint's weights (a fine-tune: its model and model config must
    # be this run's); '' = a fresh start from `init` in model_config.
    init_checkpoint: str = ''
    max_train_windows: int = 0           # > 0: a seeded subset of this many training windows
    max_val_windows: int = 2000          # seeded subset of validation windows scored per epoch
    time_budget_s: float = 0.0           # > 0: stop after the epoch that passes this time
    classifier_epochs: int = 30          # epochs of the action classifier (0: no classifier)
    classifier_lr: float = 3e-3          # Adam learning rate of the action classifier
    seed: int = 0                        # seeds weights, shuffling, dropout and subsets
    num_threads: int = 2                 # CPU threads per process
    output: str = 'models/h_te_cmu.pt'   # checkpoint path; the state goes beside it


@dataclass
class TrainResult:
    """What a run returns: the best model (every rank), its history, the last weights."""

    model: torch.nn.Module
    checkpoint_path: Path
    history: List[Dict[str, float]]
    best_val_mm: float
    metrics: Dict[str, Any]
    final_state: Dict[str, torch.Tensor] = field(default_factory=dict)  # last replica


def state_path_of(output) -> Path:
    """Return the path of the resumable training state beside checkpoint `output`."""
    output = Path(output)
    return output.with_name(output.stem + '.state.pt')


def dropout_at(config: TrainConfig, epoch: int) -> float:
    """Return the input dropout of `epoch`: linear from start to end over the epochs."""
    if config.epochs <= 1:
        return config.input_dropout_end
    frac = min(1.0, epoch / (config.epochs - 1))
    return config.input_dropout_start + frac * (config.input_dropout_end
                                                - config.input_dropout_start)


def lr_at(config: TrainConfig, epoch: int) -> float:
    """Return the learning rate of `epoch` (cosine from lr to lr * lr_final_fraction)."""
    if config.epochs <= 1:
        return config.lr
    frac = min(1.0, epoch / (config.epochs - 1))
    low = config.lr * config.lr_final_fraction
    return low + 0.5 * (config.lr - low) * (1.0 + math.cos(math.pi * frac))


def horizon_weights(frames: int, power: float) -> torch.Tensor:
    """Return (frames,) loss weights proportional to t ** -power, t = 1..frames, mean 1."""
    w = torch.arange(1, frames + 1, dtype=torch.float32) ** -float(power)
    return w * (frames / w.sum())


def prediction_loss(pred: torch.Tensor, target: torch.Tensor, last_input: torch.Tensor,
                    velocity_weight: float, reduction: str = 'sum',
                    norm: str = 'squared', horizon_power: float = 0.0) -> torch.Tensor:
    """
    Return the position error of (B, T, J, 3) windows plus the weighted velocity error.

    `horizon_power` p > 0 weighs output frame t by t ** -p (mean weight 1).
    """
    assert reduction in ('sum', 'mean'), f"reduction must be 'sum' or 'mean', got {reduction}"
    assert norm in ('squared', 'euclidean'), f"norm must be 'squared' or 'euclidean', got {norm}"
    weight = (horizon_weights(pred.shape[1], horizon_power).to(pred).view(1, -1, 1, 1)
              if horizon_power else None)

    def error(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        if norm == 'squared':
            if weight is None:
                return F.mse_loss(a, b)
            return (((a - b) ** 2) * weight).mean()
        # The norm's gradient is undefined at 0: keep it finite where a joint is exact.
        dist = torch.sqrt(((a - b) ** 2).sum(-1, keepdim=True) + 1e-12)
        return (dist if weight is None else dist * weight).mean()

    # 'sum': per window, 1/2 the squared norm of its error ('squared') or the sum of
    # its joints' distances ('euclidean'), averaged over windows.
    if reduction == 'mean':
        scale = 1.0
    else:
        scale = 0.5 * pred[0].numel() if norm == 'squared' else pred[0].numel() / 3
    loss = error(pred, target)
    if velocity_weight > 0:
        # Frame differences, the first one taken from the last observed pose.
        pv = torch.diff(torch.cat([last_input, pred], dim=1), dim=1)
        tv = torch.diff(torch.cat([last_input, target], dim=1), dim=1)
        loss = loss + velocity_weight * error(pv, tv)
    return scale * loss


def augment(x: torch.Tensor, y: torch.Tensor, yaw: bool, mirror: bool
            ) -> Tuple[torch.Tensor, torch.Tensor]:
    """
    Return windows (b, T, 24, 3) turned about Z and/or mirrored, the same for x and y.

    Both keep the normalisation: root removal and the trial's mean pose commute
    with a rotation about the vertical through the root and with mirroring
    (Y -> -Y and the left and right joints swapped, skeleton.MIRROR_INDEX).
    """
    if mirror:
        flip = torch.rand(x.shape[0]) < 0.5  # (b,)
        sign = torch.tensor([1.0, -1.0, 1.0], dtype=x.dtype)
        index = list(skeleton.MIRROR_INDEX)
        x = torch.where(flip.view(-1, 1, 1, 1), x[:, :, index] * sign, x)
        y = torch.where(flip.view(-1, 1, 1, 1), y[:, :, index] * sign, y)
    if yaw:
        angle = 2 * math.pi * torch.rand(x.shape[0])
        c, s = torch.cos(angle).to(x.dtype), torch.sin(angle).to(x.dtype)
        zero, one = torch.zeros_like(c), torch.ones_like(c)
        rot = torch.stack([c, -s, zero, s, c, zero, zero, zero, one], dim=1).view(-1, 3, 3)
        rot_t = rot.transpose(1, 2).unsqueeze(1)  # (b, 1, 3, 3): row vectors times R^T
        x = x @ rot_t
        y = y @ rot_t
    return x, y


class Split:
    """A seeded selection of windows from a WindowSet, gathered batch by batch."""

    def __init__(self, windows, count: int, seed: int):
        """Select `count` windows (all if count <= 0 or larger than the set), seeded."""
        n = len(windows)
        indices = np.arange(n)
        if 0 < count < n:
            gen = torch.Generator().manual_seed(seed)
            indices = np.sort(torch.randperm(n, generator=gen)[:count].numpy())
        self.windows = windows
        self.indices = indices                               # (N,) into `windows`
        self.labels = np.asarray(windows.labels)[indices]    # (N,) int64, -1 = other

    def __len__(self) -> int:
        """Return the number of selected windows."""
        return int(len(self.indices))

    def gather(self, positions, speeds=None) -> Tuple[torch.Tensor, torch.Tensor]:
        """
        Return inputs and targets (b, T, 24, 3) of the selected windows at `positions`.

        `speeds` (b,): play each window that many times as fast (time warping).
        """
        index = self.indices[np.asarray(positions)]
        x, y = (self.windows.gather(index) if speeds is None
                else self.windows.gather_time_warped(index, speeds))
        return torch.from_numpy(np.ascontiguousarray(x)), torch.from_numpy(
            np.ascontiguousarray(y))

    def batches(self, positions=None, batch_size: int = 1000):
        """Yield (inputs, targets) in order, `batch_size` windows at a time."""
        positions = np.arange(len(self)) if positions is None else np.asarray(positions)
        for i in range(0, len(positions), batch_size):
            yield self.gather(positions[i:i + batch_size])


def load_data(config: TrainConfig, progress: bool = True):
    """Return the train and validation Splits, the frame rate and the data's description."""
    model_cfg = registry.make_config(config.model, config.model_config)
    if config.synthetic_windows > 0:
        kw = {'input_frames': model_cfg.input_frames, 'output_frames': model_cfg.output_frames}
        train = synthetic_windows(config.synthetic_windows, seed=config.seed, **kw)
        val = synthetic_windows(max(config.max_val_windows, 16), seed=config.seed + 1, **kw)
        info = {'fingerprint': f'synthetic-{config.synthetic_windows}-{config.seed}',
                'summary': {'source': 'synthetic', 'train_windows': len(train)}}
        fps = SYNTHETIC_FPS
    else:
        from motionte_ros.data.dataset import build_dataset, DataConfig
        data_config = from_dict(DataConfig, config.data, where='data')
        ds = build_dataset(data_config, progress=progress)
        train, val = ds.windows('train'), ds.windows('val')
        info = {'fingerprint': ds.fingerprint, 'summary': ds.summary()}
        fps = float(data_config.fps)
    assert train.inputs.shape[1] == model_cfg.input_frames and \
        train.targets.shape[1] == model_cfg.output_frames, \
        (f'data windows {train.inputs.shape[1]}->{train.targets.shape[1]} frames do not fit '
         f'the model ({model_cfg.input_frames}->{model_cfg.output_frames})')
    return (Split(train, config.max_train_windows, config.seed),
            Split(val, config.max_val_windows, config.seed + 1), fps, info)


def _distributed() -> Tuple[int, int, torch.device]:
    """Start the process group under torchrun; return (rank, world size, device)."""
    world = int(os.environ.get('WORLD_SIZE', '1'))
    cuda = torch.cuda.is_available()
    local_rank = int(os.environ.get('LOCAL_RANK', '0'))
    device = torch.device('cuda', local_rank) if cuda else torch.device('cpu')
    if world > 1 and not dist.is_initialized():
        if cuda:
            torch.cuda.set_device(device)
        dist.init_process_group(backend='nccl' if cuda else 'gloo')
    rank = dist.get_rank() if dist.is_initialized() else 0
    return rank, world, device


def make_optimizer(config: TrainConfig, model: torch.nn.Module) -> torch.optim.Optimizer:
    """Return the optimizer the config names."""
    if config.optimizer == 'sgd':
        return torch.optim.SGD(model.parameters(), lr=config.lr, momentum=config.momentum,
                               weight_decay=config.weight_decay)
    if config.optimizer == 'adam':
        return torch.optim.AdamW(model.parameters(), lr=config.lr,
                                 weight_decay=config.weight_decay)
    raise ValueError(f"unknown optimizer {config.optimizer!r}; expected 'sgd' or 'adam'")


@torch.no_grad()
def predict(model: torch.nn.Module, batches, device: torch.device = torch.device('cpu')
            ) -> Tuple[torch.Tensor, torch.Tensor]:
    """Run `model` in eval mode over (inputs, targets) batches; return (preds, targets)."""
    was_training = model.training
    model.eval()
    preds, targets = [], []
    for x, y in batches:
        preds.append(model(x.to(device)).cpu())
        targets.append(y)
    model.train(was_training)
    return torch.cat(preds), torch.cat(targets)


@torch.no_grad()
def encoder_features(model, batches, feature: str,
                     device: torch.device = torch.device('cpu')) -> torch.Tensor:
    """Return one feature layer (N, D) of `model` for (inputs, targets) batches."""
    model.eval()
    return torch.cat([model.features(x.to(device))[feature].cpu() for x, _ in batches])


def train_classifier(model, train: Split, val: Split, config: TrainConfig,
                     device: torch.device) -> Tuple[Optional[ActionClassifier], Dict]:
    """Train the N-50-20-M classifier on bottleneck features; return it and its accuracy."""
    feature = 'bottleneck'
    keep = np.flatnonzero(train.labels >= 0)
    if config.classifier_epochs <= 0 or len(keep) < 2:
        return None, {}
    if len(keep) > MAX_CLASSIFIER_WINDOWS:  # a seeded subset keeps this step short
        gen = torch.Generator().manual_seed(config.seed)
        keep = np.sort(keep[torch.randperm(len(keep), generator=gen)[
            :MAX_CLASSIFIER_WINDOWS].numpy()])
    feats = encoder_features(model, train.batches(keep), feature, device=device)
    labels = torch.as_tensor(train.labels[keep])
    # The one classifier trainer (models/classifier.py); `motionte classifier` replaces
    # this classifier by one with more data, calibration and `unknown`.
    clf = fit_classifier(feats.numpy(), labels.numpy(), len(CLASS_NAMES),
                         epochs=config.classifier_epochs, lr=config.classifier_lr,
                         seed=config.seed, feature=feature, class_names=CLASS_NAMES)
    clf.to(device)
    result = {'classifier_train_accuracy': _accuracy(clf, feats, labels, device)}
    keep_va = np.flatnonzero(val.labels >= 0)
    if len(keep_va) > 0:
        feats_va = encoder_features(model, val.batches(keep_va), feature, device=device)
        result['classifier_val_accuracy'] = _accuracy(
            clf, feats_va, torch.as_tensor(val.labels[keep_va]), device)
    return clf.cpu(), result


@torch.no_grad()
def _accuracy(clf, feats, labels, device) -> float:
    pred = clf(feats.to(device)).argmax(dim=1).cpu()
    return float((pred == labels).float().mean())


def _load_initial_weights(model: torch.nn.Module, config: TrainConfig) -> None:
    """Copy `config.init_checkpoint`'s weights into `model` (a fine-tune's start)."""
    start = checkpoint.load(config.init_checkpoint)
    built = checkpoint.plain(registry.config_dict(model))  # tuples as lists, as files hold
    changed = sorted(k for k in set(built) | set(start.model_config)
                     if k != 'input_dropout' and built.get(k) != start.model_config.get(k))
    if start.model_name != config.model or changed:
        raise ValueError(f'init_checkpoint {config.init_checkpoint} holds a {start.model_name} '
                         f"that differs from this run's {config.model} in "
                         f'{changed or "the model name"}: set model and model_config to its')
    model.load_state_dict(start.model.state_dict())


def run(config: TrainConfig, resume: bool = False, progress: bool = True) -> TrainResult:
    """Train `config.model`; keep the best checkpoint; return the best model and history."""
    cpu.use_cpu(config.num_threads)
    rank, world, device = _distributed()
    assert config.batch_size % world == 0, \
        f'batch size {config.batch_size} must divide among {world} ranks'
    torch.manual_seed(config.seed)
    train, val, fps, info = load_data(config, progress and rank == 0)
    lo, hi = config.augment_speed_min, config.augment_speed_max
    warp = (lo, hi) != (1.0, 1.0)
    if warp and not hasattr(train.windows, 'gather_time_warped'):
        raise ValueError('augment_speed_min/max need recorded windows (data:), '
                         'not synthetic_windows')
    if not 0.0 < lo <= hi:
        raise ValueError(f'need 0 < augment_speed_min <= augment_speed_max, got {lo}, {hi}')
    degradation = _tracker_augmentation(config)
    val_batches = list(val.batches()) if rank == 0 else []  # gathered once, scored per epoch
    model = registry.build(config.model, {**config.model_config,
                                          'input_dropout': config.input_dropout_end})
    if config.init_checkpoint and not resume:
        _load_initial_weights(model, config)
    model.to(device)
    optimizer = make_optimizer(config, model)
    output = Path(config.output)
    state_path = state_path_of(output)
    start_epoch, best_val, history = 0, math.inf, []
    if resume:
        if not state_path.is_file():
            raise FileNotFoundError(f'{state_path}: no training state to resume from')
        state = torch.load(state_path, map_location='cpu', weights_only=True)
        model.load_state_dict(state['model'])
        optimizer.load_state_dict(state['optimizer'])
        start_epoch, best_val, history = state['epoch'], state['best_val_mm'], state['history']
    net = model
    if world > 1:
        net = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[device.index] if device.type == 'cuda' else None)
    per_rank = config.batch_size // world
    steps = len(train) // config.batch_size
    assert steps > 0, f'{len(train)} training windows make no batch of {config.batch_size}'
    t_start = time.monotonic()
    train_time = 0.0
    for epoch in range(start_epoch, config.epochs):
        model.input_dropout = dropout_at(config, epoch)
        for group in optimizer.param_groups:
            group['lr'] = lr_at(config, epoch)
        # Same permutation on every rank (seeded by epoch); each takes its slice.
        perm = torch.randperm(len(train), generator=torch.Generator().manual_seed(
            config.seed * 1000 + epoch))
        torch.manual_seed(config.seed * 1000 + epoch * world + rank)  # dropout masks
        tracker_rng = np.random.default_rng([config.seed, epoch, rank, 27])
        net.train()
        total, t0 = 0.0, time.monotonic()
        bar = tqdm(range(steps), desc=f'{config.model} epoch {epoch + 1}/{config.epochs}',
                   disable=not (progress and rank == 0), leave=False, file=sys.stderr)
        for step in bar:
            idx = perm[step * config.batch_size:(step + 1) * config.batch_size]
            idx = idx[rank * per_rank:(rank + 1) * per_rank]
            speeds = None
            if warp:  # seeded by the torch.manual_seed above
                speeds = (lo + (hi - lo) * torch.rand(len(idx), dtype=torch.float64)).numpy()
            x, y = train.gather(idx.numpy(), speeds)
            if degradation is not None:
                x, y = _degrade_share(x, y, fps, config, degradation, tracker_rng)
            x, y = augment(x, y, config.augment_yaw, config.augment_mirror)
            x, y = x.to(device), y.to(device)  # (b, T, J, 3)
            loss = prediction_loss(net(x), y, x[:, -1:], config.velocity_loss_weight,
                                   config.loss_reduction, config.loss_norm,
                                   config.loss_horizon_power)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            total += float(loss.detach())
            bar.set_postfix(loss=f'{float(loss.detach()):.5f}')
        bar.close()
        train_time += time.monotonic() - t0
        entry = {'epoch': epoch + 1, 'loss': total / steps, 'input_dropout': model.input_dropout,
                 'lr': optimizer.param_groups[0]['lr'],
                 'windows_per_s': steps * config.batch_size / (time.monotonic() - t0)}
        stop = torch.zeros(1)
        if rank == 0:
            pred, target = predict(model, val_batches, device=device)
            entry['val_mpjpe_mm'] = metrics.mean_error_mm(pred, target)
            horizons = [ms for ms in metrics.HORIZONS_MS  # those the windows reach
                        if metrics.horizon_frame(ms, fps) <= target.shape[1]]
            entry.update({f'val_{ms}ms_mm': v for ms, v in metrics.mpjpe_at_horizons_mm(
                pred, target, fps, horizons).items()})
            history.append(entry)
            if entry['val_mpjpe_mm'] < best_val:
                best_val = entry['val_mpjpe_mm']
                _save(output, model, fps, config, info, history, best_val, None, {})
            torch.save({'model': model.state_dict(), 'optimizer': optimizer.state_dict(),
                        'epoch': epoch + 1, 'best_val_mm': best_val, 'history': history},
                       state_path)
            if progress:
                print(f"epoch {epoch + 1}: loss {entry['loss']:.5f}  val MPJPE "
                      f"{entry['val_mpjpe_mm']:.1f} mm  ({entry['windows_per_s']:.0f} "
                      'windows/s)', file=sys.stderr)
            if config.time_budget_s > 0 and time.monotonic() - t_start > config.time_budget_s:
                stop[0] = 1
        if world > 1:
            dist.broadcast(stop, src=0)
        if stop[0] > 0:
            break
    if world > 1:
        dist.barrier()
    final_state = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
    best = checkpoint.load(output).model.to(device) if output.is_file() else model
    extra = {}
    classifier = None
    if rank == 0:
        classifier, extra = train_classifier(best, train, val, config, device)
        _save(output, best, fps, config, info, history, best_val, classifier, extra,
              train_time)
    if world > 1:
        dist.barrier()
    best.eval()
    result_metrics = {'best_val_mpjpe_mm': best_val, **extra}
    return TrainResult(model=best, checkpoint_path=output, history=history,
                       best_val_mm=best_val, metrics=result_metrics,
                       final_state=final_state)


def _tracker_augmentation(config: TrainConfig):
    """Return the TrackerDegradation of the config's augmentation, or None when it is off."""
    share = config.augment_tracker_fraction
    if not 0.0 <= share <= 1.0:
        raise ValueError(f'augment_tracker_fraction must lie in [0, 1], got {share}')
    if not 0.0 <= config.augment_bone_scale < 1.0:
        raise ValueError(f'augment_bone_scale must lie in [0, 1), got {config.augment_bone_scale}')
    if share == 0.0:
        return None
    from motionte_ros.data.tracker_degradation import TrackerDegradation
    return from_dict(TrackerDegradation, config.augment_tracker, where='augment_tracker')


def _degrade_share(x: torch.Tensor, y: torch.Tensor, fps: float, config: TrainConfig,
                   degradation, rng: np.random.Generator) -> Tuple[torch.Tensor, torch.Tensor]:
    """Degrade a seeded `augment_tracker_fraction` of the windows (b, T, 24, 3) of a batch."""
    from motionte_ros.data.tracker_degradation import degrade_windows
    pick = np.flatnonzero(rng.random(len(x)) < config.augment_tracker_fraction)
    if len(pick) == 0:
        return x, y
    xd, yd = degrade_windows(x[pick].numpy(), y[pick].numpy(), fps, degradation, rng,
                             bone_scale=config.augment_bone_scale)
    x, y = x.clone(), y.clone()
    x[pick], y[pick] = torch.from_numpy(xd).to(x.dtype), torch.from_numpy(yd).to(y.dtype)
    return x, y


def _save(output, model, fps, config, info, history, best_val, classifier, extra,
          train_time=None):
    best_entry = min(history, key=lambda e: e['val_mpjpe_mm'])
    m = {'best_val_mpjpe_mm': best_val, 'best_epoch': best_entry['epoch'],
         'val_at_best': {k: v for k, v in best_entry.items() if k.startswith('val_')},
         'epochs_run': len(history), **extra}
    if train_time is not None:
        m['train_time_s'] = train_time
    checkpoint.save(output, model, fps=fps, classifier=classifier,
                    train_config=to_dict(config), metrics=m,
                    data_fingerprint=info['fingerprint'], data_summary=info['summary'],
                    extra={'history': history}, class_names=CLASS_NAMES)


def main(argv=None) -> int:
    """Run `motionte train --config C.yaml [--resume] [--json PATH] [--input-frames N]`."""
    parser = argparse.ArgumentParser(prog='motionte train', description=__doc__.split('\n')[1])
    parser.add_argument('--config', required=True, help='training YAML (config/train_*.yaml)')
    parser.add_argument('--resume', action='store_true', help='continue from <output>.state.pt')
    parser.add_argument('--json', help='write the history and metrics to this JSON file')
    parser.add_argument('--output', help='override the checkpoint path of the config')
    parser.add_argument('--input-frames', type=int,
                        help="override the frames observed (the model's and the data's)")
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    args = parser.parse_args(argv)
    config = load_yaml(TrainConfig, args.config)
    if args.output:
        config = from_dict(TrainConfig, {**to_dict(config), 'output': args.output})
    if args.input_frames:
        frames = {'input_frames': args.input_frames}
        config = from_dict(TrainConfig, {**to_dict(config),
                                         'data': {**config.data, **frames},
                                         'model_config': {**config.model_config, **frames}})
    result = run(config, resume=args.resume, progress=not args.quiet)
    rank = dist.get_rank() if dist.is_initialized() else 0
    if rank == 0:
        print(f'{"epoch":>5} {"loss":>9} {"val mm":>8} {"windows/s":>10}')
        for e in result.history:
            print(f"{e['epoch']:5d} {e['loss']:9.5f} {e['val_mpjpe_mm']:8.1f} "
                  f"{e['windows_per_s']:10.0f}")
        print(f'best validation MPJPE {result.best_val_mm:.1f} mm -> {result.checkpoint_path}')
        if args.json:
            write_json(args.json, {'config': to_dict(config), 'history': result.history,
                                   'metrics': result.metrics,
                                   'checkpoint': str(result.checkpoint_path)})
    if dist.is_initialized():
        dist.destroy_process_group()
    return 0
