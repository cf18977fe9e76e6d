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

"""Clean motion degraded like a body tracker's, and the evaluate command's tracker set."""

import json
from pathlib import Path

from motionte_ros.body import skeleton
from motionte_ros.data import preprocess
from motionte_ros.data.tracker_degradation import degrade, degrade_windows, DISTAL_JOINTS
from motionte_ros.data.tracker_degradation import scale_bones, smooth_noise, TrackerDegradation
from motionte_ros.training import evaluate
import numpy as np
import pytest

FIXTURES = Path(__file__).resolve().parent / 'fixtures'


def _walk(num_frames=600, fps=60.0):
    """Return a rigid body gliding along X and bobbing (bone lengths constant)."""
    t = np.arange(num_frames) / fps
    path = np.stack([1.2 * t, 0.0 * t, 0.95 + 0.03 * np.sin(2 * np.pi * t)], axis=1)
    return skeleton.rest_pose_m()[None] + path[:, None, :]


def test_the_degradation_is_seeded_and_off_when_zeroed():
    clean = _walk()
    config = TrackerDegradation()
    a, truth_a = degrade(clean, 60.0, config, seed=3)
    b, truth_b = degrade(clean, 60.0, config, seed=3)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, degrade(clean, 60.0, config, seed=4)[0])
    off = TrackerDegradation(rate_hz=0.0, bone_std_low_m=0.0, bone_std_high_m=0.0,
                             lost_fraction=0.0, tilt_max_deg=0.0)
    observed, truth = degrade(clean, 60.0, off, seed=0)
    np.testing.assert_allclose(observed, clean, atol=1e-12)
    np.testing.assert_allclose(truth, clean, atol=1e-12)
    with pytest.raises(ValueError, match='invalid tracker degradation'):
        TrackerDegradation(lost_fraction=1.5)


def test_jitter_losses_and_tilt_are_the_measured_tracker_ones():
    clean = _walk()
    medians, worst, tilts = [], [], []
    for seed in range(40):
        observed, truth = degrade(clean, 60.0, TrackerDegradation(rate_hz=0.0,
                                                                  lost_fraction=0.0), seed)
        bones = skeleton.bone_lengths_of(observed)[:, 1:].std(axis=0) * 1000  # mm
        medians.append(np.median(bones))
        worst.append(bones.max())
        up = truth[:, skeleton.JOINT_INDEX['head']] - truth[:, skeleton.JOINT_INDEX['pelvis']]
        clean_up = clean[:, skeleton.JOINT_INDEX['head']] - clean[:, 0]
        cos = np.sum(up * clean_up, axis=1) / np.linalg.norm(up, axis=1) / np.linalg.norm(
            clean_up, axis=1)
        tilts.append(np.degrees(np.arccos(np.clip(cos.min(), -1, 1))))
    # Kinect v2 (docs/data.md): median bone std 2-16 mm per recording, worst 14-70 mm.
    assert 1.5 < min(medians) and max(medians) < 18 and max(medians) > 12
    assert 7 < min(worst) and max(worst) < 80 and max(worst) > 45
    assert max(tilts) <= 15.0 + 1e-6 and max(tilts) > 10.0
    # 5 % of the joints dropped (stale) or inferred, at 30 Hz, on the tracker's frames.
    observed, truth = degrade(clean, 60.0, TrackerDegradation(bone_std_low_m=0.0,
                                                              bone_std_high_m=0.0,
                                                              tilt_max_deg=0.0), seed=1)
    assert len(observed) == len(truth) == 599  # to the last 30 Hz sample
    tracker = observed[::2]
    stale = np.all(np.abs(np.diff(tracker, axis=0)) < 1e-12, axis=-1)    # dropped joints
    assert 0.015 < stale.mean() < 0.035
    distal = [skeleton.JOINT_INDEX[j] for j in DISTAL_JOINTS]
    assert len(distal) == 8


def test_jitter_is_as_slow_as_a_kinects_and_white_when_asked():
    clean = _walk()
    lossless = {'lost_fraction': 0.0, 'tilt_max_deg': 0.0, 'bone_std_low_m': 0.008,
                'bone_std_high_m': 0.008}
    ratios = {}
    for smoothing_s in (0.0, 0.1):
        observed, truth = degrade(clean, 60.0, TrackerDegradation(
            jitter_smoothing_s=smoothing_s, **lossless), seed=3)
        noise = (observed - truth)[::2]                   # at the 30 Hz samples
        second = noise[2:] - 2 * noise[1:-1] + noise[:-2]
        ratios[smoothing_s] = second.std() / noise.std()
        # The jitter keeps its sigma: bone-length std 8 mm -> about 5.7 mm per axis.
        torso = noise[:, [skeleton.JOINT_INDEX[j] for j in ('spine3', 'neck')]]
        assert 0.0045 < torso.std() < 0.007
    assert abs(ratios[0.0] - np.sqrt(6.0)) < 0.2   # white: var of a second difference = 6
    # 0.1 s = 3 samples at 30 Hz: the second difference is about 0.14 of the jitter
    # (Kinect v2's torso: 0.5-0.9 mm at a bone-length std of 2-10 mm).
    assert 0.05 < ratios[0.1] < 0.25
    noise = smooth_noise(np.random.default_rng(0), (2000, 40, 3), 3.0)
    assert abs(noise.std() - 1.0) < 0.02 and noise.shape == (2000, 40, 3)


