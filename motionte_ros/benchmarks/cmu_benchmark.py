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
The 8-action CMU exp-map benchmark, scored as LTD and MSR-GCN score it.

`motionte benchmark cmu --config config/bench_cmu.yaml --json J --png P`

Protocol (LTD, wei-mao-2019/LearnTrajDep `utils/data_utils.py`
`load_data_cmu_3d` and `main_cmu_3d.py` `test`; MSR-GCN, Droliven/MSRGCN
`datas/cmu/motiondataset.py` and `run/cmu_runner.py`, which reuse it):

- data: `cmu/expmap_convseq2seq/{train,test}/ACTION/ACTION_N.txt`; the 38-joint
  tree's positions by the reference FK with the root's position and rotation
  ignored, every 2nd frame of the file (cmu_expmap.cmu_expmap_benchmark_positions_mm),
  in the benchmark's "mm"; frames are labelled 40 ms apart ("25 Hz").
- joints: the models see 25 of the 38 (joints 0, 1, 2, 7, 8, 13, which are
  constant once the root is removed, and 16, 20, 24, 27, 29, 33, 36, which
  sit on another joint, are left out); before scoring the constant joints
  keep their true positions and 16, 20, 29 are copied from 15, 24 and 27
  from 23, 33 and 36 from 32.
- windows: 10 observed (MSR-GCN; `input_frames`, up to 50, here) + 25
  predicted frames.  Training: every window of every train file (stride 1).
  Test: per test file, 8 windows drawn by a fresh RandomState(1234567890):
  idx = randint(0, F - 75), predicted frames idx + 50 .. idx + 74, whatever
  the number of observed frames.
- error: the mean over all 38 joints and the windows of an action of the
  Euclidean error at predicted frames 2, 4, 8, 10, 14, 25 (80 ... 1000 ms),
  then the mean over actions.

