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
What the published-protocol benchmarks share (cmu_benchmark.py, h36m.py).

Those protocols (LTD, Mao et al. ICCV 2019; MSR-GCN, Dang et al. ICCV 2021;
siMLPe, Guo et al. WACV 2023) score positions of each data set's own joint
tree in its own millimetres, not the package's standard 24-joint body, so
their models are trained here on the protocol's native joints:

- `JointSet`: the tree's joints, those the models see (`used`), those
  copied from another joint before scoring (joints that sit on another),
  and the five limb groups H-TE needs for that tree.
- seeded test windows exactly as the reference loaders draw them
  (`ltd_cmu_test_starts`, `srnn_256_starts`);
- `fit`: the training loop over in-memory windows, with the recipe of
  train.py (TrainConfig fields, its optimizer, schedules and loss);
- `score`: predictions on the used joints are put back into the full tree
  (constant joints keep their true positions, duplicated joints are
  copied) and MPJPE is averaged over every joint of the tree, per action,
  then over actions, as the reference test code does.

Models see positions in metres-like units: (mm - the training mean pose)
/ 1000; predictions are mapped back to mm before scoring.  These models
have their own joint sets, so they are not stored as standard-body
checkpoints (checkpoint.py); `fit` results can be saved with `save_model`.
"""

from dataclasses import dataclass, field, fields
import math
from pathlib import Path
import sys
import time
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from motionte_ros import cpu, metrics
from motionte_ros.config import from_dict, to_dict
from motionte_ros.models import registry
from motionte_ros.training import train
import numpy as np
import torch

REFERENCE_SEED = 1234567890  # the fixed seed of the SRNN / LTD test windows
MM_PER_MODEL_UNIT = 1000.0   # model inputs are (mm - mean pose) / 1000


@dataclass(frozen=True)
class JointSet:
    """A data set's joint tree as a benchmark scores it."""

    name: str
    num_joints: int                       # joints of the whole tree
    used: Tuple[int, ...]                 # joints the models see and predict
    copies: Tuple[Tuple[int, int], ...]   # (joint, joint it is copied from) before scoring
    limbs: Tuple[Tuple[int, ...], ...]    # trunk, left arm, right arm, left leg, right leg;
    #                                       indices into `used`


@dataclass(frozen=True)
class ModelSpec:
    """One model a benchmark trains (unless it is a parameter-free baseline) and scores."""

    label: str = ''                       # its name in the table ('' = the registry name)
    model: str = 'h_te'                   # registry name
    # Config fields of the model; input/output frames and the joint set are the protocol's.
    model_config: Dict[str, Any] = field(default_factory=dict)
    # TrainConfig fields (train.py) of its recipe: epochs, batch_size, optimizer, lr, ...
    train: Dict[str, Any] = field(default_factory=dict)
    # Frames it observes: the last ones of the protocol's observed window (0 = all of it).
    # The predicted (scored) frames are the same whatever a model observes.
    input_frames: int = 0

    @property
    def name(self) -> str:
        """Return the table label."""
        return self.label or self.model


def ltd_cmu_test_starts(num_frames: int, input_frames: int, output_frames: int,
                        count: int = 8, seed: int = REFERENCE_SEED) -> np.ndarray:
    """
    Return the start frames (count,) of LTD's CMU test windows in one sequence.

    As LTD `load_data_cmu_3d` (used by MSR-GCN): a fresh RandomState(seed)
    per file draws idx = randint(0, F - 75) `count` times (75 = 50 observed
    + 25 predicted frames); a window of input_frames + output_frames frames
    starts at idx + 50 - input_frames.
    """
    source, target = 50, 25
    assert 0 < input_frames <= source and 0 < output_frames <= target, \
        f'the reference windows allow at most {source} -> {target} frames, got ' \
        f'{input_frames} -> {output_frames}'
    if num_frames <= source + target:
        raise ValueError(f'a sequence of {num_frames} frames is too short for the reference '
                         f'test windows (needs more than {source + target})')
    rng = np.random.RandomState(seed)
    idx = np.array([rng.randint(0, num_frames - source - target) for _ in range(count)])
    return idx + source - input_frames


