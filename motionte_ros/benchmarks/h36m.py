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
Human3.6M: the published 3D protocol, and the paper's cross-dataset test.

`motionte benchmark h36m --data PATH --config config/bench_h36m.yaml --json J --png P`

PATH is the exponential-map release (una-dinosauria/human-motion-prediction's
`h3.6m/dataset`): `S1/walking_1.txt` ... one folder per subject, two
sub-actions per action, 99 values a frame at 50 Hz (data/h36m.py).
Human3.6M is not redistributable, so no file of it ships; the tests run this
module on small files they write.

Published protocol (LTD `load_data_3d` and `main_3d.py`; MSR-GCN
`datas/h36m`; siMLPe, which all follow):

- every 2nd frame (25 Hz), root position and rotation zeroed, the reference
  FK's 32 joints in mm (h36m.h36m_benchmark_positions_mm);
- joints: the models see 22 of the 32 (0, 1, 6, 11 are constant once the
  root is removed, 16, 20, 23, 24, 28, 31 sit on another joint); before
  scoring the constant ones keep their true positions and 16 and 24 are
  copied from 13, 20 from 19, 23 from 22, 28 from 27, 31 from 30;
- training on S1, S6, S7, S8, S9, S11, every window (stride 1); test on S5:
  per action 256 windows, 128 from each sub-action, drawn by
  RandomState(1234567890) as `find_indices_256` (native.srnn_256_starts);
- 10 observed + 25 predicted frames; the error at frames 2, 4, 8, 10, 14, 25
  (80 ... 1000 ms) is the mean over all 32 joints and the windows of an
  action, then over the 15 actions.

Cross-dataset test (Bütepage et al. 2017, Sec. 5): standard-body checkpoints
trained on CMU (`motionte train`) are scored, unchanged, on every subject's
H3.6M files retargeted onto the standard body (h36m.read_h36m_expmap),
resampled to the checkpoint's rate and normalised like the training data;
evaluate.run scores them with the zero- and constant-velocity baselines,
at most `cross_windows_per_action` seeded windows per action.
"""

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Sequence, Tuple

from motionte_ros import metrics
from motionte_ros.benchmarks import native
from motionte_ros.benchmarks.cmu_benchmark import best_temporal_encoder, with_zero_velocity
from motionte_ros.benchmarks.native import JointSet, ModelSpec
from motionte_ros.cli import report_user_error, user_errors
from motionte_ros.config import from_dict, load_yaml, to_dict, write_json
from motionte_ros.data import h36m, preprocess
from motionte_ros.data.windows import make_window_set
import numpy as np

H36M_JOINTS = JointSet(
    name='Human3.6M 32-joint tree',
    num_joints=h36m.H36M_NUM_JOINTS,
    used=(2, 3, 4, 5, 7, 8, 9, 10, 12, 13, 14, 15, 17, 18, 19, 21, 22, 25, 26, 27, 29, 30),
    copies=((16, 13), (20, 19), (23, 22), (24, 13), (28, 27), (31, 30)),
    # Indices into `used`: trunk (thorax .. head top), left arm (16-23 in the tree),
    # right arm (24-31), left leg (6-10), right leg (1-5).
    limbs=((8, 9, 10, 11), (12, 13, 14, 15, 16), (17, 18, 19, 20, 21), (4, 5, 6, 7),
           (0, 1, 2, 3)),
)
ALL_SUBJECTS: Tuple[str, ...] = ('S1', 'S5', 'S6', 'S7', 'S8', 'S9', 'S11')
# The 15 actions of the protocol, as the release names its files (walking_1.txt ...).
ACTIONS: Tuple[str, ...] = (
    'walking', 'eating', 'smoking', 'discussion', 'directions', 'greeting', 'phoning',
    'posing', 'purchases', 'sitting', 'sittingdown', 'takingphoto', 'waiting',
    'walkingdog', 'walkingtogether',
)

# MSR-GCN (Dang et al., ICCV 2021) on this protocol, mean of the 15 actions, mm at
# 80 ... 1000 ms (Droliven/MSRGCN datas_in_paper.md).
MSR_GCN_H36M_AVERAGE = (12.11, 25.55, 51.64, 62.93, 81.13, 114.18)


@dataclass(frozen=True)
class H36MBenchmarkConfig:
    """Where the release is, the protocol's splits and windows, and the models."""

    data: str = ''                       # the release's dataset folder (S1/ ... S11/)
    train_subjects: Tuple[str, ...] = ('S1', 'S6', 'S7', 'S8', 'S9', 'S11')
    test_subject: str = 'S5'
    actions: Tuple[str, ...] = ACTIONS
    input_frames: int = 10               # observed frames at 25 Hz
    output_frames: int = 25              # predicted frames (25: 1000 ms)
    windows_per_subaction: int = 128     # 128 x 2 = the standard 256 per action
    train_stride_frames: int = 1         # frames between training windows (reference: 1)
    fps: float = h36m.H36M_BENCHMARK_FPS  # 25 Hz after keeping every 2nd frame
    horizons_ms: Tuple[int, ...] = metrics.HORIZONS_MS
    # Models trained on the train subjects and scored on S5; zero velocity is added.
    models: Tuple[ModelSpec, ...] = (ModelSpec(model='zero_velocity'),)
    save_dir: str = ''                   # '' = keep no weights; else one .pt per model
    # Cross-dataset test: CMU-trained standard-body checkpoints scored on these subjects.
    cross_checkpoints: Tuple[str, ...] = ()
    cross_subjects: Tuple[str, ...] = ALL_SUBJECTS
    cross_windows_per_action: int = 256  # seeded windows per action (0: all)
    cross_stride_frames: int = 10        # frames between candidate windows, checkpoint rate
    seed: int = 0                        # seeds the cross-dataset window choice


