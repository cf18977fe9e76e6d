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

"""Tests of the benchmark protocols: windows, joint sets, scoring and the three runners."""

import json
import os
from pathlib import Path
import shutil
import time

from motionte_ros import cli, metrics
from motionte_ros.benchmarks import cli as bench_cli
from motionte_ros.benchmarks import cmu_benchmark, h36m as h36m_bench, native, ours
from motionte_ros.benchmarks.native import ModelSpec
from motionte_ros.config import from_dict
from motionte_ros.data import cmu_expmap, h36m
from motionte_ros.data.synthetic import synthetic_windows
from motionte_ros.training.tiny import make_tiny_checkpoint
import numpy as np
import pytest
import torch

torch.set_num_threads(1)
FIXTURES = Path(__file__).resolve().parent / 'fixtures'
TINY_TRAIN = {'epochs': 1, 'batch_size': 32, 'optimizer': 'adam', 'lr': 1e-3,
              'weight_decay': 0.0, 'input_dropout_start': 0.0, 'input_dropout_end': 0.0,
              'max_train_windows': 64, 'num_threads': 1}


def shared_data():
    """Return the shared data folder, or skip when it is absent."""
    root = Path(os.environ.get('MOTIONTE_DATA') or
                Path(__file__).resolve().parents[1].parent / 'shared' / 'data')
    if not (root / cmu_benchmark.BENCHMARK_FOLDER).is_dir():
        pytest.skip(f'no shared data at {root}')
    return root


def expmap_frames(num_frames, values_per_frame, seed):
    """Return smooth random exp-map frames (F, values) with root position values."""
    rng = np.random.default_rng(seed)
    t = np.arange(num_frames)[:, None] / 120.0
    amp = rng.uniform(0.05, 0.4, values_per_frame)
    freq = rng.uniform(0.3, 1.5, values_per_frame)
    phase = rng.uniform(0, 2 * np.pi, values_per_frame)
    frames = amp * np.sin(2 * np.pi * freq * t + phase)
    frames[:, :3] = 100.0 * frames[:, :3]
    return frames


def write_frames(path, frames):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('\n'.join(','.join(f'{v:.6f}' for v in row) for row in frames) + '\n')


def test_ltd_cmu_windows_follow_the_reference_draws():
    starts = native.ltd_cmu_test_starts(300, 10, 25)
    rng = np.random.RandomState(1234567890)
    assert starts.tolist() == [rng.randint(0, 300 - 75) + 40 for _ in range(8)]
    # A fresh generator per file: the same draws for every file of one length.
    assert native.ltd_cmu_test_starts(300, 10, 25).tolist() == starts.tolist()
    assert starts.min() >= 40 and starts.max() + 35 <= 300
    with pytest.raises(ValueError, match='too short'):
        native.ltd_cmu_test_starts(75, 10, 25)
    with pytest.raises(AssertionError, match='at most'):
        native.ltd_cmu_test_starts(300, 60, 25)


def test_srnn_256_windows_alternate_draws_between_subactions():
    s1, s2 = native.srnn_256_starts(400, 500, 10)
    assert len(s1) == len(s2) == 128
    rng = np.random.RandomState(1234567890)
    assert s1[0] == rng.randint(16, 250) + 40 and s2[0] == rng.randint(16, 350) + 40
    assert s1.min() >= 56 and s1.max() + 35 <= 400 and s2.max() + 35 <= 500
    with pytest.raises(ValueError, match='too short'):
        native.srnn_256_starts(166, 500, 10)


@pytest.mark.parametrize('joint_set', [cmu_benchmark.CMU_JOINTS, h36m_bench.H36M_JOINTS])
def test_joint_sets_partition_the_tree(joint_set):
    copied = {j for j, _ in joint_set.copies}
    assert not copied & set(joint_set.used)
    assert all(source in joint_set.used for _, source in joint_set.copies)
    assert sorted(j for limb in joint_set.limbs for j in limb) == list(range(
        len(joint_set.used)))


def check_constant_and_copied_joints(joint_set, positions_mm):
    ignored = set(range(joint_set.num_joints)) - set(joint_set.used)
    for joint, source in joint_set.copies:
        assert np.abs(positions_mm[:, joint] - positions_mm[:, source]).max() < 1e-6
    for joint in ignored - {j for j, _ in joint_set.copies}:
        assert np.ptp(positions_mm[:, joint], axis=0).max() < 1e-6, joint


