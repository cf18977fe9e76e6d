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

"""Global error, windows that carry the pelvis, and the learned pelvis trajectory."""

from pathlib import Path

from motionte_ros import metrics
from motionte_ros.body import skeleton
from motionte_ros.models import trajectory
import numpy as np
import pytest

FIXTURES = Path(__file__).resolve().parent / 'fixtures'


def test_global_error_counts_the_pelvis_and_the_pelvis_error_only_the_ground_plane():
    target = np.zeros((1, 5, skeleton.NUM_JOINTS, 3))
    pred = target.copy()
    pred[:, :, 0, 0] = 0.024       # the pelvis 24 mm off along X
    pred[:, :, 3, 2] = 0.048       # a spine joint 48 mm off along Z
    fps = 1000.0 / 80.0            # one frame per 80 ms
    glob = metrics.global_mpjpe_at_horizons_mm(pred, target, fps, (80,))
    assert glob[80] == pytest.approx((24 + 48) / 24)  # all 24 joints, pelvis included
    pose = metrics.mpjpe_at_horizons_mm(pred, target, fps, (80,))
    assert pose[80] == pytest.approx(48 / 23)        # root-relative: pelvis left out
    roots = np.zeros((2, 5, 3))
    moved = roots.copy()
    moved[0, :, :] = (0.003, 0.004, 1.0)             # 5 mm in the plane, 1 m up: height ignored
    assert metrics.pelvis_horizontal_at_horizons_mm(moved, roots, fps, (80,))[80] == \
        pytest.approx(2.5)
    with pytest.raises(ValueError, match=r'\(B, T, 3\) roots'):
        metrics.pelvis_horizontal_per_frame_mm(np.zeros((5, 3)), np.zeros((5, 3)))


def fixture_dataset(tmp_path):
    from motionte_ros.data.dataset import build_dataset, DataConfig
    return build_dataset(DataConfig(data_root=str(FIXTURES), cache_dir=str(tmp_path),
                                    input_frames=10, output_frames=10, stride_frames=5,
                                    val_subjects=('35',), test_subjects=()))


def test_windows_carry_the_pelvis_and_give_back_the_recorded_positions(tmp_path):
    ds = fixture_dataset(tmp_path)
    windows = ds.windows('train')
    assert windows.has_roots and len(windows) > 2
    i = 2
    rec = ds.recordings[int(windows.recording_index[i])]
    start = int(windows.start_frame[i])
    x, y = windows.gather([i])
    roots_in, roots_out = windows.gather_roots([i])
    mean = windows.gather_mean_poses([i])
    absolute = rec.absolute_positions_m()
    np.testing.assert_allclose(roots_in[0], rec.root_m[start:start + 10], atol=1e-6)
    np.testing.assert_allclose(y[0] + mean[0] + roots_out[0][:, None],
                               absolute[start + 10:start + 20], atol=1e-5)
    assert np.linalg.norm(roots_out[0, -1] - roots_in[0, 0]) > 0.01  # the walk moves
    from motionte_ros.data.windows import WindowSet
    bare = WindowSet(windows.frames, windows.recording_offsets, windows.recording_index,
                     windows.start_frame, windows.labels, 10, 10)
    with pytest.raises(ValueError, match='no root trajectory'):
        bare.gather_roots([0])