def action_file(root: Path, subject: str, action: str, subaction: int) -> Path:
    """Return the path of one sub-action's file (which may be absent)."""
    return Path(root) / subject / f'{action}_{subaction}.txt'


def sequence_mm(path: Path) -> np.ndarray:
    """Return one file's protocol poses (F, 32, 3), mm, 25 Hz."""
    return h36m.h36m_benchmark_positions_mm(h36m.read_h36m_expmap_frames(path))


def inventory(config: H36MBenchmarkConfig) -> Dict[str, Any]:
    """
    List the files the config reads, those absent, and the test actions that can be scored.

    A test action is scored only when both its sub-actions of the test subject
    are present (the protocol draws 128 windows from each).  An incomplete
    release is fine; a folder with none of the files is a wrong path.
    """
    root = Path(config.data)
    if not config.data or not root.is_dir():
        raise FileNotFoundError(f'no Human3.6M folder at {config.data!r}; pass --data PATH '
                                '(the exp-map release, S1/ ... S11/)')
    subjects = list(dict.fromkeys(
        list(config.train_subjects) + [config.test_subject]
        + (list(config.cross_subjects) if config.cross_checkpoints else [])))
    needed = [action_file(root, subject, action, sub) for subject in subjects
              for action in config.actions for sub in (1, 2)]
    absent = [p for p in needed if not p.is_file()]
    if len(absent) == len(needed):
        raise FileNotFoundError(f'no Human3.6M file under {root} (0 of {len(needed)}; '
                                f'expected the exp-map release layout S1/walking_1.txt ...); '
                                f'pass --data PATH')
    missing = {p.relative_to(root).as_posix() for p in absent}
    scored = [a for a in config.actions
              if not {f'{config.test_subject}/{a}_{k}.txt' for k in (1, 2)} & missing]
    if not scored:
        raise ValueError(f'{root}: no action has both {config.test_subject} sub-actions '
                         f'(absent: {sorted(missing)})')
    return {'root': str(root), 'files_expected': len(needed),
            'absent': sorted(missing), 'scored_actions': scored,
            'skipped_actions': [a for a in config.actions if a not in scored]}


def load_windows(config: H36MBenchmarkConfig, files: Dict[str, Any]
                 ) -> Tuple[List[np.ndarray], Dict[str, np.ndarray]]:
    """Return training sequences [(F, 22, 3)] and test windows {action: (256, T, 32, 3)}."""
    root = Path(config.data)
    absent = set(files['absent'])
    length = config.input_frames + config.output_frames
    used = list(H36M_JOINTS.used)
    train = []
    for subject in config.train_subjects:
        for action in config.actions:
            for sub in (1, 2):
                path = action_file(root, subject, action, sub)
                if path.relative_to(root).as_posix() not in absent:
                    train.append(sequence_mm(path)[:, used])
    test = {}
    for action in files['scored_actions']:
        seqs = [sequence_mm(action_file(root, config.test_subject, action, sub))
                for sub in (1, 2)]
        starts = native.srnn_256_starts(len(seqs[0]), len(seqs[1]), config.input_frames,
                                        config.windows_per_subaction)
        test[action] = np.concatenate([native.cut_windows(seq, s, length)
                                       for seq, s in zip(seqs, starts)])
    return train, test


