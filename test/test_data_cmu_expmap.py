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

"""Tests of the CMU exp-map benchmark reader on a trimmed real file and written ones."""

import os
from pathlib import Path

from motionte_ros.body import kinematics
from motionte_ros.body import skeleton
from motionte_ros.data import cmu_expmap
from motionte_ros.data.recording import MotionFileError
import numpy as np
import pytest
import torch

torch.set_num_threads(1)
J = skeleton.JOINT_INDEX
# Frames 0-60 of test/walking/walking_1.txt (frame 0 is the converter's T-pose).
FIXTURE = Path(__file__).parent / 'fixtures' / 'expmap' / 'test' / 'walking' / 'walking_1.txt'


def shared_data():
    """Return the shared data folder, or skip the test when it is absent."""
    root = Path(os.environ.get('MOTIONTE_DATA',
                               Path(__file__).resolve().parents[1].parent / 'shared' / 'data'))
    if not (root / 'cmu' / 'expmap_convseq2seq').is_dir():
        pytest.skip(f'no shared data at {root}')
    return root


def reference_fkl_torch(angles, parent, offset):
    """Port of LTD's `fkl_torch` (its `parent[i] > 0` test skips the root's rotation)."""
    n, j_n = angles.shape[0], offset.shape[0]
    p3d = np.tile(offset, (n, 1, 1))
    r = angles[:, 3:].reshape(-1, 3)
    theta = np.linalg.norm(r, axis=1)
    r0 = r / (theta[:, None] + 1e-7)
    r1 = np.zeros((len(r), 3, 3))
    r1[:, 0, 1], r1[:, 0, 2], r1[:, 1, 2] = -r0[:, 2], r0[:, 1], -r0[:, 0]
    r1 = r1 - np.swapaxes(r1, 1, 2)
    rot = (np.eye(3) + np.sin(theta)[:, None, None] * r1
           + (1 - np.cos(theta))[:, None, None] * r1 @ r1).reshape(n, j_n, 3, 3)
    for i in range(1, j_n):
        if parent[i] > 0:
            rot[:, i] = rot[:, i] @ rot[:, parent[i]]
            p3d[:, i] = np.einsum('k,nkl->nl', p3d[0, i], rot[:, parent[i]]) + p3d[:, parent[i]]
    return p3d


def write_frames(path, frames):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('\n'.join(','.join(f'{v:.9g}' for v in row) for row in frames) + '\n')
    return path


def test_zero_angles_give_the_rest_pose_of_the_offsets():
    positions = cmu_expmap.cmu_expmap_native_positions_mm(np.zeros((1, 117)))[0]
    knee = 70 * (np.array([1.65674, -1.80282, 0.62477]) + [2.59720, -7.13576, 0])
    np.testing.assert_allclose(positions[3], knee)
    elbow = 70 * np.array([3.54205 + 4.86513, 0.90436, -0.17364])
    np.testing.assert_allclose(positions[22], elbow + positions[15])
    thorax = 70 * np.array([0.01961 + 0.01021, 2.05450 + 2.06436, -0.14112 - 0.05921])
    np.testing.assert_allclose(positions[15], thorax)


def test_quarter_turn_of_the_left_hip_swings_the_thigh_forward():
    frames = np.zeros((1, 117))
    frames[0, 9:12] = [np.pi / 2, 0.0, 0.0]  # joint 2 (left hip), +90 deg about x
    positions = cmu_expmap.cmu_expmap_native_positions_mm(frames)[0]
    hip = 70 * np.array([1.65674, -1.80282, 0.62477])
    # Row vectors: (a, -b, 0) @ Rx(90) = (a, 0, b): the knee goes forward (+z).
    np.testing.assert_allclose(positions[2], hip)
    np.testing.assert_allclose(positions[3], hip + 70 * np.array([2.59720, 0.0, 7.13576]),
                               atol=1e-9)


def test_benchmark_frames_match_the_reference_fk_at_every_second_frame():
    frames = cmu_expmap.read_cmu_expmap_frames(FIXTURE)
    assert frames.shape == (61, 117)
    bench = cmu_expmap.cmu_expmap_benchmark_positions_mm(frames)
    assert bench.shape == (31, 38, 3)
    expected = reference_fkl_torch(frames, cmu_expmap.CMU_EXPMAP_PARENTS,
                                   cmu_expmap.CMU_EXPMAP_OFFSETS_MM)[::2]
    np.testing.assert_allclose(bench, expected, atol=1e-3)
    assert cmu_expmap.BENCHMARK_NOMINAL_FPS == 25.0
    assert cmu_expmap.BENCHMARK_TRUE_FPS == 60.0


def test_native_fk_adds_only_the_root_position():
    frames = cmu_expmap.read_cmu_expmap_frames(FIXTURE)[:5]
    positions = cmu_expmap.cmu_expmap_native_positions_mm(frames)
    np.testing.assert_allclose(positions[:, 0], 70 * frames[:, 0:3])
    parents = np.array([max(p, 0) for p in cmu_expmap.CMU_EXPMAP_PARENTS])
    lengths = np.linalg.norm(positions - positions[:, parents], axis=-1)
    np.testing.assert_allclose(lengths, np.tile(np.linalg.norm(cmu_expmap.CMU_EXPMAP_OFFSETS_MM,
                                                               axis=1), (5, 1)), atol=1e-9)