OFF = TrackerDegradation(rate_hz=0.0, bone_std_low_m=0.0, bone_std_high_m=0.0,
                         lost_fraction=0.0, tilt_max_deg=0.0)


def _normalized_windows(num_windows=6, input_frames=10, output_frames=20, seed=0):
    """Return (inputs, targets) of normalised windows of a waving, walking body."""
    rng = np.random.default_rng(seed)
    clean = _walk(400)
    wave = 0.2 * np.sin(np.arange(400) / 60.0 * 2 * np.pi * 1.3)
    clean[:, skeleton.JOINT_INDEX['left_wrist'], 2] += wave
    normalized = preprocess.normalize(clean)[0]
    starts = rng.integers(0, 400 - input_frames - output_frames, num_windows)
    x = np.stack([normalized[s:s + input_frames] for s in starts])
    y = np.stack([normalized[s + input_frames:s + input_frames + output_frames]
                  for s in starts])
    return x.astype(np.float32), y.astype(np.float32), clean


def test_window_degradation_off_is_the_identity_and_30_hz_keeps_a_straight_line():
    x, y, _ = _normalized_windows()
    rng = np.random.default_rng(0)
    xd, yd = degrade_windows(x, y, 60.0, OFF, rng)
    np.testing.assert_allclose(xd, x, atol=1e-6)
    np.testing.assert_allclose(yd, y, atol=1e-6)
    # At 30 Hz every other input frame is interpolated between tracker samples (and frame
    # 0 from the sample before the window): exact on a straight line.
    line = (np.arange(10, dtype=np.float32)[None, :, None, None] * 0.01
            * np.ones((3, 10, 24, 3), np.float32))
    at_30_hz = TrackerDegradation(bone_std_low_m=0.0, bone_std_high_m=0.0,
                                  lost_fraction=0.0, tilt_max_deg=0.0)
    np.testing.assert_allclose(degrade_windows(line, y[:3], 60.0, at_30_hz, rng)[0], line,
                               atol=1e-6)
    # ... and not on the wave: the odd frames are the tracker's interpolation.
    assert not np.allclose(degrade_windows(x, y, 60.0, at_30_hz, rng)[0], x, atol=1e-5)


def test_window_tilt_and_bone_scaling_commute_with_the_normalisation():
    # Scaling the bones of a trial, then normalising it, gives the scaled normalised poses.
    _, _, clean = _normalized_windows()
    rng = np.random.default_rng(1)
    scales = rng.uniform(0.85, 1.15, (1, skeleton.NUM_JOINTS))
    rooted = (clean - clean[:, :1])[None]
    expected = preprocess.normalize(scale_bones(rooted, scales)[0])[0]
    np.testing.assert_allclose(scale_bones(preprocess.normalize(clean)[0][None], scales)[0],
                               expected, atol=1e-9)
    lengths = skeleton.bone_lengths_of(scale_bones(rooted, scales)[0])
    np.testing.assert_allclose(lengths[:, 1:] / skeleton.bone_lengths_of(clean)[:, 1:],
                               np.broadcast_to(scales[:, 1:], lengths[:, 1:].shape), rtol=1e-6)
    # The tilt turns inputs and targets alike; the pelvis stays at the origin.
    x, y, _ = _normalized_windows()
    tilted = TrackerDegradation(rate_hz=0.0, bone_std_low_m=0.0, bone_std_high_m=0.0,
                                lost_fraction=0.0, tilt_max_deg=15.0)
    xd, yd = degrade_windows(x, y, 60.0, tilted, np.random.default_rng(2))
    np.testing.assert_allclose(np.linalg.norm(xd, axis=-1), np.linalg.norm(x, axis=-1),
                               atol=1e-5)
    angles = []
    for a, b in ((x, xd), (y, yd)):
        u, v = a[:, 0, skeleton.JOINT_INDEX['head']], b[:, 0, skeleton.JOINT_INDEX['head']]
        angles.append(np.degrees(np.arccos(np.clip(np.sum(u * v, -1) / np.linalg.norm(u, axis=-1)
                                                   / np.linalg.norm(v, axis=-1), -1, 1))))
    assert np.all(angles[0] <= 15.0 + 1e-3) and angles[0].max() > 3.0
    np.testing.assert_allclose(angles[0], angles[1], atol=0.05)


