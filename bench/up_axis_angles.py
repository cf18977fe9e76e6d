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
The up-axis check on real motion: how far from +Z upright people's torsos go.

Replays every AMC trial of the data root's cmu/asfamc (`--data`, as `motionte
evaluate` takes it; default ../shared/data), or only those of `--test-subjects`,
through frames.UpAxisMonitor at its own rate, as the node does, and reports
per trial the largest angle of the 0.5-s mean pelvis -> neck direction from
+Z, the longest time above `--max-angle-deg` and whether the check fired
(above it for `--min-duration-s`).  Prints a table, writes --json.
"""

import argparse
import json
from pathlib import Path
import sys

from motionte_ros.config import from_dict
from motionte_ros.data.dataset import add_data_arguments, data_arguments, DataConfig
from motionte_ros.data.dataset import resolve_data_root
from motionte_ros.data.readers import read_recording
from motionte_ros.online.frames import UpAxisConfig, UpAxisMonitor
import numpy as np


def measure(path: Path, config: UpAxisConfig) -> dict:
    """Return the up-axis figures of one trial."""
    recording = read_recording(path)
    monitor = UpAxisMonitor(config)
    period_ns = int(round(1e9 / recording.fps))
    angles, fired, above_s, longest_s = [], False, 0.0, 0.0
    for i, pose in enumerate(recording.positions_m):
        monitor.update('body', (i + 1) * period_ns, pose)
        angle = monitor.angles_deg().get('body', float('nan'))
        angles.append(angle)
        above_s = above_s + 1 / recording.fps if angle > config.max_angle_deg else 0.0
        longest_s = max(longest_s, above_s)
        fired = fired or bool(monitor.flagged())
    return {'trial': path.name, 'description': recording.description[:48],
            'seconds': recording.num_frames / recording.fps,
            'max_angle_deg': float(np.nanmax(angles)),
            'p99_angle_deg': float(np.nanpercentile(angles, 99)),
            'longest_above_s': longest_s, 'fired': fired}


def main(argv=None) -> int:
    """Measure every trial, print the table, write --json."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    add_data_arguments(parser)  # --data, --test-subjects (default here: every subject)
    parser.add_argument('--max-angle-deg', type=float, default=UpAxisConfig.max_angle_deg)
    parser.add_argument('--min-duration-s', type=float, default=UpAxisConfig.min_duration_s)
    parser.add_argument('--json', type=Path, help='write the rows here')
    args = parser.parse_args(argv)
    config = UpAxisConfig(max_angle_deg=args.max_angle_deg, min_duration_s=args.min_duration_s)
    data = data_arguments({}, args)
    asfamc = resolve_data_root(from_dict(DataConfig, data, where='data')) / 'cmu' / 'asfamc'
    paths = sorted(p for p in asfamc.glob('*/*.amc')
                   if not args.test_subjects or p.parent.name in data['test_subjects'])
    if not paths:
        print(f'up_axis_angles: no *.amc under {asfamc}; set --data', file=sys.stderr)
        return 1
    rows, skipped = [], []
    for path in paths:
        try:
            rows.append(measure(path, config))
        except (OSError, ValueError) as e:  # a truncated file: named, not fatal
            skipped.append(f'{path.name}: {str(e)[:100]}')
    print(f'| trial | description | s | max deg | p99 deg | longest > '
          f'{config.max_angle_deg:g} deg (s) | fired |')
    print('|---|---|---:|---:|---:|---:|---|')
    for r in rows:
        print(f"| {r['trial']} | {r['description']} | {r['seconds']:.1f} | "
              f"{r['max_angle_deg']:.1f} | {r['p99_angle_deg']:.1f} | "
              f"{r['longest_above_s']:.2f} | {'yes' if r['fired'] else ''} |")
    total_min = sum(r['seconds'] for r in rows) / 60
    fired = sum(r['fired'] for r in rows)
    print(f'{len(rows)} trials, {total_min:.1f} min; fired in {fired}; skipped '
          f'{len(skipped)}: {skipped}')
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({'config': vars(config), 'rows': rows,
                                         'skipped': skipped}, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