def srnn_256_starts(frames_1: int, frames_2: int, input_frames: int, count: int = 128,
                    seed: int = REFERENCE_SEED) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the start frames of the SRNN-style test windows in sub-actions 1 and 2.

    As `find_indices_256` of MSR-GCN / siMLPe (and LTD's `find_indices_srnn`
    with count = 4): one RandomState(seed) draws, `count` times, idx1 =
    randint(16, F1 - 150) then idx2 = randint(16, F2 - 150); windows start
    at idx + 50 - input_frames.  count = 128 gives the 256 windows per action.
    """
    assert 0 < input_frames <= 50, f'input_frames must lie in 1..50, got {input_frames}'
    for frames in (frames_1, frames_2):
        if frames - 150 <= 16:
            raise ValueError(f'a sequence of {frames} frames is too short for the SRNN '
                             'test windows (needs more than 166)')
    rng = np.random.RandomState(seed)
    starts_1, starts_2 = [], []
    for _ in range(count):
        starts_1.append(rng.randint(16, frames_1 - 150))
        starts_2.append(rng.randint(16, frames_2 - 150))
    return (np.array(starts_1) + 50 - input_frames, np.array(starts_2) + 50 - input_frames)


def cut_windows(sequence: np.ndarray, starts: Sequence[int], length: int) -> np.ndarray:
    """Return windows (N, length, J, 3) of a (F, J, 3) sequence starting at `starts`."""
    starts = np.asarray(starts, dtype=np.int64)
    assert sequence.ndim == 3, f'expected a (F, J, 3) sequence, got {sequence.shape}'
    assert starts.size == 0 or (starts.min() >= 0 and starts.max() + length <= len(sequence)), \
        f'windows of {length} frames at {starts.min()}..{starts.max()} leave the ' \
        f'{len(sequence)} frames'
    return sequence[starts[:, None] + np.arange(length)].astype(np.float32)


def sliding_windows(sequence: np.ndarray, length: int, stride: int) -> np.ndarray:
    """Return every window (N, length, J, 3) of a (F, J, 3) sequence, `stride` frames apart."""
    assert stride > 0, f'stride must be positive, got {stride}'
    return cut_windows(sequence, np.arange(0, len(sequence) - length + 1, stride), length)


def build_model(spec: ModelSpec, input_frames: int, output_frames: int,
                joint_set: JointSet) -> torch.nn.Module:
    """Build `spec`'s model for the protocol's window sizes and joint set."""
    names = {f.name for f in fields(registry.config_class(spec.model))}
    assert 0 <= spec.input_frames <= input_frames, \
        f'{spec.name}: input_frames {spec.input_frames} exceeds the protocol window ' \
        f'({input_frames})'
    values = {**spec.model_config, 'input_frames': spec.input_frames or input_frames,
              'output_frames': output_frames}
    if 'num_joints' not in names:
        raise ValueError(f'model {spec.model!r} has a fixed joint set; it cannot be trained on '
                         f'the {len(joint_set.used)} joints of {joint_set.name}')
    values['num_joints'] = len(joint_set.used)
    if 'limb_joints' in names:
        values['limb_joints'] = [list(limb) for limb in joint_set.limbs]
    return registry.build(spec.model, values)


def train_config_of(spec: ModelSpec) -> train.TrainConfig:
    """Return the TrainConfig holding `spec`'s recipe (classifier and data fields unused)."""
    return from_dict(train.TrainConfig, {**spec.train, 'model': spec.model},
                     where=f'{spec.name}.train')


