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
Time the CMU data layer: reading, retargeting, windowing, cold and from the cache.

    python bench/bench_data.py [--config config/data.yaml] [--json PATH]

Stages: every AMC and every BVH file read and retargeted (no dedup); the
dataset built cold (dedup, resample, normalise, split, cache write); the
dataset loaded from the cache with every split's windows materialised.
Also reports the AMC-vs-BVH agreement on the 19 trials that exist in both.
"""

import argparse
import json
from pathlib import Path
import sys
import tempfile
import time

from motionte_ros.config import from_dict, load_yaml, to_dict
from motionte_ros.data import bvh
from motionte_ros.data.dataset import add_data_arguments, build_dataset, data_arguments
from motionte_ros.data.dataset import DataConfig, resolve_data_root, SPLITS
from motionte_ros.data.readers import read_recording
import numpy as np


def _timed(function):
    start = time.perf_counter()
    result = function()
    return result, time.perf_counter() - start


def _read_all(files, fallback_asf: Path) -> int:
    frames = 0
    for path in files:
        options = {}
        if path.suffix == '.amc':
            # Subject 03 has no ASF; 07_12_trim.amc ends inside its last frame.
            options = {'drop_incomplete_last_frame': True}
            if not (path.parent / f'{path.parent.name}.asf').is_file():
                options['asf_path'] = fallback_asf
        frames += read_recording(path, **options).num_frames
    return frames


def _agreement_mm(cmu: Path) -> float:
    worst = 0.0
    for amc in sorted((cmu / 'asfamc').glob('*/*.amc')):
        subject, trial = amc.stem.split('_')[:2]
        bvh_path = cmu / 'bvh' / subject / f'{subject}_{trial}.bvh'
        if not bvh_path.is_file():
            continue
        asf = cmu / 'asfamc' / '07' / '07.asf' if subject == '03' else None
        a = read_recording(amc, asf_path=asf, drop_incomplete_last_frame=True)
        motion = bvh.read_bvh_motion(bvh_path)
        start = 2 if amc.stem.endswith('_trim') else 1
        motion = bvh.BvhMotion(motion.skeleton, motion.values[start:start + a.num_frames],
                               motion.header_frame_time_s)
        error = np.linalg.norm(a.positions_m - bvh.retargeted_positions(motion), axis=-1)
        worst = max(worst, float(error.max()) * 1000)
    return worst


def main(argv=None) -> int:
    """Run the benchmark and print a table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--config', default='', help='DataConfig YAML (default: defaults)')
    add_data_arguments(parser)  # --data, --test-subjects: as motionte evaluate
    parser.add_argument('--json', default='', metavar='PATH', help='write the results as JSON')
    args = parser.parse_args(argv)
    config = load_yaml(DataConfig, args.config) if args.config else from_dict(DataConfig, {})
    config = from_dict(DataConfig, data_arguments(to_dict(config), args), where='data')
    cmu = resolve_data_root(config) / 'cmu'
    if not (cmu / 'INDEX.tsv').is_file():
        print(f'no CMU data at {cmu}', file=sys.stderr)
        return 1
    amc_files = sorted((cmu / 'asfamc').glob('*/*.amc'))
    bvh_files = sorted((cmu / 'bvh').glob('*/*.bvh'))
    rows = []
    fallback_asf = cmu / config.fallback_asf
    frames, seconds = _timed(lambda: _read_all(amc_files, fallback_asf))
    rows.append(('read+retarget all AMC', len(amc_files), frames, seconds))
    frames, seconds = _timed(lambda: _read_all(bvh_files, fallback_asf))
    rows.append(('read+retarget all BVH', len(bvh_files), frames, seconds))
    with tempfile.TemporaryDirectory() as cache:
        cold_config = from_dict(DataConfig, {**to_dict(config), 'cache_dir': cache})
        dataset, seconds = _timed(lambda: build_dataset(cold_config))
        total = int(sum(r.num_frames for r in dataset.recordings))
        rows.append(('dataset build, cold', len(dataset.recordings), total, seconds))

        def load_and_window():
            ds = build_dataset(cold_config)
            count = 0
            for split in SPLITS:
                ws = ds.windows(split)
                count += ws.inputs.shape[0]
                assert ws.targets.shape[0] == ws.inputs.shape[0]
            return count
        windows, seconds = _timed(load_and_window)
        rows.append(('dataset from cache + all windows', len(dataset.recordings), total,
                     seconds))
    agreement_mm = _agreement_mm(cmu)

    print(f'{"stage":34s} {"files":>6s} {"frames":>8s} {"seconds":>8s} {"frames/s":>9s}')
    for name, files, frames, seconds in rows:
        print(f'{name:34s} {files:6d} {frames:8d} {seconds:8.2f} {frames / seconds:9.0f}')
    print(f'windows (all splits): {windows}; AMC vs BVH on the standard body, 19 trials: '
          f'max {agreement_mm:.4f} mm')
    if args.json:
        Path(args.json).write_text(json.dumps({
            'stages': [{'stage': n, 'files': f, 'frames': fr, 'seconds': s}
                       for n, f, fr, s in rows],
            'windows': windows, 'amc_bvh_max_error_mm': agreement_mm,
            'config': to_dict(config)}, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
