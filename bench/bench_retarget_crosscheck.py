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
The DeepMimic retargeting of CMU trials against the originals, on the standard body.

    python bench/bench_retarget_crosscheck.py [--data DIR] [--json PATH]

For each cmu/deepmimic trial marked CROSS-CHECK ONLY in INDEX.tsv, both the
DeepMimic file and the original (the AMC or BVH copy the dataset would
read) are retargeted onto the standard body; the DeepMimic one is sampled
at the original's rate (read_deepmimic(fps=...)), the time offset is the
lag within +-1 s that minimises the mean root-relative error, and the
error per joint is the distance of root-relative positions (pelvis
subtracted) in mm over the overlapping frames.  Also: the pelvis
trajectory error after removing its mean offset, and the ratio of the
distances the pelvis travels (the humanoid is smaller than most subjects).
"""

import argparse
import json
from pathlib import Path
import sys

from motionte_ros.body import skeleton
from motionte_ros.data import cmu_index
from motionte_ros.data.dataset import DataConfig, resolve_data_root, select_sources
from motionte_ros.data.deepmimic import read_deepmimic
from motionte_ros.data.readers import read_recording
import numpy as np

MAX_LAG_S = 0.5   # under half a walking stride: a whole stride would also match


def _best_lag(ours: np.ndarray, theirs: np.ndarray, max_lag: int):
    """Return (lag, per-joint mean error m) minimising the mean over lags in +-max_lag."""
    best = None
    for lag in range(-max_lag, max_lag + 1):
        a = ours[max(lag, 0):]
        b = theirs[max(-lag, 0):]
        n = min(len(a), len(b))
        if n < len(theirs) // 2:
            continue
        err = np.linalg.norm(a[:n] - b[:n], axis=-1)   # (n, 24)
        if best is None or err.mean() < best[1].mean():
            best = (lag, err.mean(axis=0), n)
    return best


def crosscheck(root: Path):
    """Return one result per cross-check trial."""
    cmu = root / 'cmu'
    originals = {(s.subject, s.trial): s for s in select_sources(DataConfig(
        data_root=str(root)))[0]}
    rows = []
    for entry in cmu_index.load_index(cmu / cmu_index.INDEX_FILE).values():
        if entry.file_format != 'deepmimic_json' or not entry.cross_check:
            continue
        source = originals[(entry.subject, entry.trial)]
        options = {'drop_incomplete_last_frame': True, 'asf_path': source.asf} \
            if source.fmt == 'amc' else {}
        original = read_recording(source.file, fps=source.fps, **options)
        dm = read_deepmimic(cmu / entry.file, fps=original.fps)
        a = dm.positions_m - dm.positions_m[:, :1]
        b = original.positions_m - original.positions_m[:, :1]
        lag, per_joint_m, frames = _best_lag(a, b, int(round(MAX_LAG_S * original.fps)))
        pa = dm.positions_m[max(lag, 0):][:frames, 0]
        pb = original.positions_m[max(-lag, 0):][:frames, 0]
        root_err = np.linalg.norm((pa - pa.mean(0)) - (pb - pb.mean(0)), axis=-1).mean()
        travel = (np.linalg.norm(np.diff(pa[:, :2], axis=0), axis=1).sum()
                  / max(np.linalg.norm(np.diff(pb[:, :2], axis=0), axis=1).sum(), 1e-9))
        rows.append({'trial': f'{entry.subject}_{entry.trial}', 'original': source.fmt,
                     'description': entry.description, 'fps': original.fps,
                     'frames': int(frames), 'lag_ms': 1000.0 * lag / original.fps,
                     'mean_mm': float(per_joint_m.mean() * 1000),
                     'per_joint_mm': {n: float(v * 1000)
                                      for n, v in zip(skeleton.JOINT_NAMES, per_joint_m)},
                     'pelvis_path_mm': float(root_err * 1000),
                     'travel_ratio': float(travel)})
    return sorted(rows, key=lambda r: r['trial'])


GROUPS = {'trunk': ('spine1', 'spine2', 'spine3', 'neck', 'head'),
          'hips': ('left_hip', 'right_hip'), 'knees': ('left_knee', 'right_knee'),
          'feet': ('left_ankle', 'right_ankle', 'left_foot', 'right_foot'),
          'shoulders': ('left_collar', 'right_collar', 'left_shoulder', 'right_shoulder'),
          'elbows': ('left_elbow', 'right_elbow'),
          'hands': ('left_wrist', 'right_wrist', 'left_hand', 'right_hand')}


def table(rows) -> str:
    """Return the per-trial errors (mm) as a Markdown table."""
    head = ['trial', 'from', 'lag ms', 'mean'] + list(GROUPS) + ['pelvis path', 'travel']
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for r in rows + [_mean_row(rows)]:
        groups = [np.mean([r['per_joint_mm'][j] for j in js]) for js in GROUPS.values()]
        lines.append('| ' + ' | '.join(
            [r['trial'], r['original'], f"{r['lag_ms']:.0f}", f"{r['mean_mm']:.0f}"]
            + [f'{g:.0f}' for g in groups]
            + [f"{r['pelvis_path_mm']:.0f}", f"{r['travel_ratio']:.2f}"]) + ' |')
    return '\n'.join(lines)


def _mean_row(rows):
    return {'trial': f'mean of {len(rows)}', 'original': '', 'lag_ms': float(
        np.mean([r['lag_ms'] for r in rows])), 'mean_mm': float(np.mean(
            [r['mean_mm'] for r in rows])),
        'per_joint_mm': {j: float(np.mean([r['per_joint_mm'][j] for r in rows]))
                         for j in skeleton.JOINT_NAMES},
        'pelvis_path_mm': float(np.mean([r['pelvis_path_mm'] for r in rows])),
        'travel_ratio': float(np.mean([r['travel_ratio'] for r in rows]))}


def main(argv=None) -> int:
    """Measure and print the table; write JSON with --json."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--data', default='', help='data root holding cmu/INDEX.tsv')
    parser.add_argument('--json', help='write the results here')
    args = parser.parse_args(argv)
    root = resolve_data_root(DataConfig(data_root=args.data))
    rows = crosscheck(root)
    if not rows:
        print(f'no CROSS-CHECK ONLY rows in {root}/cmu/INDEX.tsv', file=sys.stderr)
        return 1
    print(table(rows))
    if args.json:
        Path(args.json).write_text(json.dumps({'data_root': str(root), 'max_lag_s': MAX_LAG_S,
                                               'trials': rows, 'mean': _mean_row(rows)},
                                              indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