def walkers(n, seed, frames=110, fps=60.0):
    """Return roots (n, F, 3) and root-relative poses (n, F, J, 3) of bodies walking arcs."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / fps
    speed = rng.uniform(0.0, 1.5, n)[:, None]
    rate = rng.uniform(-1.0, 1.0, n)[:, None]          # heading rate, rad/s
    start = rng.uniform(-np.pi, np.pi, n)[:, None]
    heading = start + rate * t                          # (n, F)
    step = speed[..., None] / fps * np.stack([np.cos(heading), np.sin(heading)], -1)
    xy = np.cumsum(step, axis=1) + rng.uniform(-3, 3, (n, 1, 2))
    roots = np.concatenate([xy, np.full((n, frames, 1), 0.9)], -1)
    rest = skeleton.rest_pose_m() - skeleton.rest_pose_m()[0]
    poses = trajectory.rotate_z(np.broadcast_to(rest, (n, frames) + rest.shape),
                                heading[..., None])
    return roots, poses, heading


def test_the_learned_trajectory_follows_turning_walkers_better_than_held_or_constant():
    roots, poses, heading = walkers(400, seed=0)
    fit = trajectory.fit(trajectory.TrajectoryConfig(pose=False, ridge=1e-3),
                         roots[:, :10], poses[:, :10], roots[:, 10:], poses[:, 10:], fps=60.0)
    roots, poses, heading = walkers(100, seed=1)
    predicted, turned = fit.predict(roots[:, :10], poses[:, :10])
    truth = roots[:, 10:]
    learned = metrics.pelvis_horizontal_per_frame_mm(predicted, truth)[-1]
    held = metrics.pelvis_horizontal_per_frame_mm(trajectory.held(roots[:, :10], 100), truth)
    constant = metrics.pelvis_horizontal_per_frame_mm(
        trajectory.constant_velocity(roots[:, :10], 100, 6), truth)
    assert learned < 0.5 * constant[-1] and constant[-1] < held[-1]
    # The heading change is forecast too: the arcs turn at a constant rate.
    np.testing.assert_allclose(turned[:, -1], heading[:, -1] - heading[:, 9], atol=0.05)
    # Turning the walkers' rest poses by the forecast turn puts them where they will be.
    pose_now = np.repeat(poses[:, 9:10], 100, axis=1)
    placed = trajectory.global_positions(pose_now, predicted, turned, rotate_pose=True)
    true = poses[:, 10:] + truth[:, :, None]
    assert metrics.global_mpjpe_at_horizons_mm(placed, true, 60.0, (1000,))[1000] < \
        metrics.global_mpjpe_at_horizons_mm(pose_now + truth[:, :, None], true, 60.0,
                                            (1000,))[1000]


def test_the_trajectory_model_is_plain_data_in_a_checkpoint(tmp_path):
    from motionte_ros.models import checkpoint, registry
    roots, poses, _ = walkers(200, seed=2)
    model = trajectory.fit(trajectory.TrajectoryConfig(), roots[:, :10], poses[:, :10],
                           roots[:, 10:], poses[:, 10:], fps=60.0)
    model.sigma_m = np.full((100, 3), 0.01)
    net = registry.build('zero_velocity', {'input_frames': 10, 'output_frames': 100})
    path = checkpoint.save(tmp_path / 'c.pt', net, fps=60.0,
                           extra={'trajectory': model.to_extra()})
    loaded = trajectory.of_checkpoint(checkpoint.load(path))  # weights_only=True
    a, ta = model.predict(roots[:, :10], poses[:, :10])
    b, tb = loaded.predict(roots[:, :10], poses[:, :10])
    np.testing.assert_allclose(a, b, atol=1e-9)
    np.testing.assert_allclose(ta, tb, atol=1e-9)
    np.testing.assert_allclose(loaded.sigma_m, 0.01)
    with pytest.raises(ValueError, match='needs a checkpoint with a trajectory model'):
        trajectory.forecast_roots('learned', roots[:, :10], poses[:, :10], 100, 6, None)
    with pytest.raises(ValueError, match='root_motion must be one of'):
        trajectory.forecast_roots('teleport', roots[:, :10], poses[:, :10], 100, 6)


def test_evaluate_scores_global_error_beside_the_pose_error(tmp_path):
    from motionte_ros.models import checkpoint, registry
    from motionte_ros.training import evaluate
    ds = fixture_dataset(tmp_path)
    windows = ds.windows('train')
    roots_in, roots_out = windows.gather_roots(np.arange(len(windows)))
    x, y = windows.gather(np.arange(len(windows)))
    model = trajectory.fit(trajectory.TrajectoryConfig(pose=False, input_frames=5, lags=(1, 4),
                                                       heading_frames=2),
                           roots_in[:, -5:], x[:, -5:], roots_out, y, fps=60.0)
    net = registry.build('constant_velocity', {'input_frames': 10, 'output_frames': 10})
    path = checkpoint.save(tmp_path / 'cv.pt', net, fps=60.0,
                           extra={'trajectory': model.to_extra()})
    config = evaluate.EvalConfig(windows_per_action=0, horizons_ms=(80, 160))
    results = evaluate.run([path], config, windows=windows, fps=60.0)
    rows = results['global']
    assert set(rows) == {'zero_velocity', 'constant_velocity', 'cv', 'cv (held pelvis)',
                         'cv (constant_velocity pelvis)'}
    # Holding the whole last pose, by hand: the error in the fixed frame, pelvis included.
    mean = windows.gather_mean_poses(np.arange(len(windows)))[:, None]
    last = x[:, -1:] + mean + roots_in[:, -1:, None]
    true = y + mean + roots_out[:, :, None]
    by_hand = 1000 * np.linalg.norm(true[:, 9] - last[:, 0], axis=-1).mean()
    assert rows['zero_velocity']['global_mm']['average'][160] == pytest.approx(by_hand, rel=1e-5)
    assert rows['cv (held pelvis)']['pelvis_mm']['average'][160] == pytest.approx(
        rows['zero_velocity']['pelvis_mm']['average'][160])
    assert results['models']['cv']['pose_mm'] == results['models']['cv']['average']
    table = evaluate.format_table(results)
    assert 'global MPJPE' in table and 'pose_mm' in table and 'cv (held pelvis)' in table


def test_the_trajectory_bench_scores_every_row_on_windows_with_their_pelvis(tmp_path):
    import importlib.util
    from types import SimpleNamespace
    from motionte_ros.models import registry
    path = Path(__file__).resolve().parents[1] / 'bench' / 'bench_trajectory.py'
    spec = importlib.util.spec_from_file_location('bench_trajectory', path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    windows = fixture_dataset(tmp_path).windows('train')
    every = np.arange(len(windows))
    roots_in, roots_out = windows.gather_roots(every)
    x, y = windows.gather(every)
    mean = windows.gather_mean_poses(every)[:, None]
    model = trajectory.fit(trajectory.TrajectoryConfig(pose=False, input_frames=5, lags=(1, 4),
                                                       heading_frames=2),
                           roots_in[:, -5:], x[:, -5:] + mean, roots_out, y + mean, fps=60.0)
    ckpt = SimpleNamespace(input_frames=10, model=registry.build(
        'zero_velocity', {'input_frames': 10, 'output_frames': 10}))
    mask = bench.turn_or_stop(windows, every, 60.0, 0.3, 30.0, 10)
    assert mask.shape == (len(windows),)
    result = bench.score_set(ckpt, model, windows, every, 60.0, (80, 160), mask)
    assert [row for row, _ in bench.ROWS] == list(result)
    # The model is zero velocity: with the pelvis held it is holding the last pose.
    held, hold = result['model (held pelvis)']['all'], result['zero_velocity']['all']
    assert held['global_mm'][160] == pytest.approx(hold['global_mm'][160])
    assert held['windows'] == len(windows) and hold['global_mm'][160] > 0
    # The learned pelvis fitted on these very windows beats holding it.
    assert result['model']['all']['pelvis_mm'][160] < held['pelvis_mm'][160]


def test_a_still_pelvis_is_forecast_from_its_own_motion_whatever_the_pose_with_gate_pose():
    roots, poses, _ = walkers(300, seed=3)
    fits = {gate: trajectory.fit(trajectory.TrajectoryConfig(gate_pose=gate, pose_ridge=1.0),
                                 roots[:, :10], poses[:, :10], roots[:, 10:], poses[:, 10:],
                                 fps=60.0) for gate in (False, True)}
    still = np.repeat(roots[:2, 9:10], 10, axis=1)       # two bodies standing still
    pose = np.repeat(poses[:2, 9:10], 10, axis=1).copy()
    other = pose.copy()
    other[:, :, 10:] += 0.1                                # the same bodies, other poses
    for gate, fit in fits.items():
        a, _ = fit.predict(still, pose)
        b, _ = fit.predict(still, other)
        assert np.allclose(a, b, atol=1e-6) == gate