def cross_dataset(config: H36MBenchmarkConfig, absent: Sequence[str] = ()) -> Dict[str, Any]:
    """Score the CMU-trained checkpoints on every cross subject's H3.6M files, per action."""
    from motionte_ros.models import checkpoint
    from motionte_ros.training import evaluate
    first = checkpoint.load(config.cross_checkpoints[0])
    fps, input_frames, output_frames = first.fps, first.input_frames, first.output_frames
    root = Path(config.data)
    eval_config = evaluate.EvalConfig(horizons_ms=tuple(config.horizons_ms),
                                      windows_per_action=config.cross_windows_per_action,
                                      seed=config.seed)
    per_action: Dict[str, Dict[str, Any]] = {}
    for action in config.actions:
        frames, lengths = [], []
        for subject in config.cross_subjects:
            for sub in (1, 2):
                path = action_file(root, subject, action, sub)
                if path.relative_to(root).as_posix() in absent:
                    continue
                recording = h36m.read_h36m_expmap(path)
                positions = preprocess.resample(recording.positions_m, recording.fps, fps)
                normalized, _, _ = preprocess.normalize(positions)
                frames.append(normalized.astype(np.float32))
                lengths.append(len(normalized))
        if not frames:
            continue   # every file of this action is absent
        offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
        windows = make_window_set(np.concatenate(frames), offsets, lengths, [-1] * len(lengths),
                                  range(len(lengths)), input_frames, output_frames,
                                  config.cross_stride_frames)
        if len(windows) == 0:
            raise ValueError(f'{action}: no H3.6M sequence fits a {input_frames} + '
                             f'{output_frames} frame window at {fps:g} Hz')
        per_action[action] = evaluate.run(config.cross_checkpoints, eval_config,
                                          windows=windows, fps=fps)
    if not per_action:
        raise ValueError(f'{root}: no cross-dataset file present for {config.cross_subjects}')
    names = list(next(iter(per_action.values()))['models'])
    models = {}
    for name in names:
        rows = {a: r['models'][name]['average'] for a, r in per_action.items()}
        models[name] = {'per_action': rows, 'average': {
            h: float(np.mean([row[h] for row in rows.values()])) for h in config.horizons_ms},
            'per_frame_mm': np.mean([r['models'][name]['per_frame_mm']
                                     for r in per_action.values()], axis=0).tolist()}
    return {'config': {'horizons_ms': list(config.horizons_ms)}, 'fps': fps,
            'windows': int(sum(r['windows'] for r in per_action.values())),
            'windows_per_action': {a: r['windows'] for a, r in per_action.items()},
            'subjects': list(config.cross_subjects),
            'checkpoints': {str(p): str(p) for p in config.cross_checkpoints},
            'models': models}


def run(config: H36MBenchmarkConfig, progress: bool = True,
        log: Callable[[str], None] = print) -> Dict[str, Any]:
    """
    Train on the train subjects, score S5 (and the cross-dataset test if configured).

    Absent files of an incomplete release are skipped and `log`ged once,
    before anything is read; results['coverage'] says which test actions were
    scored.
    """
    files = inventory(config)
    if files['absent']:
        log(f"Human3.6M at {files['root']}: {len(files['absent'])} of "
            f"{files['files_expected']} files absent, skipped: {', '.join(files['absent'])}")
    if files['skipped_actions']:
        skipped = ', '.join(files['skipped_actions'])
        log(f'test actions not scored (a {config.test_subject} sub-action absent): {skipped}')
    train_sequences, test_windows = load_windows(config, files)
    specs = with_zero_velocity(config.models)
    results = native.train_and_score(
        specs, train_sequences, config.train_stride_frames, test_windows,
        config.input_frames, config.output_frames,
        H36M_JOINTS, config.fps, config.horizons_ms, progress, config.save_dir or None)
    results['config'] = {**to_dict(config), 'horizons_ms': list(config.horizons_ms)}
    results['protocol'] = 'h36m'
    results['coverage'] = files
    if tuple(config.horizons_ms) == metrics.HORIZONS_MS:
        results['published'] = published_reference(files['scored_actions'], config.horizons_ms)
    results['best_temporal_encoder'] = best_temporal_encoder(results, results['training'])
    if config.cross_checkpoints:
        results['cross_dataset'] = cross_dataset(config, files['absent'])
    return results