def test_window_jitter_and_losses_are_the_tracker_sets_on_the_input_only():
    x, y, _ = _normalized_windows(num_windows=400)
    config = TrackerDegradation(rate_hz=0.0, tilt_max_deg=0.0, lost_fraction=0.0)
    xd, yd = degrade_windows(x, y, 60.0, config, np.random.default_rng(3))
    np.testing.assert_allclose(yd, y, atol=1e-6)          # the clean future
    np.testing.assert_array_equal(xd[:, :, 0], 0.0)      # root-relative
    noise = xd - x
    # The pelvis's noise moves every joint: a joint's noise is its own minus the pelvis's,
    # per axis sigma * sqrt(2) on average over windows, sigma = std / sqrt(2) drawn in
    # [2, 16] mm; distal joints 4 x their own.
    trunk = noise[:, :, skeleton.JOINT_INDEX['spine1']].std() * 1000
    hand = noise[:, :, skeleton.JOINT_INDEX['left_hand']].std() * 1000
    sigma = np.sqrt(np.mean(np.linspace(2, 16, 1000) ** 2) / 2)
    assert trunk == pytest.approx(sigma * np.sqrt(2), rel=0.15)
    assert hand == pytest.approx(sigma * np.sqrt(17), rel=0.15)
    # Lost joints: half of them keep the previous value (stale).
    lossy = TrackerDegradation(rate_hz=0.0, tilt_max_deg=0.0, lost_fraction=0.4)
    xl, _ = degrade_windows(x, y, 60.0, lossy, np.random.default_rng(4))
    stale = np.all(np.abs(np.diff(xl[:, :, 1:], axis=1)) < 1e-9, axis=-1)
    assert 0.15 < stale.mean() < 0.25
    with pytest.raises(ValueError, match='at least 2 input frames'):
        degrade_windows(x[:, :1], y, 60.0, config, np.random.default_rng(0))


def test_tracker_set_windows_end_on_a_sample_as_the_predictors_do():
    # 30 Hz at 60 Hz: samples at even frames; 10 observed frames end on frame d + 9.
    assert evaluate.sample_aligned([2.0, 2.0], 10, 5) == ([1, 1], 6)
    assert evaluate.sample_aligned([2.0], 9, 4) == ([0], 4)
    assert evaluate.sample_aligned([1.0, 3.0], 10, 4) == ([0, 0], 6)   # 3 | 9: no drop
    assert evaluate.sample_aligned([2.0, 3.0], 10, 1) == ([1, 0], 6)   # both periods
    # A tracker's measured rate (29.99 Hz) counts as 30; 25 Hz at 60 Hz (2.4 frames)
    # cannot be aligned: every frame kept, the stride too.
    assert evaluate.sample_aligned([60.0 / 29.99], 10, 4) == ([1], 4)
    assert evaluate.sample_aligned([2.4], 10, 4) == ([0], 4)


