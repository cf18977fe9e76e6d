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

"""MPJPE against hand-computed values, and evaluation on a tiny synthetic dataset."""

import json
from pathlib import Path

from motionte_ros import metrics
from motionte_ros.body import skeleton
from motionte_ros.data.labels import CLASS_NAMES
from motionte_ros.data.synthetic import synthetic_windows
from motionte_ros.training import evaluate, plots
from motionte_ros.training.tiny import make_tiny_checkpoint
import numpy as np
import pytest
import torch

torch.set_num_threads(1)


def test_horizon_frames_are_rounded_and_one_based():
    assert [metrics.horizon_frame(ms, 60) for ms in metrics.HORIZONS_MS] == \
        [5, 10, 19, 24, 34, 60]
    assert [metrics.horizon_frame(ms, 25) for ms in (80, 160, 1000)] == [2, 4, 25]
    assert metrics.horizon_frame(1, 60) == 1


def test_mpjpe_against_hand_computed_values():
    target = np.zeros((2, 3, skeleton.NUM_JOINTS, 3))
    pred = np.zeros_like(target)
    pred[:, :, 5] = (0.03, 0.04, 0.0)      # 50 mm on one joint
    pred[0, 2, 7] = (0.0, 0.0, -0.023)     # 23 mm more in frame 3 of window 0
    pred[:, :, 0] = (1.0, 0.0, 0.0)        # the root is not scored
    per_frame = metrics.mpjpe_per_frame_mm(pred, target)
    joints = skeleton.NUM_JOINTS - 1
    expected = np.array([50.0, 50.0, 50.0 + 23.0 / 2]) / joints
    np.testing.assert_allclose(per_frame.numpy(), expected)
    all_joints = metrics.mpjpe_per_frame_mm(pred, target, joints=range(24))
    np.testing.assert_allclose(all_joints.numpy()[0], (50.0 + 1000.0) / 24)
    at = metrics.mpjpe_at_horizons_mm(pred, target, fps=60, horizons_ms=(16, 50))
    assert at == pytest.approx({16: expected[0], 50: expected[2]})
    assert metrics.mean_error_mm(pred, target) == pytest.approx(expected.mean())


def test_mpjpe_rejects_bad_shapes_and_horizons():
    with pytest.raises(ValueError, match='must match'):
        metrics.per_joint_error_mm(np.zeros((2, 24, 3)), np.zeros((2, 23, 3)))
    with pytest.raises(ValueError, match='only 3 frames'):
        metrics.mpjpe_at_horizons_mm(np.zeros((1, 3, 24, 3)), np.zeros((1, 3, 24, 3)), 60,
                                     horizons_ms=(80,))


def test_select_windows_is_seeded_and_capped_per_action():
    labels = np.array([0] * 10 + [1] * 3 + [-1] * 5)
    a = evaluate.select_windows(labels, 4, seed=1)
    assert np.array_equal(a, evaluate.select_windows(labels, 4, seed=1))
    assert np.bincount(labels[a] + 1).tolist() == [4, 4, 3]
    assert len(evaluate.select_windows(labels, 0, seed=1)) == 18


@pytest.fixture(scope='module')
def tiny(tmp_path_factory):
    return make_tiny_checkpoint(tmp_path_factory.mktemp('eval') / 'tiny.pt')


def test_evaluation_on_synthetic_windows(tiny, tmp_path):
    windows = synthetic_windows(60, seed=5)
    config = evaluate.EvalConfig(windows_per_action=15, seed=0)
    results = evaluate.run([tiny], config, windows=windows, fps=60.0)
    assert list(results['models']) == ['zero_velocity', 'constant_velocity', 'tiny']
    assert results['windows'] == 45 and set(results['windows_per_action']) == \
        {CLASS_NAMES[0], CLASS_NAMES[1], CLASS_NAMES[2]}
    # Zero velocity, recomputed by hand on the same windows and averaged over actions.
    idx = evaluate.select_windows(windows.labels, 15, 0)
    x, y = windows.gather(idx)
    err = np.linalg.norm(y - x[:, -1:], axis=-1)[..., 1:].mean(axis=2) * 1000  # (N, T)
    labels = windows.labels[idx]
    by_action = [err[labels == k, 59].mean() for k in range(3)]
    assert results['models']['zero_velocity']['average'][1000] == pytest.approx(
        np.mean(by_action), rel=1e-5)
    table = evaluate.format_table(results)
    assert 'zero_velocity' in table and 'tiny' in table and '1000' in table
    json.dumps(results)  # plain data
    png = plots.plot_error_vs_horizon(
        {n: r['average'] for n, r in results['models'].items()}, tmp_path / 'f.png')
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_mismatched_frame_rate_is_refused(tiny):
    with pytest.raises(ValueError, match='at 60.0 Hz, the test windows'):
        evaluate.run([tiny], windows=synthetic_windows(8), fps=50.0)