def test_cmu_joints_left_out_are_constant_or_copies_on_real_frames():
    frames = cmu_expmap.read_cmu_expmap_frames(
        FIXTURES / 'expmap' / 'test' / 'walking' / 'walking_1.txt')
    positions = cmu_expmap.cmu_expmap_benchmark_positions_mm(frames)
    assert positions.shape == (31, 38, 3)
    check_constant_and_copied_joints(cmu_benchmark.CMU_JOINTS, positions)


def test_h36m_joints_left_out_are_constant_or_copies():
    positions = h36m.h36m_benchmark_positions_mm(expmap_frames(40, 99, seed=3))
    check_constant_and_copied_joints(h36m_bench.H36M_JOINTS, positions)


def test_score_of_zero_velocity_matches_hand_computation():
    joint_set = cmu_benchmark.CMU_JOINTS
    speeds = np.zeros(38)
    speeds[list(joint_set.used)] = np.linspace(1.0, 5.0, 25)  # mm per frame along x
    t = np.arange(35)
    windows = np.zeros((4, 35, 38, 3))
    windows[:, :, :, 0] = t[None, :, None] * speeds[None, None, :]
    for joint, source in joint_set.copies:
        windows[:, :, joint] = windows[:, :, source]
        speeds[joint] = speeds[source]
    entry = native.fit(ModelSpec(model='zero_velocity'), windows[:, :, list(joint_set.used)],
                       10, 25, joint_set, progress=False)
    results = native.score({'zero_velocity': entry}, {'walking': windows}, 10, joint_set, 25.0)
    for ms in metrics.HORIZONS_MS:
        k = metrics.horizon_frame(ms, 25.0)  # frames after the last observed one
        expected = speeds.sum() * k / 38  # mean over all 38 joints
        assert results['models']['zero_velocity']['average'][ms] == pytest.approx(expected)


def test_fit_reads_the_recipe_and_rejects_fixed_joint_models():
    joint_set = h36m_bench.H36M_JOINTS
    windows = np.random.default_rng(0).normal(size=(64, 35, 22, 3)).astype(np.float32)
    entry = native.fit(ModelSpec(model='simlpe', model_config={'blocks': 1},
                                 train={**TINY_TRAIN, 'epochs': 2}),
                       windows, 10, 25, joint_set, progress=False)
    assert [h['epoch'] for h in entry['history']] == [1, 2]
    assert entry['mean_mm'].shape == (22, 3)
    with pytest.raises(ValueError, match='fixed joint set'):
        native.fit(ModelSpec(model='s_te'), windows, 10, 25, joint_set, progress=False)
    with pytest.raises(ValueError, match='unknown keys'):
        native.fit(ModelSpec(model='gru', train={'epoch': 3}), windows, 10, 25, joint_set)
    with pytest.raises(ValueError, match='without augmentation'):
        native.fit(ModelSpec(model='gru', train={'augment_mirror': True}), windows, 10, 25,
                   joint_set)


def test_learning_rate_schedule_spans_the_time_budget():
    budget = native.train_config_of(ModelSpec(model='gru', train={'epochs': 5,
                                                                  'time_budget_s': 10.0}))
    now = time.monotonic()
    assert native._schedule_epoch(budget, 0, now) == pytest.approx(0.0, abs=0.05)
    assert native._schedule_epoch(budget, 0, now - 5.0) == pytest.approx(2.0, abs=0.05)
    assert native._schedule_epoch(budget, 1, now - 50.0) == 4.0  # decayed to the end
    assert native._schedule_epoch(budget, 3, now) == 3  # epochs still count
    plain = native.train_config_of(ModelSpec(model='gru', train={'epochs': 5}))
    assert native._schedule_epoch(plain, 1, now - 50.0) == 1


def write_cmu_benchmark(root):
    """Write a tiny benchmark copy: two train actions, three test files, 200 frames each."""
    folder = root / cmu_benchmark.BENCHMARK_FOLDER
    for i, (split, action) in enumerate([('train', 'walking'), ('train', 'running'),
                                         ('train', 'walking'), ('test', 'walking'),
                                         ('test', 'jumping'), ('test', 'running')]):
        number = 1 + len(list((folder / split / action).glob('*.txt'))) \
            if (folder / split / action).is_dir() else 1
        write_frames(folder / split / action / f'{action}_{number}.txt',
                     expmap_frames(200, 117, seed=i))
    return root