def fit(spec: ModelSpec, windows_mm: np.ndarray, input_frames: int, output_frames: int,
        joint_set: JointSet, progress: bool = True) -> Dict[str, Any]:
    """
    Train `spec` on windows (N, T_in + T_out, J_used, 3) in mm; return model, mean and history.

    The model observes the last `spec.input_frames` (0: all) of the T_in frames.

    The mean pose of the training windows is subtracted from inputs and
    targets.  Epochs, batch size, optimizer, learning-rate and dropout
    schedules, the loss, a training-window cap and a time budget come from
    `spec.train` (train.TrainConfig); the time budget is checked after every
    step and the learning-rate schedule spans it; the last weights are kept.
    """
    assert windows_mm.ndim == 4 and windows_mm.shape[1] == input_frames + output_frames, \
        f'expected (N, {input_frames + output_frames}, J, 3) windows, got {windows_mm.shape}'
    tc = train_config_of(spec)
    if tc.augment_yaw or tc.augment_mirror:
        raise ValueError(f'{spec.name}: the benchmarks train without augmentation '
                         '(augment_yaw and augment_mirror work on the standard body)')
    cpu.use_cpu(tc.num_threads)
    torch.manual_seed(tc.seed)
    # (J, 3); a parameter-free baseline may have no training window (an incomplete release).
    mean_mm = (windows_mm.reshape(-1, windows_mm.shape[2], 3).mean(axis=0) if len(windows_mm)
               else np.zeros((windows_mm.shape[2], 3)))
    model = build_model(spec, input_frames, output_frames, joint_set)
    history: List[Dict[str, float]] = []
    if not any(p.requires_grad for p in model.parameters()):
        return {'model': model.eval(), 'mean_mm': mean_mm, 'history': history,
                'train_time_s': 0.0}
    data = torch.from_numpy((windows_mm - mean_mm) / MM_PER_MODEL_UNIT).float()
    if 0 < tc.max_train_windows < len(data):
        keep = torch.randperm(len(data), generator=torch.Generator().manual_seed(tc.seed))
        data = data[keep[:tc.max_train_windows]]
    steps = len(data) // tc.batch_size
    assert steps > 0, f'{len(data)} training windows make no batch of {tc.batch_size}'
    optimizer = train.make_optimizer(tc, model)
    first = input_frames - model.input_frames
    start = time.monotonic()
    model.train()
    for epoch in range(tc.epochs):
        model.input_dropout = train.dropout_at(tc, epoch)
        perm = torch.randperm(len(data), generator=torch.Generator().manual_seed(
            tc.seed * 1000 + epoch))
        total = 0.0
        for step in range(steps):
            for group in optimizer.param_groups:
                group['lr'] = train.lr_at(tc, _schedule_epoch(tc, epoch, start))
            batch = data[perm[step * tc.batch_size:(step + 1) * tc.batch_size]]
            x, y = batch[:, first:input_frames], batch[:, input_frames:]  # (b, T, J, 3)
            loss = train.prediction_loss(model(x), y, x[:, -1:], tc.velocity_loss_weight,
                                         tc.loss_reduction, tc.loss_norm)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            total += float(loss.detach())
            done = step + 1
            if tc.time_budget_s > 0 and time.monotonic() - start > tc.time_budget_s:
                break  # the budget also ends an epoch early (one epoch can take minutes)
        elapsed = time.monotonic() - start
        history.append({'epoch': epoch + 1, 'loss': total / done, 'steps': done,
                        'elapsed_s': elapsed})
        if progress:
            print(f'{spec.name} epoch {epoch + 1}/{tc.epochs}: loss {total / done:.5f} '
                  f'({done} steps, {elapsed:.0f} s)', file=sys.stderr)
        if tc.time_budget_s > 0 and elapsed > tc.time_budget_s:
            break
    return {'model': model.eval(), 'mean_mm': mean_mm, 'history': history,
            'train_time_s': time.monotonic() - start}


def _schedule_epoch(tc: train.TrainConfig, epoch: int, start: float) -> float:
    # With a time budget the learning-rate schedule runs over the budget, so a run
    # that the budget ends early still decays its learning rate.
    if tc.time_budget_s <= 0 or tc.epochs <= 1:
        return epoch
    return max(epoch, min(1.0, (time.monotonic() - start) / tc.time_budget_s)
               * (tc.epochs - 1))