def test_the_tracker_set_holds_kinect_recordings_and_the_degraded_split(tmp_path):
    from motionte_ros.data.dataset import build_dataset, DataConfig
    ds = build_dataset(DataConfig(data_root=str(FIXTURES), cache_dir=str(tmp_path),
                                  input_frames=10, output_frames=10, stride_frames=5,
                                  val_subjects=('35',), test_subjects=()))
    windows, names, left_out = evaluate.tracker_windows(
        ds, 'train', FIXTURES / 'kinect_v2' / 'laban', TrackerDegradation(), seed=0)
    assert left_out == 0
    # Windows with joints the tracker only inferred are left out below min_tracked: the
    # fixture's hands are inferred from its 9th frame on, so every Kinect window has some
    # (at 0.75, as the default, none has that many).
    strict, _, untracked = evaluate.tracker_windows(
        ds, 'train', FIXTURES / 'kinect_v2' / 'laban', TrackerDegradation(), seed=0,
        min_tracked=1.0)
    assert untracked == np.sum(windows.labels == 0) > 0 and set(strict.labels) == {1}
    np.testing.assert_array_equal(strict.gather([0])[0], windows.gather(
        [np.flatnonzero(windows.labels == 1)[0]])[0])
    assert names == ['kinect_v2', 'degraded train']
    counts = np.bincount(windows.labels, minlength=2)
    # The Kinect fixture: 61 frames at 30 Hz -> 121 at 60 Hz; 07_03: 60 -> 59 frames. Both
    # 30 Hz: the first frame is dropped so that windows end on a sample (frame 9 + 1 of
    # the recording: the 6th sample), the stride of 5 frames is rounded up to 6 (3 samples).
    assert counts[0] == len(range(0, 120 - 20 + 1, 6)) and counts[1] == len(
        range(0, 58 - 20 + 1, 6))
    assert set(windows.start_frame % 6) == {0}
    kinect = np.flatnonzero(windows.labels == 0)[0]
    x, y = windows.gather([kinect])
    np.testing.assert_array_equal(windows.frames[10:20], y[0])   # the tracker's own future
    degraded = np.flatnonzero(windows.labels == 1)[0]
    x, y = windows.gather([degraded])
    assert not np.allclose(x[0, -1], windows.target_frames[windows.recording_offsets[1] + 9])
    assert np.abs(x[0, -1] - windows.target_frames[windows.recording_offsets[1] + 9]).max() \
        < 0.3
    # Roots and mean poses: global_truth gives back the tracker's own positions (Kinect)
    # and the clean motion in the tilted frame (degraded), both inputs about their own pelvis.
    assert windows.has_roots
    from motionte_ros.data import preprocess
    from motionte_ros.data.readers import read_recording
    csv = sorted((FIXTURES / 'kinect_v2' / 'laban').glob('*.csv'))[0]
    recording = read_recording(csv)
    tracker = preprocess.resample(recording.positions_m, recording.fps, 60.0)
    assert tracker.shape[0] == 121
    train = [r for r in ds.recordings if r.split == 'train']
    observed, truth = degrade(train[0].absolute_positions_m(), 60.0, TrackerDegradation(), 0)
    for i, positions, seen in ((kinect, tracker, tracker), (degraded, truth, observed)):
        start = int(windows.start_frame[i]) + 1   # in the recording, before the drop
        assert (start + 9) % 2 == 0                # the last observed frame is a sample
        x, y = windows.gather([i])
        roots_in, roots_out = windows.gather_roots([i])
        truth_m, pelvis_m = evaluate.global_truth(y, windows, [i])
        np.testing.assert_allclose(truth_m[0], positions[start + 10:start + 20], atol=1e-5)
        np.testing.assert_allclose(pelvis_m[0], positions[start + 10:start + 20, 0],
                                   atol=1e-12)
        np.testing.assert_allclose(roots_in[0], seen[start:start + 10, 0], atol=1e-12)
        np.testing.assert_allclose(x[0] + windows.gather_mean_poses([i])[0]
                                   + roots_in[0][:, None], seen[start:start + 10], atol=1e-5)
    # The degraded input's pelvis is the tracker's (jittered), not the truth's.
    roots_in, _ = windows.gather_roots([degraded])
    assert 1e-4 < np.abs(roots_in[0] - truth[1:11, 0]).max() < 0.1
    with pytest.raises(FileNotFoundError, match='kinect_v2/laban'):
        evaluate.tracker_windows(ds, 'train', tmp_path, TrackerDegradation(), 0)


def test_evaluate_command_scores_the_tracker_set(tmp_path, capsys):
    from test_evaluate import train_tiny_velocity_model
    ckpt = train_tiny_velocity_model(tmp_path / 'm.pt')
    config = tmp_path / 'eval.yaml'
    config.write_text(
        f'data: {{data_root: "{FIXTURES}", cache_dir: "{tmp_path / "cache"}", '
        'input_frames: 10, output_frames: 10, stride_frames: 5, val_subjects: ["07"], '
        'test_subjects: ["35"]}\nhorizons_ms: [80, 160]\ntracker: {lost_fraction: 0.1}\n')
    out = tmp_path / 'e.json'
    assert evaluate.main(['--checkpoint', str(ckpt), '--config', str(config),
                          '--set', 'tracker', '--split', 'val', '--json', str(out)]) == 0
    table = capsys.readouterr().out
    assert 'tracker set of the val split, average over groups' in table
    results = json.loads(out.read_text())
    assert results['windows_per_action'] == {'kinect_v2': 17, 'degraded val': 7}  # stride 6
    assert results['config']['tracker'] == {'lost_fraction': 0.1}
    assert results['untracked_windows_left_out'] == 0
    assert set(results['models']) == {'zero_velocity', 'constant_velocity', 'm'}
    zero = results['models']['zero_velocity']['per_action']['kinect_v2']
    assert 0 < zero['80'] < zero['160']
    # Global rows as on the other sets: the baselines with their own pelvis and the
    # checkpoint (no trajectory model here) with the held and constant-velocity pelvis.
    assert 'global MPJPE (mm): positions in the fixed frame' in table
    rows = results['global']
    assert set(rows) == {'zero_velocity', 'constant_velocity', 'm (held pelvis)',
                         'm (constant_velocity pelvis)'}
    for entry in rows.values():
        assert set(entry['global_mm']['per_action']) == {'kinect_v2', 'degraded val'}
        assert 0 < entry['pelvis_mm']['average']['80'] <= entry['global_mm']['average']['160']
    held = rows['zero_velocity']['global_mm']['per_action']['kinect_v2']
    assert held['80'] >= zero['80'] and held['80'] < held['160']