def test_cmu_benchmark_runs_on_written_files(tmp_path, capsys):
    root = write_cmu_benchmark(tmp_path / 'data')
    config = tmp_path / 'bench.yaml'
    config.write_text(json.dumps({
        'data_root': str(root), 'train_stride_frames': 1, 'input_frames': 50,
        'models': [{'model': 'simlpe', 'model_config': {'blocks': 1}, 'train': TINY_TRAIN,
                    'input_frames': 10},
                   {'label': 'h_te_residual', 'model': 'h_te',
                    'model_config': {'residual': True, 'init': 'xavier', 'joint_units': 4,
                                     'limb_units': 8, 'node_units': 8, 'body_units': 16,
                                     'bottleneck_units': 8, 'upper_units': 16},
                    'train': TINY_TRAIN}]}))
    out = tmp_path / 'out'
    code = cmu_benchmark.main(['--config', str(config), '--json', str(out / 'r.json'),
                               '--png', str(out / 'r.png'), '--quiet'])
    assert code == 0
    results = json.loads((out / 'r.json').read_text())
    assert list(results['models']) == ['zero_velocity', 'simlpe', 'h_te_residual']
    assert results['inventory']['scored_actions'] == ['jumping', 'running', 'walking']
    assert 'washwindow' in results['inventory']['missing']['test']
    assert 'jumping' in results['inventory']['missing']['train']
    assert results['windows_per_action'] == {'jumping': 8, 'running': 8, 'walking': 8}
    assert results['best_temporal_encoder'] == 'h_te_residual'
    # Both predict the same 25 frames; simlpe observes the last 10 of the 50.
    assert results['training']['simlpe']['input_frames'] == 10
    assert results['training']['h_te_residual']['input_frames'] == 50
    # Each trains on every window its own length fills: 3 files of 100 frames (every
    # 2nd of 200), 10 + 25 frames -> 66 windows a file, 50 + 25 -> 26.
    assert results['training']['simlpe']['train_windows'] == 3 * 66
    assert results['training']['h_te_residual']['train_windows'] == 3 * 26
    assert results['train_windows'] == 3 * 26
    rows = results['published']['MSR-GCN']['rows']
    assert rows['mean of 3 present']['80'] == pytest.approx((14.99 + 12.84 + 6.31) / 3)
    assert (out / 'r.png').stat().st_size > 0
    printed = capsys.readouterr().out
    assert 'zero_velocity' in printed and 'MSR-GCN' in printed


def test_cmu_benchmark_validation_scores_held_out_train_files(tmp_path, capsys):
    root = write_cmu_benchmark(tmp_path / 'data')
    out = tmp_path / 'v.json'
    code = cmu_benchmark.main(['--data', str(root), '--validate', '--json', str(out),
                               '--quiet'])
    assert code == 0
    results = json.loads(out.read_text())
    inventory = results['inventory']
    # walking has two train files: the last is scored, not trained on; running keeps
    # its only one; no test file is read and nothing is compared with published numbers.
    assert inventory['scored_split'].startswith('validation')
    assert inventory['files']['test'] == {'walking': ['walking_2.txt']}
    assert inventory['files']['train']['walking'] == ['walking_1.txt']
    assert inventory['files']['train']['running'] == ['running_1.txt']
    assert results['windows_per_action'] == {'walking': 8}
    assert 'published' not in results and 'targets' not in results
    assert 'VALIDATION' in capsys.readouterr().out


def test_cmu_benchmark_reports_a_missing_folder(tmp_path, capsys):
    assert cmu_benchmark.main(['--data', str(tmp_path)]) == 2
    assert 'no CMU exp-map benchmark' in capsys.readouterr().err


def test_cmu_benchmark_lists_the_local_copy_missing_actions():
    root = shared_data() / cmu_benchmark.BENCHMARK_FOLDER
    assert cmu_benchmark.missing_actions(root) == {
        'train': ['washwindow'], 'test': ['basketball_signal', 'directing_traffic']}


def write_h36m(root, subjects, actions, frames=360):
    for s, subject in enumerate(subjects):
        for a, action in enumerate(actions):
            for sub in (1, 2):
                write_frames(root / subject / f'{action}_{sub}.txt',
                             expmap_frames(frames + 10 * sub, 99, seed=100 * s + 10 * a + sub))
    return root