def test_real_file_retargets_upright_walking_forward_at_120_hz():
    rec = cmu_expmap.read_cmu_expmap(FIXTURE)
    assert (rec.name, rec.action, rec.subject, rec.fps) == (
        'cmu_expmap/test/walking_1', 'walking', 'cmu_expmap_test', 120.0)
    p = rec.positions_m
    assert p.shape == (60, 24, 3)  # the T-pose frame is dropped
    np.testing.assert_allclose(skeleton.bone_lengths_of(p),
                               np.tile(skeleton.BONE_LENGTHS_M, (60, 1)), atol=1e-12)
    assert np.all(p[:, J['head'], 2] - p[:, 0, 2] > 0.45)
    assert np.all(p[:, J['left_ankle'], 2] < p[:, 0, 2] - 0.6)
    assert 0.85 < np.mean(p[:, 0, 2]) < 1.1
    # Walks along +X: the left side is +Y, and at 120 Hz the pace is a walk's.
    assert np.all(p[:, J['left_hip'], 1] > p[:, J['right_hip'], 1])
    speed_m_s = np.linalg.norm(p[-1, 0, :2] - p[0, 0, :2]) / ((rec.num_frames - 1) / rec.fps)
    assert p[-1, 0, 0] > p[0, 0, 0]
    assert 0.9 < speed_m_s < 1.8


def test_retargeted_segments_follow_the_tree_bones():
    rec = cmu_expmap.read_cmu_expmap(FIXTURE)
    native = cmu_expmap.cmu_expmap_native_positions_mm(cmu_expmap.read_cmu_expmap_frames(
        FIXTURE)[1:])
    q = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    for std_parent, std_child, tree_parent, tree_child in (
            ('left_hip', 'left_knee', 2, 3), ('right_elbow', 'right_wrist', 31, 32),
            ('neck', 'head', 17, 18), ('left_collar', 'left_shoulder', 20, 21)):
        ours = rec.positions_m[:, J[std_child]] - rec.positions_m[:, J[std_parent]]
        theirs = (native[:, tree_child] - native[:, tree_parent]) @ q.T
        np.testing.assert_allclose(ours / np.linalg.norm(ours, axis=1, keepdims=True),
                                   theirs / np.linalg.norm(theirs, axis=1, keepdims=True),
                                   atol=1e-9)


def test_explicit_action_and_folder_checks(tmp_path):
    frames = cmu_expmap.read_cmu_expmap_frames(FIXTURE)[:4]
    odd = write_frames(tmp_path / 'train' / 'mystery' / 'mystery_1.txt', frames)
    with pytest.raises(MotionFileError, match='action folder'):
        cmu_expmap.read_cmu_expmap(odd)
    rec = cmu_expmap.read_cmu_expmap(odd, action='soccer', fps=60.0)
    assert (rec.action, rec.fps, rec.num_frames, rec.subject) == ('soccer', 60.0, 3,
                                                                  'cmu_expmap_train')


def test_wrong_value_count_and_bad_tokens_name_the_line(tmp_path):
    frames = cmu_expmap.read_cmu_expmap_frames(FIXTURE)[:3]
    path = write_frames(tmp_path / 'test' / 'walking' / 'walking_9.txt', frames)
    lines = path.read_text().splitlines()
    path.write_text('\n'.join(lines[:2] + [lines[2].rsplit(',', 3)[0]]))
    with pytest.raises(MotionFileError, match=r'walking_9\.txt:3: expected 117 .* got 114'):
        cmu_expmap.read_cmu_expmap(path)
    path.write_text('\n'.join([lines[0], lines[1].replace(',', ',x', 1)]))
    with pytest.raises(MotionFileError, match=r"walking_9\.txt:2: expected numbers, got 'x"):
        cmu_expmap.read_cmu_expmap(path)
    path.write_text(','.join(['0'] * 99) + '\n')  # a Human3.6M line
    with pytest.raises(MotionFileError, match=r':1: expected 117'):
        cmu_expmap.read_cmu_expmap(path)


def test_shared_file_is_the_120_hz_bvh_trial_frame_for_frame():
    root = shared_data() / 'cmu'
    bvh = root / 'bvh' / '35' / '35_01.bvh'
    if not bvh.is_file():
        pytest.skip(f'no {bvh}')
    lines = bvh.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith('Frame Time')) + 1
    motion = np.array([[float(v) for v in line.split()] for line in lines[start:]
                       if line.strip()])  # (F, 96): root position, then ZYX degrees
    frames = cmu_expmap.read_cmu_expmap_frames(
        root / 'expmap_convseq2seq' / 'test' / 'walking' / 'walking_1.txt')
    assert frames.shape[0] == motion.shape[0] == 359
    np.testing.assert_allclose(frames[:, :3], motion[:, :3])
    leaves = set(range(38)) - set(cmu_expmap.CMU_EXPMAP_PARENTS)
    with_channels = [j for j in range(38) if j not in leaves]
    assert len(with_channels) == 31
    euler = motion[:, 3:].reshape(-1, 31, 3)
    bvh_rotations = kinematics.euler_to_matrix(euler, 'ZYX')
    rotvecs = frames[:, 3:].reshape(-1, 38, 3)
    ours = np.swapaxes(kinematics.expmap_to_matrix(rotvecs[:, with_channels]), -1, -2)
    np.testing.assert_allclose(ours[:, 1:], bvh_rotations[:, 1:], atol=1e-6)
    # The root's rotation differs by under half a degree (the converter's rounding?).
    np.testing.assert_allclose(ours[:, 0], bvh_rotations[:, 0], atol=1e-2)
    np.testing.assert_allclose(rotvecs[:, sorted(leaves)], 0.0)


def test_every_shared_file_reads():
    root = shared_data() / 'cmu' / 'expmap_convseq2seq'
    files = sorted(root.glob('*/*/*.txt'))
    assert len(files) >= 30
    for path in files:
        rec = cmu_expmap.read_cmu_expmap(path)
        assert rec.fps == 120.0 and rec.num_frames > 100
        assert 0.4 < np.median(rec.positions_m[:, J['head'], 2] - rec.positions_m[:, 0, 2])
