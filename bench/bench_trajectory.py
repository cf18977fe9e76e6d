#!/usr/bin/env python3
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

r"""
Where the body will be: global error of the published forecast against the simple ones.

Sets of one split (default test): 'windows', evaluate's windows of the split
(motionte evaluate's test set); 'everyday', its everyday proxy (`--set
everyday`: the `other` trials and the split slowed 1.5, 2 and 3 times);
'walking', the split's CMU walking trials, short ones kept (input 10
frames, 1 s scored, stride 5).  Rows, each the forecast's positions in the
fixed frame: holding the whole last pose; the model's pose with the pelvis
held (the old default), at constant velocity (over 0.1 s, the Predictor's
root_velocity_window_s) and learned (the checkpoint's trajectory model, the
published default); and the learned one with the pose turned by the forecast
heading change (TrajectoryConfig.rotate_pose).  Columns: global MPJPE
(global_mm: all 24 joints, pelvis included) and the pelvis's ground-plane
error (pelvis_mm), mean over windows.  Windows whose pelvis turns or stops
within the scored second are reported apart ('turn_or_stop': speed over 0.1
s at the horizon differs from the last observed by more than
--speed-change-m-s, or the heading by more than --heading-change-deg).

    . .venv/env.sh && python bench/bench_trajectory.py --checkpoint models/h_te_cmu.pt \\
        --json out/bench_trajectory.json
"""

import argparse
import sys
from typing import Dict

from motionte_ros import cpu, metrics
from motionte_ros.config import write_json
from motionte_ros.data import labels
from motionte_ros.data.dataset import add_data_arguments, build_dataset, data_arguments
from motionte_ros.data.dataset import DataConfig
from motionte_ros.models import checkpoint, trajectory
from motionte_ros.training import evaluate
from motionte_ros.training.trajectory import data_config
import numpy as np
import torch

ROWS = (('zero_velocity', 'hold the last pose'),
        ('model (held pelvis)', 'model pose, held pelvis'),
        ('model (constant_velocity pelvis)', 'model pose, constant-velocity pelvis'),
        ('model', 'model pose, learned pelvis (published)'),
        ('model, pose turned', 'learned pelvis, pose turned'))


def window_sets(split: str, output_frames: int, data=None) -> Dict:
    """Return {set name: (WindowSet, indices)} of one split."""
    base = build_dataset(DataConfig(**(data or {})))
    sets = {'windows': (base.require_windows(split), None)}
    everyday, _ = evaluate.everyday_windows(base, split, (1.5, 2.0, 3.0))
    sets['everyday'] = (everyday, None)
    walks = build_dataset(data_config(10, 60, data))
    windows = walks.windows(split, stride_frames=5)
    sets['walking'] = (windows, np.flatnonzero(windows.labels
                                               == labels.class_index('walking')))
    return {name: (w, np.arange(len(w)) if idx is None else idx)
            for name, (w, idx) in sets.items()}


def turn_or_stop(windows, indices, fps: float, speed_m_s: float, heading_deg: float,
                 frames: int) -> np.ndarray:
    """Return which windows' pelvis changes speed or heading within `frames` (N,) bool."""
    if len(indices) > BATCH_WINDOWS:
        return np.concatenate([turn_or_stop(windows, indices[i:i + BATCH_WINDOWS], fps,
                                            speed_m_s, heading_deg, frames)
                               for i in range(0, len(indices), BATCH_WINDOWS)])
    roots_in, roots_out = windows.gather_roots(indices)
    x, y = windows.gather(indices)
    mean = windows.gather_mean_poses(indices)
    lag = int(round(0.1 * fps))
    k = min(frames, roots_out.shape[1]) - 1
    both = np.concatenate([roots_in, roots_out], axis=1)
    t0 = roots_in.shape[1] - 1
    speed = (lambda t: np.hypot(*(both[:, t, :2] - both[:, t - lag, :2]).T) * fps / lag)
    heading = trajectory.heading_rad(trajectory.lateral_axis(
        np.stack([x[:, -1] + mean, y[:, k] + mean], axis=1)))
    turned = np.abs(trajectory.wrap_rad(heading[:, 1] - heading[:, 0]))
    return (np.abs(speed(t0 + 1 + k) - speed(t0)) > speed_m_s) | (
        turned > np.radians(heading_deg))


BATCH_WINDOWS = 500  # windows scored at once (bounds memory on the everyday set)


