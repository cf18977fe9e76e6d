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
Fit the learned pelvis trajectory onto a checkpoint: `motionte trajectory --checkpoint A.pt`.

The ridge regression of models/trajectory.py is fitted on the train split's
windows (every trial long enough for the trajectory's input and the model's
output, short walks included, stride 2) and the same trials slowed down
1.5, 2 and 3 times (evaluate.everyday_windows: a pose does not tell the
speed, so slowed copies teach the fit to read the pelvis's own velocity),
one fit per candidate of `GRID`; the candidate chosen is the one with the
lowest validation score, the mean over the six horizons of the pelvis's
ground-plane error, averaged over three groups of the val split: all its
windows, its walking windows and its everyday proxy (so neither the
playground trials, the walks nor the slowed trials alone decide).  The chosen
model's validation residuals per horizon become its `sigma_m`.  The model
is written into the checkpoint's extra['trajectory'] (the rest unchanged).
Seconds on 2 cores.
"""

import argparse
from typing import Any, Dict, List, Optional, Sequence, Tuple

from motionte_ros import metrics
from motionte_ros.models import trajectory
import numpy as np

# (ridge, pose_ridge, gate_pose) candidates, the other fields at TrajectoryConfig's
# defaults; a pose_ridge of None reads no pose (TrajectoryConfig.pose False).
GRID: Tuple[Tuple[float, Optional[float], bool], ...] = tuple(
    [(r, None, False) for r in (1.0, 10.0)]
    + [(r, p, g) for r in (1.0, 10.0) for g in (False, True)
       for p in (100.0, 300.0, 1000.0, 3000.0, 10000.0)])
SLOW_FACTORS: Tuple[float, ...] = (1.5, 2.0, 3.0)
MAX_WINDOWS_PER_GROUP = 6000  # seeded subsample of each group (memory: 2 cores, shared host)
FIT_STRIDE_FRAMES = 2
VAL_STRIDE_FRAMES = 5


def window_arrays(windows, indices) -> Tuple[np.ndarray, ...]:
    """Return roots in, root-relative poses in, roots out, poses out of some windows."""
    indices = np.asarray(indices, dtype=np.int64)
    x, y = windows.gather(indices)
    mean = windows.gather_mean_poses(indices)[:, None]
    roots_in, roots_out = windows.gather_roots(indices)
    return roots_in, x + mean, roots_out, y + mean


def data_config(input_frames: int, output_frames: int, data: Optional[Dict] = None):
    """Return the DataConfig of the trajectory windows (short trials kept, e.g. walks)."""
    from motionte_ros.config import from_dict
    from motionte_ros.data.dataset import DataConfig
    values = dict(data or {}, input_frames=int(input_frames), output_frames=int(output_frames),
                  short_trials='keep', stride_frames=VAL_STRIDE_FRAMES)
    return from_dict(DataConfig, values, where='data')


def _some(count: int, seed: int) -> np.ndarray:
    """Return at most MAX_WINDOWS_PER_GROUP seeded, sorted indices of `count` windows."""
    if count <= MAX_WINDOWS_PER_GROUP:
        return np.arange(count)
    return np.sort(np.random.default_rng(seed).choice(count, MAX_WINDOWS_PER_GROUP,
                                                      replace=False))


def split_groups(dataset, split: str, stride: int) -> Dict[str, Tuple[np.ndarray, ...]]:
    """Return {'all', 'walking', 'everyday': arrays} of one split's windows (subsampled)."""
    from motionte_ros.data import labels
    from motionte_ros.training.evaluate import everyday_windows
    windows = dataset.windows(split, stride_frames=stride)
    every = np.arange(len(windows))
    walking = every[windows.labels == labels.class_index('walking')]
    out = {'all': window_arrays(windows, _some(len(windows), 0))}
    if len(walking):
        out['walking'] = window_arrays(windows, walking[_some(len(walking), 1)])
    slowed, _ = everyday_windows(dataset, split, SLOW_FACTORS)
    out['everyday'] = window_arrays(slowed, _some(len(slowed), 2))
    return out


def pelvis_curve_mm(model: trajectory.TrajectoryModel, arrays) -> np.ndarray:
    """Return the model's pelvis ground-plane error per predicted frame (K,), mm."""
    predicted, _ = model.predict(arrays[0], arrays[1])
    return metrics.pelvis_horizontal_per_frame_mm(predicted, arrays[2]).numpy()


def fit_checkpoint_trajectory(dataset, output_frames: int, fps: float,
                              grid: Sequence[Tuple[float, Optional[float], bool]] = GRID
                              ) -> Tuple[trajectory.TrajectoryModel, List[Dict[str, Any]]]:
    """Fit every candidate on train, choose on val; return the model and the val scores."""
    groups = split_groups(dataset, 'train', FIT_STRIDE_FRAMES)
    train = tuple(np.concatenate([groups['all'][i], groups['everyday'][i]])
                  for i in range(4))
    del groups
    val = split_groups(dataset, 'val', VAL_STRIDE_FRAMES)
    frames = [metrics.horizon_frame(ms, fps) - 1 for ms in metrics.HORIZONS_MS]
    scores, best = [], None
    for ridge, pose_ridge, gate in grid:
        config = (trajectory.TrajectoryConfig(ridge=ridge, pose=False) if pose_ridge is None
                  else trajectory.TrajectoryConfig(ridge=ridge, pose_ridge=pose_ridge,
                                                   gate_pose=gate))
        model = trajectory.fit(config, *train, fps=fps)
        groups = {name: pelvis_curve_mm(model, arrays)[frames] for name, arrays in val.items()}
        score = float(np.mean([curve.mean() for curve in groups.values()]))
        scores.append({'ridge': ridge, 'pose_ridge': pose_ridge, 'gate_pose': gate,
                       'val_score_mm': score,
                       **{f'val_{g}_mm': c.tolist() for g, c in groups.items()}})
        if best is None or score < best[0]:
            best = (score, model)
    model = best[1]
    predicted, _ = model.predict(val['all'][0], val['all'][1])
    model.sigma_m = trajectory.residual_sigma_m(predicted, val['all'][2])
    model.info = {'fitted_on': f'train split, as recorded and slowed {SLOW_FACTORS}',
                  'train_windows': int(len(train[0])),
                  'chosen_on': 'val split: all windows, walking windows, everyday proxy',
                  'val_windows': {g: int(len(a[0])) for g, a in val.items()},
                  'data_fingerprint': dataset.fingerprint, 'val_score_mm': best[0]}
    return model, scores


def main(argv=None) -> int:
    """Run `motionte trajectory --checkpoint A.pt [--output B.pt] [--data DIR] [...]`."""
    parser = argparse.ArgumentParser(prog='motionte trajectory',
                                     description=__doc__.split('\n')[1])
    parser.add_argument('--checkpoint', required=True, help='checkpoint to add the model to')
    parser.add_argument('--output', help='write here instead of over the checkpoint')
    from motionte_ros.data.dataset import add_data_arguments, build_dataset, data_arguments
    add_data_arguments(parser)  # --data, --test-subjects: as motionte evaluate
    args = parser.parse_args(argv)
    from motionte_ros import cpu
    from motionte_ros.models import checkpoint
    cpu.use_cpu(2)
    ckpt = checkpoint.load(args.checkpoint)
    config = trajectory.TrajectoryConfig()
    if config.input_frames > ckpt.input_frames:
        raise ValueError(f'the trajectory reads {config.input_frames} frames, the model '
                         f'observes {ckpt.input_frames}')
    dataset = build_dataset(data_config(config.input_frames, ckpt.output_frames,
                                        data_arguments({}, args)))
    model, scores = fit_checkpoint_trajectory(dataset, ckpt.output_frames, ckpt.fps)
    for row in scores:
        print(f"ridge {row['ridge']:g} pose_ridge {row['pose_ridge']} gate_pose "
              f"{row['gate_pose']}: "
              f"val score {row['val_score_mm']:.1f} mm")
    print(f'chosen: ridge {model.config.ridge:g} pose {model.config.pose} '
          f'pose_ridge {model.config.pose_ridge:g} gate_pose {model.config.gate_pose}')
    blob = checkpoint.read_raw(args.checkpoint)
    extra = dict(blob.get('extra') or {})
    extra['trajectory'] = dict(model.to_extra(), info=dict(model.info, val_scores=scores))
    blob['extra'] = checkpoint.plain(extra)
    checkpoint.write_raw(blob, args.output or args.checkpoint)
    return 0