def test_h36m_runner_and_cross_dataset_test_run_on_written_files(tmp_path):
    actions = ('walking', 'eating')
    root = write_h36m(tmp_path / 'h36m', ('S1', 'S5'), actions)
    ckpt = make_tiny_checkpoint(tmp_path / 'tiny.pt')
    config = from_dict(h36m_bench.H36MBenchmarkConfig, {
        'data': str(root), 'train_subjects': ['S1'], 'actions': list(actions),
        'train_stride_frames': 10, 'cross_checkpoints': [str(ckpt)],
        'cross_subjects': ['S1', 'S5'], 'cross_windows_per_action': 4,
        'models': [{'model': 'gru', 'model_config': {'hidden_units': 8},
                    'train': TINY_TRAIN}]})
    results = h36m_bench.run(config, progress=False)
    assert list(results['models']) == ['zero_velocity', 'gru']
    assert results['windows_per_action'] == {'walking': 256, 'eating': 256}
    cross = results['cross_dataset']
    assert set(cross['models']) == {'zero_velocity', 'constant_velocity', 'tiny'}
    assert cross['windows_per_action'] == {'walking': 4, 'eating': 4}
    text = h36m_bench.format_all(results, config)
    assert 'cross-dataset' in text and 'MSR-GCN' in text


def test_h36m_runner_needs_one_scorable_test_action(tmp_path, capsys):
    root = write_h36m(tmp_path / 'h36m', ('S1',), ('walking',), frames=200)
    code = h36m_bench.main(['--data', str(root), '--quiet'])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert 'no action has both S5 sub-actions' in err and len(err.splitlines()) == 1
    assert h36m_bench.main(['--data', str(tmp_path)]) == 2   # no file at all: a wrong path
    assert 'no Human3.6M file under' in capsys.readouterr().err


def _without(root, copy, *files):
    """Copy a release-layout folder and remove some of its files."""
    shutil.copytree(root, copy)
    for name in files:
        (copy / name).unlink()
    return copy


def test_h36m_runner_on_an_incomplete_release(tmp_path, shipped_shape_checkpoint):
    actions = ('walking', 'eating', 'smoking', 'posing')
    full = write_h36m(tmp_path / 'full', ('S1', 'S5'), actions)
    # eating: one test sub-action absent; smoking: a training file; posing: every file.
    part = _without(full, tmp_path / 'part', 'S5/eating_2.txt', 'S1/smoking_1.txt',
                    *(f'{s}/posing_{k}.txt' for s in ('S1', 'S5') for k in (1, 2)))
    values = {'train_subjects': ['S1'], 'actions': list(actions),
              'cross_checkpoints': [str(shipped_shape_checkpoint)],
              'cross_subjects': ['S1', 'S5'], 'cross_windows_per_action': 4,
              'models': [{'model': 'zero_velocity'}, {'model': 'constant_velocity'}]}
    logs = []
    results = h36m_bench.run(from_dict(h36m_bench.H36MBenchmarkConfig,
                                       {**values, 'data': str(part)}), False, logs.append)
    # Listed once, before anything is read.
    assert len(logs) == 2
    assert logs[0].startswith(f'Human3.6M at {part}: 6 of 16 files absent, skipped: ')
    assert 'S5/eating_2.txt' in logs[0] and 'S1/smoking_1.txt' in logs[0]
    assert logs[1] == 'test actions not scored (a S5 sub-action absent): eating, posing'
    assert results['coverage']['scored_actions'] == ['walking', 'smoking']
    assert results['windows_per_action'] == {'walking': 256, 'smoking': 256}
    # Where it runs it is exact: the present actions score as on the complete release
    # (to 1e-5 mm: the training mean pose, subtracted and added back, differs).
    whole = h36m_bench.run(from_dict(h36m_bench.H36MBenchmarkConfig,
                                     {**values, 'data': str(full)}), False, logs.append)
    assert len(logs) == 2   # a complete release logs nothing
    for name in ('zero_velocity', 'constant_velocity'):
        for action in ('walking', 'smoking'):
            assert results['models'][name]['per_action'][action] == pytest.approx(
                whole['models'][name]['per_action'][action], abs=1e-5, rel=0)
    # The table says what it covers, and marks the published 15-action row.
    config = from_dict(h36m_bench.H36MBenchmarkConfig, {**values, 'data': str(part)})
    text = h36m_bench.format_all(results, config)
    assert 'scored on 2 of the 15 actions (6 files absent)' in text
    assert '15 actions (ours: 2; not comparable)' in text
    assert 'note: the published row averages the 15 actions, the rows above 2' in text
    # The cross-dataset test uses every file present; posing has none.
    cross = results['cross_dataset']
    assert set(cross['windows_per_action']) == {'walking', 'eating', 'smoking'}
    # The figure: protocol and cross-dataset in separate panels; baselines are not CMU-trained.
    panels = h36m_bench.figure_panels(results)
    protocol, crossed = panels.values()
    assert list(panels)[0].startswith('protocol: S5') and 'cross-dataset' in list(panels)[1]
    assert set(protocol) == {'zero_velocity', 'constant_velocity'}
    assert set(crossed) == {'zero_velocity (parameter-free)',
                            'constant_velocity (parameter-free)', 'h_te_tiny_in10 (CMU-trained)'}
    png = h36m_bench.plot(results, tmp_path / 'h36m.png')
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_h36m_baselines_need_no_training_file(tmp_path):
    full = write_h36m(tmp_path / 'full', ('S1', 'S5'), ('walking',))
    part = _without(full, tmp_path / 'part', 'S1/walking_1.txt', 'S1/walking_2.txt')
    config = {'data': str(part), 'train_subjects': ['S1'], 'actions': ['walking']}
    results = h36m_bench.run(from_dict(h36m_bench.H36MBenchmarkConfig, config), False,
                             lambda line: None)
    assert results['train_windows'] == 0 and list(results['models']) == ['zero_velocity']
    learned = {**config, 'models': [{'model': 'gru', 'model_config': {'hidden_units': 8},
                                     'train': TINY_TRAIN}]}
    with pytest.raises(ValueError, match='no training sequence'):
        h36m_bench.run(from_dict(h36m_bench.H36MBenchmarkConfig, learned), False,
                       lambda line: None)