def published_reference(actions: Sequence[str], horizons_ms: Sequence[int]) -> Dict[str, Any]:
    """Return MSR-GCN's published 15-action mean, marked when ours averages other actions."""
    row = dict(zip(horizons_ms, MSR_GCN_H36M_AVERAGE))
    ref: Dict[str, Any] = {'source': 'Dang et al. ICCV 2021 (Droliven/MSRGCN '
                                     'datas_in_paper.md)', 'rows': {'15 actions': row}}
    if set(actions) != set(ACTIONS):
        ref['rows'] = {f'15 actions (ours: {len(actions)}; not comparable)': row}
        ref['note'] = (f'the published row averages the 15 actions, the rows above '
                       f'{len(actions)} ({", ".join(actions)}): not the same average')
    return {'MSR-GCN': ref}


def format_all(results: Dict[str, Any], config: H36MBenchmarkConfig) -> str:
    """Return the protocol table and, if run, the cross-dataset table."""
    from motionte_ros.training import evaluate
    coverage = results.get('coverage') or {}
    scored = coverage.get('scored_actions', list(config.actions))
    covers = f'{len(scored)} of the 15 actions' if set(scored) <= set(ACTIONS) else \
        f'{len(scored)} actions'
    absent = len(coverage.get('absent', []))
    text = native.format_results(results, (
        f'Human3.6M, train {list(config.train_subjects)}, test {config.test_subject}, '
        f'{config.input_frames} -> {config.output_frames} frames at {config.fps:g} Hz, '
        f"{results['train_windows']} training windows; scored on {covers}"
        + (f' ({absent} files absent)' if absent else '')))
    if 'cross_dataset' in results:
        cross = results['cross_dataset']
        text += (f"\n\ncross-dataset: CMU-trained checkpoints on {cross['subjects']}, "
                 f"standard body at {cross['fps']:g} Hz\n" + evaluate.format_table(cross))
    return text


def main(argv: Sequence[str] = None) -> int:
    """Run `motionte benchmark h36m --data PATH [--config C.yaml] [--json J] [--png P]`."""
    parser = argparse.ArgumentParser(prog='motionte benchmark h36m',
                                     description=__doc__.split('\n')[1])
    parser.add_argument('--data', help='the H3.6M exp-map dataset folder (S1/ ... S11/)')
    parser.add_argument('--config', help='benchmark YAML (H36MBenchmarkConfig fields)')
    parser.add_argument('--cross-checkpoint', nargs='*', default=None,
                        help='CMU-trained checkpoints for the cross-dataset test')
    parser.add_argument('--json', help='write the results to this JSON file')
    parser.add_argument('--png', help='write the error-against-horizon figure here')
    parser.add_argument('--quiet', action='store_true', help='no training progress')
    args = parser.parse_args(argv)
    config = load_yaml(H36MBenchmarkConfig, args.config) if args.config else \
        H36MBenchmarkConfig()
    overrides: Dict[str, Any] = {}
    if args.data:
        overrides['data'] = args.data
    if args.cross_checkpoint is not None:
        overrides['cross_checkpoints'] = args.cross_checkpoint
    if overrides:
        config = from_dict(H36MBenchmarkConfig, {**to_dict(config), **overrides})
    try:
        results = run(config, progress=not args.quiet)
    except user_errors() as e:
        return report_user_error('motionte benchmark h36m', e)
    print(format_all(results, config))
    if args.json:
        write_json(args.json, results)
    if args.png:
        plot(results, args.png)
    return 0


def plot(results: Dict[str, Any], path) -> Path:
    """Write the error-against-horizon PNG, one panel each for figure_panels(results)."""
    from motionte_ros.training import plots
    return plots.plot_error_panels(figure_panels(results), path, title='Human3.6M')


def figure_panels(results: Dict[str, Any]) -> Dict[str, Dict[str, Any]]:
    """
    Return {panel title: {curve label: average by horizon}}: protocol and cross-dataset apart.

    They score different joints, bodies and rates, so their curves share no
    axes.  Only checkpoints are labelled CMU-trained; the baselines have no
    parameters.
    """
    from motionte_ros.models import registry
    coverage = results.get('coverage') or {}
    scored = len(coverage.get('scored_actions', results['windows_per_action']))
    panels = {f"protocol: S5, 32 joints, {results['fps']:g} Hz, {scored} actions":
              {n: r['average'] for n, r in results['models'].items()}}
    cross = results.get('cross_dataset')
    if cross:
        curves = {}
        for name, r in cross['models'].items():
            kind = 'parameter-free' if name in registry.BASELINES else 'CMU-trained'
            curves[f'{name} ({kind})'] = r['average']
        panels[f"cross-dataset: standard body, {cross['fps']:g} Hz, "
               f"{len(cross['windows_per_action'])} actions"] = curves
    return panels