def per_window_errors(ckpt, model: trajectory.TrajectoryModel, windows, indices,
                      fps: float, frames) -> Dict[str, np.ndarray]:
    """Return {row: (global (N, H), pelvis (N, H)) errors in mm} at 0-based horizon frames."""
    out = {row: ([], []) for row, _ in ROWS}
    for i in range(0, len(indices), BATCH_WINDOWS):
        batch = indices[i:i + BATCH_WINDOWS]
        x, y = windows.gather(batch)
        with torch.no_grad():
            pred = ckpt.model.eval()(torch.from_numpy(np.ascontiguousarray(
                x[:, -ckpt.input_frames:]))).numpy()[:, :y.shape[1]]
        zero = np.repeat(x[:, -1:], y.shape[1], axis=1)
        inputs = x[:, -evaluate.ROOT_INPUT_FRAMES:]
        rows = evaluate.global_forecasts({'zero_velocity': zero, 'model': pred}, inputs,
                                         windows, batch, fps, {'model': model})
        rows['model, pose turned'] = evaluate.global_forecasts(
            {'model': pred}, inputs, windows, batch, fps, {'model': model},
            rotate_pose=True)['model']
        positions, roots = evaluate.global_truth(y, windows, batch)
        for row, _ in ROWS:
            p, r = rows[row]
            out[row][0].append(metrics.per_joint_error_mm(
                p[:, frames], positions[:, frames]).mean(dim=-1).numpy())
            out[row][1].append(1000.0 * np.hypot(*(r[:, frames, :2] - roots[:, frames, :2]
                                                   ).transpose(2, 0, 1)))
    return {row: (np.concatenate(g), np.concatenate(p)) for row, (g, p) in out.items()}


def score_set(ckpt, model: trajectory.TrajectoryModel, windows, indices, fps: float,
              horizons, subset_mask: np.ndarray) -> Dict:
    """Return {row: {group: {'global_mm', 'pelvis_mm', 'windows'}}} of one set."""
    frames = [metrics.horizon_frame(ms, fps) - 1 for ms in horizons]
    errors = per_window_errors(ckpt, model, windows, indices, fps, frames)
    groups = {'all': np.ones(len(indices), bool), 'turn_or_stop': subset_mask,
              'steady': ~subset_mask}
    out = {}
    for row, _ in ROWS:
        glob, pelvis = errors[row]
        out[row] = {g: {'windows': int(m.sum()),
                        'global_mm': dict(zip(horizons, glob[m].mean(0).tolist()))
                        if m.any() else {},
                        'pelvis_mm': dict(zip(horizons, pelvis[m].mean(0).tolist()))
                        if m.any() else {}}
                    for g, m in groups.items()}
    return out


def run(args) -> Dict:
    """Score every set; return the JSON-ready results."""
    cpu.use_cpu(args.threads)
    ckpt = checkpoint.load(args.checkpoint)
    model = trajectory.of_checkpoint(ckpt)
    if model is None:
        raise SystemExit(f'{args.checkpoint} has no trajectory model (motionte trajectory)')
    data = data_arguments({}, args)
    fps = ckpt.fps
    horizons = metrics.HORIZONS_MS
    results = {'checkpoint': args.checkpoint, 'split': args.split, 'fps': fps,
               'horizons_ms': list(horizons), 'turn_or_stop': {
                   'speed_change_m_s': args.speed_change_m_s,
                   'heading_change_deg': args.heading_change_deg},
               'trajectory': {k: v for k, v in model.to_extra().items()
                              if k in ('config', 'info')}, 'sets': {}}
    results['trajectory']['info'].pop('val_scores', None)
    for name, (windows, indices) in window_sets(args.split, ckpt.output_frames, data).items():
        mask = turn_or_stop(windows, indices, fps, args.speed_change_m_s,
                            args.heading_change_deg, metrics.horizon_frame(1000, fps))
        results['sets'][name] = score_set(ckpt, model, windows, indices, fps, horizons, mask)
    return results


def format_table(results: Dict) -> str:
    """Return the global_mm and pelvis_mm tables of every set and group."""
    horizons = results['horizons_ms']
    head = f"{'forecast':<40}" + ''.join(f'{h:>7}' for h in horizons)
    lines = [f"{results['split']} split, {results['checkpoint']}; mean over windows; "
             f"turn_or_stop: speed change > {results['turn_or_stop']['speed_change_m_s']} m/s "
             f"or heading > {results['turn_or_stop']['heading_change_deg']} deg within 1 s"]
    for name, rows in results['sets'].items():
        for group in ('all', 'turn_or_stop', 'steady'):
            count = rows['model'][group]['windows']
            if not count:
                continue
            for key in ('global_mm', 'pelvis_mm'):
                lines += ['', f'{name}, {group} ({count} windows): {key}', head]
                for row, label in ROWS:
                    values = rows[row][group][key]
                    lines.append(f'{label:<40}' + ''.join(
                        f'{evaluate._at(values, h):7.1f}' for h in horizons))
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Print the tables and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--checkpoint', default='models/h_te_cmu.pt')
    add_data_arguments(parser)  # --data, --test-subjects: as motionte evaluate
    parser.add_argument('--split', default='test', choices=('test', 'val'))
    parser.add_argument('--speed-change-m-s', type=float, default=0.3)
    parser.add_argument('--heading-change-deg', type=float, default=30.0)
    parser.add_argument('--threads', type=int, default=2)
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    results = run(args)
    print(format_table(results))
    if args.json:
        write_json(args.json, results)
    return 0


if __name__ == '__main__':
    sys.exit(main())