def test_a_model_observing_fewer_frames_sees_the_last_frames_of_each_window(tmp_path):
    from motionte_ros.models import checkpoint
    from motionte_ros.models import registry
    torch.manual_seed(0)
    short = registry.build('s_te', {'input_frames': 40, 'output_frames': 100})
    path = checkpoint.save(tmp_path / 'short.pt', short, fps=60.0)
    windows = synthetic_windows(30, seed=2)
    results = evaluate.run([path], evaluate.EvalConfig(windows_per_action=0), windows=windows,
                           fps=60.0)
    x, y = windows.gather(np.arange(30))
    with torch.no_grad():
        pred = short.eval()(torch.from_numpy(np.ascontiguousarray(x[:, -40:])))
    labels = windows.labels
    expected = np.mean([metrics.mpjpe_at_horizons_mm(pred[labels == k], y[labels == k], 60,
                                                     (1000,))[1000] for k in range(3)])
    assert results['models']['short']['average'][1000] == pytest.approx(expected, rel=1e-5)
    assert results['checkpoints'] == {'short': str(path)}
    longer = registry.build('s_te', {'input_frames': 120, 'output_frames': 100})
    with pytest.raises(ValueError, match='120->100 frames'):
        evaluate.run([checkpoint.save(tmp_path / 'long.pt', longer, fps=60.0)],
                     windows=windows, fps=60.0)


def test_everyday_set_holds_other_trials_and_the_split_slowed_down(tmp_path):
    from motionte_ros.data import preprocess
    from motionte_ros.data.dataset import build_dataset, DataConfig
    fixtures = Path(__file__).resolve().parent / 'fixtures'
    ds = build_dataset(DataConfig(data_root=str(fixtures), cache_dir=str(tmp_path),
                                  input_frames=10, output_frames=10, stride_frames=5,
                                  val_subjects=('35',), test_subjects=()))
    windows, names = evaluate.everyday_windows(ds, 'train', (2.0, 3.0))
    assert names == ['other', 'slowed 2x', 'slowed 3x']
    walk = ds.recordings[0]  # 07_03, walking: no 'other' group, two slowed copies
    assert walk.name == 'cmu/07_03' and walk.num_frames == 60
    slowed = preprocess.resample(walk.positions_m, 60.0, 120.0)
    assert len(slowed) == 119
    counts = np.bincount(windows.labels, minlength=3)
    assert counts[0] == 0 and counts[1] == len(range(0, 119 - 20 + 1, 5))
    first = windows.gather([int(np.flatnonzero(windows.labels == 1)[0])])
    np.testing.assert_allclose(first[0][0], slowed[:10], atol=1e-6)
    np.testing.assert_allclose(first[1][0], slowed[10:20], atol=1e-6)
    with pytest.raises(ValueError, match='slow_factors must be > 1'):
        evaluate.everyday_windows(ds, 'train', (0.5,))


def train_tiny_velocity_model(path: Path) -> Path:
    """Train a tiny H-TE (5 -> 10 frames, velocity residual) for one epoch into `path`."""
    from motionte_ros.config import from_dict
    from motionte_ros.training import train
    from motionte_ros.training.tiny import tiny_train_config
    model = {'joint_units': 4, 'limb_units': 8, 'node_units': 8, 'body_units': 16,
             'bottleneck_units': 8, 'upper_units': 16, 'init': 'xavier', 'residual': True,
             'velocity_residual': True, 'input_frames': 5, 'output_frames': 10}
    train.run(from_dict(train.TrainConfig, tiny_train_config(
        path, model_config=model, epochs=1, classifier_epochs=0)), progress=False)
    return path


def test_evaluate_command_scores_the_everyday_set_of_a_split(tmp_path, capsys):
    fixtures = Path(__file__).resolve().parent / 'fixtures'
    ckpt = train_tiny_velocity_model(tmp_path / 'm.pt')
    config = tmp_path / 'eval.yaml'
    config.write_text(
        f'data: {{data_root: "{fixtures}", cache_dir: "{tmp_path / "cache"}", '
        'input_frames: 10, output_frames: 10, stride_frames: 5, '
        'val_subjects: ["35"], test_subjects: []}\n'
        'horizons_ms: [80, 160]\nslow_factors: [2.0, 3.0]\n')
    out = tmp_path / 'e.json'
    assert evaluate.main(['--checkpoint', str(ckpt), '--config', str(config),
                          '--set', 'everyday', '--split', 'val', '--json', str(out)]) == 0
    table = capsys.readouterr().out
    assert 'everyday set of the val split, average over groups' in table
    results = json.loads(out.read_text())
    # 35_17 (30 frames at 60 Hz, running) slowed 2x (59 frames) and 3x (88 frames).
    assert results['windows_per_action'] == {'slowed 2x': 8, 'slowed 3x': 14}
    assert set(results['models']) == {'zero_velocity', 'constant_velocity', 'm'}
