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
Score checkpoints and the baselines: `motionte evaluate --checkpoint A.pt [B.pt ...]`.

The error is MPJPE in millimetres (metrics.py) at 80, 160, 320, 400, 560 and
1000 ms, on fixed, seeded windows of the subject-disjoint test split at the
dataset's 60 Hz on the standard body: at most `windows_per_action` windows
of each action, drawn with `seed`.  Errors are reported per action and
averaged over actions (each action weighs the same).  The zero-velocity and
constant-velocity baselines are always scored beside the models.  A model
that observes fewer frames than the windows hold sees their last frames
(`LastFrames`), so every model is scored on the same predicted frames.

`--set everyday` scores the slow, everyday proxy instead (`everyday_windows`):
the split's `other` trials (for the test split subject 02's punch, bend and
scoop, swordplay and wash self, never trained on) and every trial of the
split slowed down `slow_factors` times by resampling (preprocess.resample),
one group each, averaged over the groups.

`--set tracker` scores what a camera body tracker gives (`tracker_windows`):
group 'kinect_v2', the real Kinect v2 recordings of <data root>/kinect_v2/laban
at their own 30 Hz interpolated to the dataset's rate, forecast against the
tracker's own later frames; and group 'degraded <split>', every trial of the
split degraded as a tracker degrades it (data/tracker_degradation.py:
30 Hz, jitter, dropped and inferred joints, camera tilt; the `tracker`
fields, seeded with `seed`) and scored against the clean motion in the
tilted frame.  A Kinect window whose joint-frames (input and target) the
tracker tracked under `tracker_min_tracked` of is left out and counted: an
inferred or lost joint is the tracker's guess (one recording's legs, out of
view, are inferred 90-98 % of the time), not the body's motion to score a
forecast against.  Every window of the set ends on a tracker sample, as the
Predictor's do (it forecasts when a message arrives): each recording's first
frames are dropped so that window ends fall on samples and the stride is
rounded up to a whole number of sample periods (`sample_aligned`); a window
ending between two samples would see half of the next one.  Root-relative
(the normalised windows, as every set) and,
like every set, global: for the Kinect group in the reader's frame (the
sensor taken as level), for the degraded group in the tilted camera's frame,
whose Z axis is off vertical by the tilt (the learned pelvis trajectory's
ground plane is then wrong by it; an untilted fixed frame avoids that).
"""

import argparse
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
import sys
from typing import Any, Dict, List, Optional, Sequence, Tuple

from motionte_ros import cpu, metrics
from motionte_ros.config import from_dict, load_yaml, to_dict, write_json
from motionte_ros.data.labels import CLASS_NAMES, OTHER
from motionte_ros.models import checkpoint
from motionte_ros.models import registry
import numpy as np
import torch


@dataclass(frozen=True)
class EvalConfig:
    """Which windows are scored and at which horizons."""

    data: Dict[str, Any] = field(default_factory=dict)  # DataConfig fields (data/dataset.py)
    split: str = 'test'                  # the subject-disjoint split scored
    # 'test': the split's windows by action; 'everyday': its `other` trials and its
    # trials slowed down by each of slow_factors, one group each (everyday_windows).
    eval_set: str = 'test'
    slow_factors: Tuple[float, ...] = (1.5, 2.0, 3.0)
    # 'tracker' set: fields of data/tracker_degradation.TrackerDegradation.
    tracker: Dict[str, Any] = field(default_factory=dict)
    # 'tracker' set: a real recording's window is scored only where the tracker tracked
    # at least this share of its joint-frames (input and target; inferred and lost
    # joints are its guesses, not the body); 0 = every window.
    tracker_min_tracked: float = 0.75
    horizons_ms: Tuple[int, ...] = metrics.HORIZONS_MS  # horizons reported, milliseconds
    windows_per_action: int = 500        # at most this many seeded windows per action (0: all)
    seed: int = 0                        # seeds the choice of windows
    batch_size: int = 500                # windows per forward pass
    num_threads: int = 2                 # CPU threads


def action_name(label: int) -> str:
    """Return the class name of a label index (OTHER for -1)."""
    return CLASS_NAMES[label] if label >= 0 else OTHER


def select_windows(labels: np.ndarray, windows_per_action: int, seed: int) -> np.ndarray:
    """Return sorted indices of at most `windows_per_action` seeded windows per action."""
    labels = np.asarray(labels)
    rng = np.random.default_rng(seed)
    chosen = []
    for label in sorted(set(labels.tolist())):
        idx = np.flatnonzero(labels == label)
        if 0 < windows_per_action < len(idx):
            idx = rng.choice(idx, size=windows_per_action, replace=False)
        chosen.append(idx)
    return np.sort(np.concatenate(chosen)) if chosen else np.zeros(0, dtype=np.int64)


EVAL_SETS = ('test', 'everyday', 'tracker')
KINECT_FOLDER = 'kinect_v2/laban'   # the tracker set's real recordings, under the data root


@torch.no_grad()
def score(models: Dict[str, torch.nn.Module], windows, indices: np.ndarray, fps: float,
          horizons_ms: Sequence[float] = metrics.HORIZONS_MS,
          batch_size: int = 500, group_names: Optional[Sequence[str]] = None,
          trajectories: Optional[Dict[str, Any]] = None) -> Dict[str, Dict[str, Any]]:
    """
    Return per model: MPJPE by horizon per action, their average and per-frame curve.

    `group_names[k]` names label k instead of its action (the everyday set's groups).
    Given `trajectories` (model name -> TrajectoryModel, may be empty), windows
    that carry their root trajectory also give score_global's rows under '_global'.
    """
    labels = np.asarray(windows.labels)[indices]
    action_name = _namer(group_names)
    actions = sorted({action_name(int(k)) for k in labels})
    preds = {name: [] for name in models}
    targets, inputs = [], []
    for i in range(0, len(indices), batch_size):
        x, y = windows.gather(indices[i:i + batch_size])
        x = torch.from_numpy(np.ascontiguousarray(x))
        targets.append(torch.from_numpy(np.ascontiguousarray(y)))
        inputs.append(x[:, -ROOT_INPUT_FRAMES:].numpy())
        for name, model in models.items():
            preds[name].append(model.eval()(x))
    target = torch.cat(targets)  # (N, T_out, J, 3)
    masks = {action: torch.from_numpy(np.array([action_name(int(k)) == action
                                                for k in labels])) for action in actions}
    out = {}
    for name in models:
        pred = torch.cat(preds[name])
        per_action = {action: metrics.mpjpe_at_horizons_mm(pred[mask], target[mask], fps,
                                                           horizons_ms)
                      for action, mask in masks.items()}
        average = {ms: float(np.mean([per_action[a][ms] for a in actions]))
                   for ms in horizons_ms}
        per_frame = metrics.mpjpe_per_frame_mm(pred, target)
        out[name] = {'average': average, 'pose_mm': average, 'per_action': per_action,
                     'per_frame_mm': per_frame.tolist()}
    if trajectories is not None and getattr(windows, 'has_roots', False):
        rows = global_forecasts({n: torch.cat(p).numpy() for n, p in preds.items()},
                                np.concatenate(inputs), windows, indices, fps, trajectories)
        truth = global_truth(target.numpy(), windows, indices)
        out['_global'] = score_global(rows, truth, masks, fps, horizons_ms)
    return out


# Frames of each window kept for the root motions (the learned one reads at most these).
ROOT_INPUT_FRAMES = 10
# The constant-velocity pelvis beside a model: its velocity over this long (the
# predictor's root_velocity_window_s default); the baseline's own uses the last frame.
ROOT_VELOCITY_WINDOW_S = 0.1


def global_truth(targets: np.ndarray, windows, indices) -> Tuple[np.ndarray, np.ndarray]:
    """Return the true positions (N, K, J, 3) in the fixed frame and pelvis (N, K, 3)."""
    _, roots_out = windows.gather_roots(indices)
    mean = windows.gather_mean_poses(indices)[:, None]
    return targets + mean + roots_out[:, :, None], roots_out


def global_forecasts(preds: Dict[str, np.ndarray], inputs: np.ndarray, windows, indices,
                     fps: float, trajectories: Dict[str, Any],
                     rotate_pose: bool = False) -> Dict[str, Tuple[np.ndarray, np.ndarray]]:
    """
    Return {row: (positions (N, K, J, 3) in the fixed frame, pelvis (N, K, 3))}.

    Rows: each baseline with its own pelvis (zero velocity holds the whole
    last pose, constant velocity moves pose and pelvis on at the last
    frame's velocity); each other model with the pelvis 'held', at
    'constant_velocity' and, where `trajectories` has its model, 'learned'
    (the row named after the model alone).
    """
    from motionte_ros.models import registry, trajectory
    roots_in, _ = windows.gather_roots(indices)
    roots_in = roots_in[:, -inputs.shape[1]:]
    mean = windows.gather_mean_poses(indices)[:, None]
    relative_in = inputs + mean
    lag = max(1, int(round(ROOT_VELOCITY_WINDOW_S * fps)))
    rows = {}
    for name, pred in preds.items():
        relative = pred + mean
        k = pred.shape[1]
        if name in registry.BASELINES:
            motion = 'held' if name == 'zero_velocity' else 'constant_velocity'
            roots, _ = trajectory.forecast_roots(motion, roots_in, relative_in, k, 1)
            rows[name] = (relative + roots[:, :, None], roots)
            continue
        motions = (['learned'] if name in trajectories else []) + ['held', 'constant_velocity']
        for motion in motions:
            roots, turned = trajectory.forecast_roots(motion, roots_in, relative_in, k, lag,
                                                      trajectories.get(name))
            roots = roots[:, :k]  # windows may hold fewer frames than the model forecasts
            turned = None if turned is None else turned[:, :k]
            label = name if motion == 'learned' else f'{name} ({motion} pelvis)'
            rows[label] = (trajectory.global_positions(relative, roots, turned, rotate_pose),
                           roots)
    return rows


def score_global(rows, truth, masks, fps: float, horizons_ms) -> Dict[str, Dict[str, Any]]:
    """Return per row global_mm and pelvis_mm by horizon, per action and averaged."""
    positions, roots = truth
    out = {}
    for row, (pred, pred_roots) in rows.items():
        entry = {}
        for key, fn, p, t in (('global_mm', metrics.global_mpjpe_at_horizons_mm, pred,
                               positions),
                              ('pelvis_mm', metrics.pelvis_horizontal_at_horizons_mm,
                               pred_roots, roots)):
            per_action = {a: fn(p[m.numpy()], t[m.numpy()], fps, horizons_ms)
                          for a, m in masks.items()}
            entry[key] = {'average': {ms: float(np.mean([v[ms] for v in per_action.values()]))
                                      for ms in horizons_ms},
                          'per_action': per_action}
        out[row] = entry
    return out


def _namer(group_names: Optional[Sequence[str]]):
    if group_names is None:
        return action_name
    return lambda label: group_names[label]


def load_test_windows(config: EvalConfig, progress: bool = False):
    """Return the test WindowSet, its fps and the data fingerprint the config describes."""
    windows, fps, fingerprint, _ = _load_split(config, progress)
    return windows, fps, fingerprint


def _load_split(config: EvalConfig, progress: bool = False):
    """Return load_test_windows' values and the data root and subjects of the split."""
    from motionte_ros.data.dataset import build_dataset, DataConfig, resolve_data_root
    data_config = from_dict(DataConfig, config.data, where='data')
    ds = build_dataset(data_config, progress=progress)
    windows = ds.require_windows(config.split)
    scored = {'data_root': str(resolve_data_root(data_config)),
              'subjects': ds.subjects_by_split()[config.split]}
    return windows, float(data_config.fps), ds.fingerprint, scored


def slowed_name(factor: float) -> str:
    """Return the everyday group name of a slow-down factor, e.g. 'slowed 1.5x'."""
    return f'slowed {factor:g}x'


def everyday_windows(dataset, split: str, slow_factors: Sequence[float]):
    """
    Return the everyday proxy of one split: (WindowSet, group names).

    Group 0, 'other': the split's trials labelled `other` (everyday motion
    that fits no class), as recorded.  Then one group per factor f: every
    trial of the split slowed down f times, resampled from fps to f * fps
    with preprocess.resample (the package's one resampling) and read at fps.
    Windows, strides and frame rate are the dataset's.
    """
    from motionte_ros.data import preprocess
    from motionte_ros.data.windows import make_window_set
    cfg = dataset.config
    recs = [r for r in dataset.recordings if r.split == split]
    if any(f <= 1.0 for f in slow_factors):
        raise ValueError(f'slow_factors must be > 1, got {tuple(slow_factors)}')
    names = [OTHER] + [slowed_name(f) for f in slow_factors]
    parts, roots, means, groups = [], [], [], []
    for r in recs:
        if r.action == OTHER:
            parts.append(np.asarray(r.positions_m, dtype=np.float32))
            roots.append(np.asarray(r.root_m, dtype=np.float32))
            means.append(r.mean_pose_m)
            groups.append(0)
    for g, factor in enumerate(slow_factors, start=1):
        for r in recs:
            parts.append(preprocess.resample(np.asarray(r.positions_m, dtype=np.float32),
                                             cfg.fps, cfg.fps * factor).astype(np.float32))
            roots.append(preprocess.resample(np.asarray(r.root_m, dtype=np.float32),
                                             cfg.fps, cfg.fps * factor).astype(np.float32))
            means.append(r.mean_pose_m)
            groups.append(g)
    if not parts:
        raise ValueError(f'the {split} split holds no recordings for the everyday set')
    lengths = np.array([len(p) for p in parts], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    windows = make_window_set(np.concatenate(parts), offsets, lengths, groups,
                              range(len(parts)), cfg.input_frames, cfg.output_frames,
                              cfg.stride_frames, roots_m=np.concatenate(roots),
                              mean_poses_m=np.stack(means))
    return windows, names


def sample_aligned(period_frames: Sequence[float], input_frames: int, stride_frames: int
                   ) -> Tuple[List[int], int]:
    """
    Return (frames to drop at each recording's start, stride) so windows end on samples.

    A recording sampled every `period_frames` frames of the dataset's rate
    (2 for 30 Hz at 60 Hz) has its samples at frames 0, p, 2p, ...; dropping
    d frames puts the last observed frame of the first window on one, and a
    stride of whole periods keeps the rest there.  A period within 2 % of a
    whole number of frames counts as it (a Kinect's measured 29.99 Hz as 30:
    its samples drift by 0.1 frame over 5 s); one that is not cannot be aligned
    and its recording keeps every frame.
    """
    whole = [int(round(p)) if round(p) >= 1 and abs(p / round(p) - 1.0) < 0.02 else 1
             for p in period_frames]
    lcm = int(np.lcm.reduce(np.array(whole + [1], dtype=np.int64)))
    drop = [(-(input_frames - 1)) % p for p in whole]
    return drop, -(-stride_frames // lcm) * lcm


def tracker_windows(dataset, split: str, kinect_folder: Path, degradation, seed: int,
                    min_tracked: float = 0.0):
    """
    Return the tracker set of one split: (WindowSet with roots, group names, left out).

    `left_out`: the Kinect windows not scored because the tracker tracked
    under `min_tracked` of their joint-frames (confidence 1: not inferred or
    lost), input and target together.

    Group 0 'kinect_v2': every Kinect v2 CSV in `kinect_folder` (the
    reader's standard frame, Z up with the sensor taken as level),
    resampled to the dataset's rate (each window ending on a sample,
    `sample_aligned`); inputs, targets and both pelvis
    trajectories the tracker's, less the recording's mean pose.  Group 1
    'degraded <split>': each trial of the split through
    tracker_degradation.degrade (seed + trial number), inputs the degraded
    motion about its own (observed) pelvis, targets the clean motion in the
    same tilted frame about the true pelvis, both less the degraded input's
    mean pose; so `global_truth` gives back the truth, in the tilted
    camera's frame (its Z axis is not vertical).
    """
    from motionte_ros.data import preprocess
    from motionte_ros.data.readers import read_recording
    from motionte_ros.data.tracker_degradation import degrade
    from motionte_ros.data.windows import make_window_set
    cfg = dataset.config
    files = sorted(Path(kinect_folder).glob('*.csv'))
    if not files:
        raise FileNotFoundError(f'no Kinect v2 CSV in {kinect_folder} (the tracker set needs '
                                f'<data root>/{KINECT_FOLDER}, docs/data.md)')
    inputs, targets, roots, target_roots, means, groups, periods = [], [], [], [], [], [], []
    tracked = []   # per recording and frame: the share of joints the tracker tracked
    for path in files:
        recording = read_recording(path)
        normalized, root_m, mean_pose_m = preprocess.normalize(preprocess.resample(
            recording.positions_m, recording.fps, cfg.fps))
        seen = (np.ones(recording.positions_m.shape[:2]) if recording.confidence is None
                else (recording.confidence >= 1.0).astype(np.float64))
        tracked.append(preprocess.resample(seen, recording.fps, cfg.fps)[:len(normalized)]
                       .mean(axis=1))
        inputs.append(normalized.astype(np.float32))
        targets.append(inputs[-1])
        roots.append(root_m)
        target_roots.append(root_m)
        means.append(mean_pose_m)
        groups.append(0)
        periods.append(cfg.fps / recording.fps)
    recs = [r for r in dataset.recordings if r.split == split]
    for k, r in enumerate(recs):
        observed, truth = degrade(r.absolute_positions_m(), cfg.fps, degradation, seed + k)
        centred, root_m, mean_pose_m = preprocess.normalize(observed)
        inputs.append(centred.astype(np.float32))
        targets.append((truth - truth[:, :1] - mean_pose_m).astype(np.float32))
        roots.append(root_m)
        target_roots.append(truth[:, 0])
        means.append(mean_pose_m)
        groups.append(1)
        periods.append(cfg.fps / degradation.rate_hz if degradation.rate_hz > 0 else 1.0)
        tracked.append(np.ones(len(centred)))   # scored against the clean motion
    drop, stride = sample_aligned(periods, cfg.input_frames, cfg.stride_frames)
    for parts in (inputs, targets, roots, target_roots, tracked):
        parts[:] = [part[d:] for part, d in zip(parts, drop)]
    lengths = np.array([len(p) for p in inputs], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    windows = make_window_set(np.concatenate(inputs), offsets, lengths, groups,
                              range(len(inputs)), cfg.input_frames, cfg.output_frames,
                              stride, target_frames=np.concatenate(targets),
                              roots_m=np.concatenate(roots), mean_poses_m=np.stack(means),
                              target_roots_m=np.concatenate(target_roots))
    share = np.concatenate(tracked)
    span = windows.input_frames + windows.output_frames
    first = windows.recording_offsets[windows.recording_index] + windows.start_frame
    keep = np.array([share[f:f + span].mean() >= min_tracked for f in first], dtype=bool)
    return windows.subset(keep), ['kinect_v2', f'degraded {split}'], int(np.sum(~keep))


def load_eval_windows(config: EvalConfig, progress: bool = False):
    """
    Return the windows of config.eval_set and what they are.

    (WindowSet, fps, data fingerprint, group names or None, {'data_root',
    'subjects'} of the split).
    """
    if config.eval_set not in EVAL_SETS:
        raise ValueError(f'eval_set must be one of {EVAL_SETS}, got {config.eval_set!r}')
    if config.eval_set == 'test':
        windows, fps, fingerprint, scored = _load_split(config, progress)
        return windows, fps, fingerprint, None, scored
    from motionte_ros.data.dataset import build_dataset, DataConfig, resolve_data_root
    data_config = from_dict(DataConfig, config.data, where='data')
    ds = build_dataset(data_config, progress=progress)
    if config.eval_set == 'tracker':
        from motionte_ros.data.tracker_degradation import TrackerDegradation
        degradation = from_dict(TrackerDegradation, config.tracker, where='tracker')
    scored = {'data_root': str(resolve_data_root(data_config)),
              'subjects': ds.subjects_by_split()[config.split]}
    if config.eval_set == 'tracker':
        windows, names, left_out = tracker_windows(
            ds, config.split, resolve_data_root(data_config) / KINECT_FOLDER, degradation,
            config.seed, config.tracker_min_tracked)
        scored['untracked_windows_left_out'] = left_out
    else:
        windows, names = everyday_windows(ds, config.split, config.slow_factors)
    return windows, float(data_config.fps), ds.fingerprint, names, scored


class LastFrames(torch.nn.Module):
    """A model that observes fewer frames, scored on the last of longer windows."""

    def __init__(self, model: torch.nn.Module, input_frames: int):
        """Wrap `model`, which observes `input_frames` frames."""
        super().__init__()
        self.model, self.input_frames = model, input_frames

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Forecast from the last input_frames frames of x (B, T_in, J, 3)."""
        return self.model(x[:, -self.input_frames:])


def for_windows(model: torch.nn.Module, window_frames: int) -> torch.nn.Module:
    """Return `model`, wrapped in LastFrames if it observes fewer than `window_frames`."""
    if model.input_frames > window_frames:
        raise ValueError(f'the model observes {model.input_frames} frames, the windows '
                         f'hold {window_frames}')
    if model.input_frames == window_frames:
        return model
    return LastFrames(model, model.input_frames)


def run(checkpoint_paths: Sequence, config: EvalConfig = EvalConfig(), windows=None,
        fps: Optional[float] = None, progress: bool = False) -> Dict[str, Any]:
    """Score checkpoints and the baselines on seeded test windows; return the results."""
    cpu.use_cpu(config.num_threads)
    loaded = [checkpoint.load(p) for p in checkpoint_paths]
    fingerprint, group_names, scored = '', None, {}
    if windows is None:
        windows, fps, fingerprint, group_names, scored = load_eval_windows(config, progress)
    if fps is None:
        raise ValueError('run(windows=...) needs the fps of the windows')
    input_frames, output_frames = windows.input_frames, windows.output_frames
    models: Dict[str, torch.nn.Module] = {}
    for name in registry.BASELINES:
        models[name] = registry.build(name, {'input_frames': input_frames,
                                             'output_frames': output_frames})
    for ckpt in loaded:
        if abs(ckpt.fps - fps) > 1e-6 or ckpt.output_frames != output_frames or not (
                0 < ckpt.input_frames <= input_frames):
            raise ValueError(f'{ckpt.path}: model is {ckpt.input_frames}->'
                             f'{ckpt.output_frames} frames at {ckpt.fps} Hz, the test windows '
                             f'{input_frames}->{output_frames} at {fps} Hz')
        models[_unique_label(models, ckpt)] = for_windows(ckpt.model, input_frames)
    checkpoint_labels = list(models)[len(registry.BASELINES):]  # in checkpoint order
    indices = select_windows(windows.labels, config.windows_per_action, config.seed)
    if len(indices) == 0:
        raise ValueError(f'no {config.split} windows to score')
    from motionte_ros.models import trajectory
    trajectories = {label: trajectory.of_checkpoint(ckpt)
                    for label, ckpt in zip(checkpoint_labels, loaded)
                    if trajectory.of_checkpoint(ckpt) is not None}
    results = score(models, windows, indices, fps, config.horizons_ms, config.batch_size,
                    group_names, trajectories)
    global_results = results.pop('_global', None)
    counts = Counter(_namer(group_names)(int(k)) for k in np.asarray(windows.labels)[indices])
    return {'config': to_dict(config), 'fps': fps, 'data_fingerprint': fingerprint, **scored,
            'windows': int(len(indices)), 'windows_per_action': dict(sorted(counts.items())),
            'checkpoints': dict(zip(checkpoint_labels, (str(c.path) for c in loaded))),
            'models': results, **({'global': global_results} if global_results else {})}


def _unique_label(models, ckpt) -> str:
    label = Path(ckpt.path).stem
    while label in models:
        label += "'"
    return label


def _at(values: Dict, horizon) -> float:
    """Return values[horizon], also when JSON has turned the keys into strings."""
    return values[horizon] if horizon in values else values[str(horizon)]


def format_table(results: Dict[str, Any]) -> str:
    """Return the averaged and per-action MPJPE tables as text."""
    horizons = list(results['config']['horizons_ms'])
    names = list(results['models'])
    width = max(len(n) for n in names) + 2
    head = f"{'model':<{width}}" + ''.join(f'{h:>8}' for h in horizons)
    cfg = results['config']
    where = (f"{cfg['eval_set']} set of the {cfg.get('split', 'test')} split, "
             if 'eval_set' in cfg else '')
    over = 'groups' if cfg.get('eval_set') in ('everyday', 'tracker') else 'actions'
    lines = [f'pose_mm: root-relative MPJPE (mm), {where}average over {over}, '
             f"{results['windows']} windows at {results['fps']:g} Hz; horizon (ms):", head]
    if results.get('data_root'):
        lines.insert(0, f"{results['config']['split']} subjects {', '.join(results['subjects'])}"
                        f" of {results['data_root']}")
    if results.get('untracked_windows_left_out'):
        lines.insert(1, f"{results['untracked_windows_left_out']} Kinect windows left out: "
                        f"the tracker tracked under {results['config']['tracker_min_tracked']:g}"
                        ' of their joint-frames (tracker_min_tracked)')
    for name in names:
        avg = results['models'][name]['average']
        lines.append(f'{name:<{width}}' + ''.join(f'{_at(avg, h):8.1f}' for h in horizons))
    rows = results.get('global') or {}
    gwidth = max([len(n) for n in rows] + [width - 2]) + 2
    ghead = f"{'forecast':<{gwidth}}" + ''.join(f'{h:>8}' for h in horizons)
    for key, what in (('global_mm', 'global MPJPE (mm): positions in the fixed frame, '
                                    'pelvis included'),
                      ('pelvis_mm', "pelvis_mm: the pelvis's ground-plane error (mm)")):
        if rows:
            lines += ['', f'{what}, average over {over}; horizon (ms):', ghead]
            for row, entry in rows.items():
                avg = entry[key]['average']
                lines.append(f'{row:<{gwidth}}'
                             + ''.join(f'{_at(avg, h):8.1f}' for h in horizons))
    for action, count in results['windows_per_action'].items():
        lines += ['', f'{action} ({count} windows), pose_mm', head]
        for name in names:
            row = results['models'][name]['per_action'][action]
            lines.append(f'{name:<{width}}' + ''.join(f'{_at(row, h):8.1f}' for h in horizons))
        if rows:
            lines += [f'{action}, global_mm', ghead]
            for name, entry in rows.items():
                row = entry['global_mm']['per_action'][action]
                lines.append(f'{name:<{gwidth}}'
                             + ''.join(f'{_at(row, h):8.1f}' for h in horizons))
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run `motionte evaluate --checkpoint A.pt [B.pt ...] [--json PATH] [--png PATH]`."""
    parser = argparse.ArgumentParser(prog='motionte evaluate',
                                     description=__doc__.split('\n')[1])
    parser.add_argument('--checkpoint', nargs='+', required=True, help='checkpoint files')
    parser.add_argument('--config', help='evaluation YAML (fields of EvalConfig)')
    parser.add_argument('--json', help='write the results to this JSON file')
    parser.add_argument('--png', help='write the error-against-horizon figure here')
    parser.add_argument('--windows-per-action', type=int, help='override the config')
    from motionte_ros.data.dataset import add_data_arguments
    add_data_arguments(parser)  # --data, --test-subjects: shared with the bench scripts
    parser.add_argument('--set', choices=EVAL_SETS, dest='eval_set',
                        help="'test' (default): the split by action; 'everyday': its "
                             "'other' trials and its trials slowed down; 'tracker': the "
                             'Kinect v2 recordings and the split degraded like a tracker')
    parser.add_argument('--split', choices=('test', 'val'),
                        help='split scored (default test; val to choose recipes)')
    args = parser.parse_args(argv)
    config = load_yaml(EvalConfig, args.config) if args.config else EvalConfig()
    config = with_overrides(config, args)
    results = run(args.checkpoint, config, progress=sys.stderr.isatty())
    print(format_table(results))
    if args.json:
        write_json(args.json, results)
    if args.png:
        from motionte_ros.training import plots
        plots.plot_error_vs_horizon({n: r['average'] for n, r in results['models'].items()},
                                    args.png)
    return 0


def with_overrides(config: EvalConfig, args) -> EvalConfig:
    """Return `config` with --windows-per-action, --set, --split, --data, --test-subjects."""
    values = to_dict(config)
    data = dict(values['data'])
    if args.windows_per_action is not None:
        values['windows_per_action'] = args.windows_per_action
    for key in ('eval_set', 'split'):
        if getattr(args, key, None) is not None:
            values[key] = getattr(args, key)
    from motionte_ros.data.dataset import data_arguments
    values['data'] = data_arguments(data, args)
    return from_dict(EvalConfig, values)


def averages(results: Dict[str, Any]) -> Dict[str, List[float]]:
    """Return {model: [average MPJPE at each horizon]} from run()'s results."""
    horizons = results['config']['horizons_ms']
    return {n: [_at(r['average'], h) for h in horizons] for n, r in results['models'].items()}