@torch.no_grad()
def predict_full(model: torch.nn.Module, mean_mm: np.ndarray, windows_mm: np.ndarray,
                 input_frames: int, joint_set: JointSet, batch_size: int = 256) -> np.ndarray:
    """
    Return the predicted future (N, T_out, J_full, 3) mm of full-tree windows (N, T, J_full, 3).

    The model sees the used joints of the last model.input_frames of the
    first input_frames frames; joints
    it does not predict keep their true positions (they are constant once
    the root is removed) and `joint_set.copies` are then applied, as the
    reference test code does.
    """
    used = list(joint_set.used)
    full = np.array(windows_mm[:, input_frames:], dtype=np.float64)  # (N, T_out, J, 3)
    model.eval()
    for i in range(0, len(windows_mm), batch_size):
        x = windows_mm[i:i + batch_size, input_frames - model.input_frames:input_frames]
        x = x[:, :, used] - mean_mm
        x = torch.from_numpy(x / MM_PER_MODEL_UNIT).float()
        pred = model(x).double().numpy() * MM_PER_MODEL_UNIT + mean_mm  # (b, T_out, J_used, 3)
        full[i:i + batch_size][:, :, used] = pred
    for joint, source in joint_set.copies:
        full[:, :, joint] = full[:, :, source]
    return full


def score(trained: Mapping[str, Dict[str, Any]], test_windows_mm: Mapping[str, np.ndarray],
          input_frames: int, joint_set: JointSet, fps: float,
          horizons_ms: Sequence[float] = metrics.HORIZONS_MS) -> Dict[str, Any]:
    """
    Score trained models on test windows per action, in evaluate.py's result layout.

    `trained[label]` holds 'model' and 'mean_mm' (from fit); MPJPE in mm is
    averaged over every joint of the tree and the windows of an action,
    then over actions (each action weighs the same).
    """
    all_joints = tuple(range(joint_set.num_joints))
    actions = list(test_windows_mm)
    out: Dict[str, Dict[str, Any]] = {}
    for label, entry in trained.items():
        per_action, per_frame = {}, []
        for action in actions:
            windows = test_windows_mm[action]
            pred = predict_full(entry['model'], entry['mean_mm'], windows, input_frames,
                                joint_set)
            target = windows[:, input_frames:]
            per_action[action] = metrics.mpjpe_at_horizons_mm(
                pred / MM_PER_MODEL_UNIT, target / MM_PER_MODEL_UNIT, fps, horizons_ms,
                all_joints)
            per_frame.append(metrics.mpjpe_per_frame_mm(
                pred / MM_PER_MODEL_UNIT, target / MM_PER_MODEL_UNIT, all_joints).numpy())
        average = {ms: float(np.mean([per_action[a][ms] for a in actions]))
                   for ms in horizons_ms}
        out[label] = {'average': average, 'per_action': per_action,
                      'per_frame_mm': np.mean(per_frame, axis=0).tolist()}
    return {'config': {'horizons_ms': list(horizons_ms)}, 'fps': fps,
            'windows': int(sum(len(w) for w in test_windows_mm.values())),
            'windows_per_action': {a: int(len(w)) for a, w in test_windows_mm.items()},
            'models': out}


def training_windows(sequences_mm: Sequence[np.ndarray], length: int,
                     stride: int) -> np.ndarray:
    """Return every `length`-frame window (N, length, J, 3) of the sequences, `stride` apart."""
    windows = [sliding_windows(seq, length, stride) for seq in sequences_mm if len(seq) >= length]
    if not windows:
        raise ValueError(f'no training sequence of at least {length} frames')
    return np.concatenate(windows)