def test_ours_checks_the_targets_against_the_scores(tmp_path):
    from test_baseline_models import window_set
    ckpt = make_tiny_checkpoint(tmp_path / 'h_te_tiny.pt')
    windows = window_set(synthetic_windows(24, seed=7))
    from motionte_ros.training.evaluate import EvalConfig
    results = ours.run([ckpt], EvalConfig(windows_per_action=0), windows=windows, fps=60.0)
    found = results['targets']
    assert found['best_h_te'] == 'h_te_tiny' and found['gru'] is None
    assert 'h_te_ahead_of_gru_from_320ms' not in found  # no GRU checkpoint scored
    fake = {'config': {'horizons_ms': [80, 320, 560, 1000]}, 'models': {
        'h': {'average': {80: 9.0, 320: 10.0, 560: 20.0, 1000: 30.0}},
        'g': {'average': {80: 8.0, 320: 11.0, 560: 21.0, 1000: 29.0}},
        's': {'average': {80: 8.0, 320: 11.0, 560: 21.0, 1000: 31.0}}}}
    fake['models']['c'] = {'average': {80: 50.0, 320: 50.0, 560: 20.5, 1000: 30.5}}
    checked = ours.targets(fake, {'h': 'h_te', 'g': 'gru', 's': 'simlpe', 'c': 'c_te'})
    assert checked['h_te_ahead_of_gru_from_320ms']['met'] is False  # 30 > 29 at 1000 ms
    simlpe_target = checked['best_te_ahead_of_simlpe_at_560_1000ms']
    assert simlpe_target['candidate'] == 'h' and simlpe_target['met'] is True
    assert simlpe_target['margin_mm'] == {560: 1.0, 1000: 1.0}
    assert simlpe_target['met_by'] == ['h', 'c']


def test_benchmark_command_is_wired_into_the_cli(capsys):
    assert cli.COMMANDS['benchmark'][0] == 'motionte_ros.benchmarks.cli'
    assert bench_cli.main([]) == 2
    assert set(bench_cli.PROTOCOLS) == {'ours', 'cmu', 'h36m'}
    assert 'h36m' in capsys.readouterr().out


def test_window_helpers_reject_windows_outside_the_sequence():
    seq = np.zeros((20, 3, 3))
    assert native.sliding_windows(seq, 8, 4).shape == (4, 8, 3, 3)
    with pytest.raises(AssertionError, match='leave'):
        native.cut_windows(seq, [15], 8)