The local copy lacks files (see MISSING in the results): actions without
test files are not scored, and the published numbers are compared on the
actions present.
"""

import argparse
from dataclasses import dataclass
from pathlib import Path
import re
from typing import Any, Dict, List, Sequence, Tuple

from motionte_ros import metrics
from motionte_ros import paths
from motionte_ros.benchmarks import native
from motionte_ros.benchmarks.native import JointSet, ModelSpec
from motionte_ros.cli import report_user_error, user_errors
from motionte_ros.config import from_dict, load_yaml, to_dict, write_json
from motionte_ros.data import cmu_expmap
from motionte_ros.models import registry
import numpy as np

BENCHMARK_FOLDER = 'cmu/expmap_convseq2seq'
ACTIONS: Tuple[str, ...] = ('basketball', 'basketball_signal', 'directing_traffic', 'jumping',
                            'running', 'soccer', 'walking', 'washwindow')

CMU_JOINTS = JointSet(
    name='CMU exp-map 38-joint tree',
    num_joints=cmu_expmap.CMU_EXPMAP_NUM_JOINTS,
    used=(3, 4, 5, 6, 9, 10, 11, 12, 14, 15, 17, 18, 19,
          21, 22, 23, 25, 26, 28, 30, 31, 32, 34, 35, 37),
    copies=((16, 15), (20, 15), (29, 15), (24, 23), (27, 23), (33, 32), (36, 32)),
    # Indices into `used`: trunk (upper back .. head end), left arm (shoulder ..
    # thumb), right arm, left leg (knee .. toe end), right leg.
    limbs=((8, 9, 10, 11, 12), (13, 14, 15, 16, 17, 18), (19, 20, 21, 22, 23, 24),
           (0, 1, 2, 3), (4, 5, 6, 7)),
)

# MSR-GCN (Dang et al., ICCV 2021), 10 -> 25 frames.  The paper's average over the
# 8 actions, and its per-action numbers as its authors list them in the reference
# code (Droliven/MSRGCN datas_in_paper.md; their average of these: 8.72 / 15.83 /
# 30.57 / 38.10 / 51.83 / 78.63).  mm at 80, 160, 320, 400, 560, 1000 ms.
MSR_GCN_PAPER_AVERAGE = (8.81, 15.90, 30.43, 37.89, 51.69, 78.67)
MSR_GCN_PER_ACTION: Dict[str, Tuple[float, ...]] = {
    'basketball': (10.28, 18.94, 37.68, 47.03, 62.77, 86.96),
    'basketball_signal': (3.03, 5.68, 12.35, 16.26, 24.61, 47.91),
    'directing_traffic': (5.92, 12.09, 28.36, 38.04, 58.87, 111.04),
    'jumping': (14.99, 28.66, 55.86, 69.05, 92.13, 124.79),
    'running': (12.84, 20.42, 30.58, 34.42, 38.78, 48.03),
    'soccer': (10.92, 19.50, 37.05, 46.38, 64.41, 99.32),
    'walking': (6.31, 10.30, 17.64, 21.12, 27.24, 39.70),
    'washwindow': (5.49, 11.07, 25.05, 32.51, 45.87, 71.30),
}


@dataclass(frozen=True)
class CMUBenchmarkConfig:
    """Where the benchmark files are, its window sizes and the models trained on it."""

    # Folder holding cmu/expmap_convseq2seq; '' = $MOTIONTE_DATA, else ../shared/data.
    data_root: str = ''
    input_frames: int = 10               # observed frames (the published protocol: 10)
    output_frames: int = 25              # predicted frames (25: up to 1000 ms)
    test_windows_per_file: int = 8       # LTD / MSR-GCN: 8 seeded windows per test file
    train_stride_frames: int = 1         # frames between training windows (reference: 1)
    fps: float = cmu_expmap.BENCHMARK_NOMINAL_FPS  # rate the published horizons assume
    horizons_ms: Tuple[int, ...] = metrics.HORIZONS_MS
    # Models trained and scored; zero velocity is added when missing.
    models: Tuple[ModelSpec, ...] = (ModelSpec(model='zero_velocity'),)
    save_dir: str = ''                   # '' = keep no weights; else one .pt per model
    # True: choose recipes without the test split.  Each action's last train file
    # (of actions with two or more) is held out and scored in its place, with the
    # test split's windows per file; the models train on the other train files.
    validate: bool = False


def benchmark_root(config: CMUBenchmarkConfig) -> Path:
    """Return the benchmark folder (…/cmu/expmap_convseq2seq)."""
    base = Path(config.data_root) if config.data_root else paths.data_root()
    root = base / BENCHMARK_FOLDER
    if not root.is_dir():
        raise FileNotFoundError(f'no CMU exp-map benchmark at {root}; set data_root or '
                                '$MOTIONTE_DATA')
    return root


def list_files(root: Path, split: str) -> Dict[str, List[Path]]:
    """Return {action: files sorted by their number} of one split ('train' or 'test')."""
    out = {}
    for action in ACTIONS:
        numbered = []
        for path in (root / split / action).glob(f'{action}_*.txt'):
            match = re.fullmatch(rf'{action}_(\d+)', path.stem)
            if match:  # basketball_signal_1 is not a basketball file
                numbered.append((int(match.group(1)), path))
        out[action] = [path for _, path in sorted(numbered)]
    return out


def missing_actions(root: Path) -> Dict[str, List[str]]:
    """Return the actions without any file, per split."""
    return {split: [a for a, files in list_files(root, split).items() if not files]
            for split in ('train', 'test')}


def sequence_mm(path: Path) -> np.ndarray:
    """Return one file's benchmark poses (F, 38, 3) in the benchmark's mm."""
    return cmu_expmap.cmu_expmap_benchmark_positions_mm(
        cmu_expmap.read_cmu_expmap_frames(path))


def load_windows(config: CMUBenchmarkConfig
                 ) -> Tuple[List[np.ndarray], Dict[str, np.ndarray], Dict[str, Any]]:
    """Return train sequences [(F, 25, 3)], scored windows {action: (n, T, 38, 3)}, inventory."""
    root = benchmark_root(config)
    length = config.input_frames + config.output_frames
    used = list(CMU_JOINTS.used)
    train_files = list_files(root, 'train')
    scored_files = list_files(root, 'test')
    if config.validate:  # each action's last train file, where it has two or more
        scored_files = {a: p[-1:] for a, p in train_files.items() if len(p) >= 2}
        train_files = {a: p[:-1] if a in scored_files else p for a, p in train_files.items()}
    train, files = [], {'train': {}, 'test': {}}
    for action, action_paths in train_files.items():
        files['train'][action] = [p.name for p in action_paths]
        train.extend(sequence_mm(path)[:, used] for path in action_paths)
    test = {}
    for action, action_paths in scored_files.items():
        files['test'][action] = [p.name for p in action_paths]
        windows = [native.cut_windows(seq, native.ltd_cmu_test_starts(
            len(seq), config.input_frames, config.output_frames,
            config.test_windows_per_file), length)
            for seq in (sequence_mm(p) for p in action_paths)]
        if windows:
            test[action] = np.concatenate(windows)
    if not train or not test:
        raise ValueError(f'{root}: no training windows or no test files')
    inventory = {'root': str(root), 'files': files, 'missing': missing_actions(root),
                 'scored_split': 'validation (last train file)' if config.validate else 'test',
                 'scored_actions': list(test),
                 'trained_actions': [a for a, p in files['train'].items() if p]}
    return train, test, inventory


def with_zero_velocity(models: Sequence[ModelSpec]) -> Tuple[ModelSpec, ...]:
    """Return `models` with the zero-velocity baseline first when it is missing."""
    if any(m.model == 'zero_velocity' for m in models):
        return tuple(models)
    return (ModelSpec(model='zero_velocity'),) + tuple(models)


def best_temporal_encoder(results: Dict[str, Any], training: Dict[str, Any]) -> str:
    """Return the label of the temporal encoder with the lowest mean error ('' if none)."""
    tes = [label for label, t in training.items() if t['model'] in registry.TEMPORAL_ENCODERS]
    if not tes:
        return ''
    return min(tes, key=lambda n: np.mean(list(results['models'][n]['average'].values())))


def published_reference(actions: Sequence[str], horizons_ms: Sequence[int]) -> Dict[str, Any]:
    """Return MSR-GCN's published rows: paper average, per action, mean over `actions`."""
    assert tuple(horizons_ms) == metrics.HORIZONS_MS, \
        f'published numbers exist for {metrics.HORIZONS_MS} ms only'
    rows = {'paper, 8 actions': dict(zip(horizons_ms, MSR_GCN_PAPER_AVERAGE))}
    rows.update({a: dict(zip(horizons_ms, MSR_GCN_PER_ACTION[a])) for a in actions})
    rows[f'mean of {len(actions)} present'] = {
        h: float(np.mean([MSR_GCN_PER_ACTION[a][i] for a in actions]))
        for i, h in enumerate(horizons_ms)}
    return {'MSR-GCN': {'source': 'Dang et al. ICCV 2021; per action: Droliven/MSRGCN '
                                  'datas_in_paper.md', 'rows': rows}}