def train_and_score(specs: Sequence[ModelSpec], train_sequences_mm: Sequence[np.ndarray],
                    train_stride_frames: int, test_windows_mm: Mapping[str, np.ndarray],
                    input_frames: int, output_frames: int, joint_set: JointSet, fps: float,
                    horizons_ms: Sequence[float] = metrics.HORIZONS_MS,
                    progress: bool = True, save_dir: Optional[str] = None) -> Dict[str, Any]:
    """
    Fit every spec (baselines need no fit), score them all; return results and histories.

    Each model trains on every window of the training sequences (F, J_used, 3)
    that its own observed frames and the predicted frames fill, as the
    reference loaders cut them (a model observing 10 frames: 10 + 25).
    """
    labels = [s.name for s in specs]
    assert len(set(labels)) == len(labels), f'model labels must be unique, got {labels}'
    trained, training, windows_by_length = {}, {}, {}

    def windows_of(length: int, needed: bool = True) -> np.ndarray:  # cut once per length
        if length not in windows_by_length:
            try:
                windows_by_length[length] = training_windows(train_sequences_mm, length,
                                                             train_stride_frames)
            except ValueError:
                if needed:
                    raise
                return np.zeros((0, length, len(joint_set.used), 3))
        return windows_by_length[length]

    for spec in specs:
        observed = spec.input_frames or input_frames
        # The parameter-free baselines score without any training window.
        windows = windows_of(observed + output_frames, spec.model not in registry.BASELINES)
        entry = fit(spec, windows, observed, output_frames, joint_set, progress)
        trained[spec.name] = entry
        training[spec.name] = {'model': spec.model, 'model_config': _model_config(entry),
                               'input_frames': int(entry['model'].input_frames),
                               'train_windows': int(len(windows)),
                               'train_time_s': entry['train_time_s'],
                               'epochs_run': len(entry['history']),
                               'final_loss': (entry['history'][-1]['loss']
                                              if entry['history'] else None)}
        if save_dir:
            save_model(Path(save_dir) / f'{spec.name}.pt', spec, entry, joint_set)
    results = score(trained, test_windows_mm, input_frames, joint_set, fps, horizons_ms)
    results['training'] = training
    results['train_windows'] = int(len(windows_of(input_frames + output_frames, False)))
    return results


def _model_config(entry: Dict[str, Any]) -> Dict[str, Any]:
    return registry.config_dict(entry['model'])


def save_model(path, spec: ModelSpec, entry: Dict[str, Any], joint_set: JointSet) -> Path:
    """Write a fitted benchmark model as a plain dict (weights, config, joint set, mean pose)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({'format': 'motionte_benchmark_model', 'label': spec.name,
                'model_name': spec.model, 'model_config': registry.config_dict(entry['model']),
                'state_dict': entry['model'].state_dict(), 'joint_set': to_dict(joint_set),
                'mean_mm': torch.from_numpy(np.asarray(entry['mean_mm'])),
                'train': dict(spec.train), 'history': entry['history']}, path)
    return path


def relative_gap(ours: Mapping, reference: Mapping) -> Dict[Any, float]:
    """Return (ours - reference) / reference per horizon."""
    return {h: (float(ours[h]) - float(reference[h])) / float(reference[h]) for h in reference}


def format_results(results: Dict[str, Any], title: str) -> str:
    """Return the benchmark's tables: models and published numbers, per horizon (ms)."""
    from motionte_ros.training.evaluate import format_table  # the package's one table layout
    lines = [title, format_table(results)]
    published = results.get('published') or {}
    gaps = results.get('gaps') or {}
    horizons = list(results['config']['horizons_ms'])
    width = 2 + max([len(k) for ref in published.values() for k in ref['rows']] +
                    [len(k) for k in gaps] + [10])
    for name, ref in published.items():
        lines += ['', f"published: {name} ({ref['source']})",
                  f"{'':<{width}}" + ''.join(f'{h:>8}' for h in horizons)]
        for key, row in ref['rows'].items():
            lines.append(f'{key:<{width}}' + ''.join(f'{_get(row, h):8.2f}' for h in horizons))
        if ref.get('note'):
            lines.append(f"note: {ref['note']}")
    for name, gap in gaps.items():
        lines.append(f'{name:<{width}}' + ''.join(f'{100 * _get(gap, h):+7.1f}%'
                                                  for h in horizons))
    return '\n'.join(lines)


def _get(row: Mapping, horizon) -> float:
    for key, value in row.items():
        if float(key) == float(horizon):
            return float(value)
    return math.nan