def run(config: CMUBenchmarkConfig, progress: bool = True) -> Dict[str, Any]:
    """Train the configured models on the benchmark's train split and score its test split."""
    train_sequences, test_windows, inventory = load_windows(config)
    specs = with_zero_velocity(config.models)
    results = native.train_and_score(
        specs, train_sequences, config.train_stride_frames, test_windows,
        config.input_frames, config.output_frames,
        CMU_JOINTS, config.fps, config.horizons_ms, progress, config.save_dir or None)
    results['config'] = {**to_dict(config), 'horizons_ms': list(config.horizons_ms)}
    results['protocol'] = 'cmu_benchmark'
    results['inventory'] = inventory
    if tuple(config.horizons_ms) == metrics.HORIZONS_MS and not config.validate:
        actions = inventory['scored_actions']
        results['published'] = published_reference(actions, config.horizons_ms)
        reference = results['published']['MSR-GCN']['rows'][f'mean of {len(actions)} present']
        best = best_temporal_encoder(results, results['training'])
        results['best_temporal_encoder'] = best
        if best:
            gap = native.relative_gap(results['models'][best]['average'], reference)
            results['gaps'] = {f'{best} vs MSR-GCN': gap}
            results['targets'] = {'best_te_within_10pct_of_msr_gcn': {
                'met': all(g <= 0.10 for g in gap.values()), 'gap': gap}}
    return results


def main(argv=None) -> int:
    """Run `motionte benchmark cmu --config C.yaml [--json PATH] [--png PATH]`."""
    parser = argparse.ArgumentParser(prog='motionte benchmark cmu',
                                     description=__doc__.split('\n')[1])
    parser.add_argument('--config', help='benchmark YAML (CMUBenchmarkConfig fields)')
    parser.add_argument('--data', help='folder holding cmu/expmap_convseq2seq (data_root)')
    parser.add_argument('--json', help='write the results to this JSON file')
    parser.add_argument('--png', help='write the error-against-horizon figure here')
    parser.add_argument('--validate', action='store_true',
                        help="score each action's last train file instead of the test split")
    parser.add_argument('--quiet', action='store_true', help='no training progress')
    args = parser.parse_args(argv)
    config = load_yaml(CMUBenchmarkConfig, args.config) if args.config else CMUBenchmarkConfig()
    overrides = {**({'data_root': args.data} if args.data else {}),
                 **({'validate': True} if args.validate else {})}
    if overrides:
        config = from_dict(CMUBenchmarkConfig, {**to_dict(config), **overrides})
    try:
        results = run(config, progress=not args.quiet)
    except user_errors() as e:
        return report_user_error('motionte benchmark cmu', e)
    missing = results['inventory']['missing']
    split = 'VALIDATION (last train file per action), ' if config.validate else ''
    title = (f'CMU 8-action benchmark, {split}{config.input_frames} -> '
             f'{config.output_frames} frames '
             f"at {config.fps:g} Hz (nominal), {results['train_windows']} training windows; "
             f"missing here: train {missing['train'] or 'none'}, test {missing['test'] or 'none'}")
    print(native.format_results(results, title))
    if args.json:
        write_json(args.json, results)
    if args.png:
        plot(results, args.png)
    return 0


def plot(results: Dict[str, Any], path) -> Path:
    """Write the error-against-horizon PNG: every model and MSR-GCN's published mean."""
    from motionte_ros.training import plots
    curves = {n: r['average'] for n, r in results['models'].items()}
    for name, ref in (results.get('published') or {}).items():
        present = [k for k in ref['rows'] if k.startswith('mean of')]
        if present:
            curves[f'{name} (published, {present[0]})'] = ref['rows'][present[0]]
    return plots.plot_error_vs_horizon(curves, path, title='CMU 8-action benchmark (25 Hz)')
