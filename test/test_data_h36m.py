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

"""Tests of the Human3.6M exp-map reader on files the tests write."""

from motionte_ros.body import skeleton
from motionte_ros.data import h36m
from motionte_ros.data import labels
from motionte_ros.data.recording import MotionFileError
import numpy as np
import pytest
import torch

torch.set_num_threads(1)
J = skeleton.JOINT_INDEX


def reference_fkl(angles, parent, offset):
    """Port of LTD's numpy `fkl` (row vectors, Rodrigues via the cross matrix)."""
    xyz, rot = [], []
    for i in range(len(parent)):
        r = angles[3 + 3 * i:6 + 3 * i]
        theta = np.linalg.norm(r)
        r0 = r / (theta + np.finfo(np.float32).eps)
        r0x = np.array([0, -r0[2], r0[1], 0, 0, -r0[0], 0, 0, 0]).reshape(3, 3)
        r0x = r0x - r0x.T
        rotation = np.eye(3) + np.sin(theta) * r0x + (1 - np.cos(theta)) * r0x @ r0x
        position = angles[0:3] if i == 0 else np.zeros(3)
        if parent[i] == -1:
            rot.append(rotation)
            xyz.append(offset[i] + position)
        else:
            xyz.append((offset[i] + position) @ rot[parent[i]] + xyz[parent[i]])
            rot.append(rotation @ rot[parent[i]])
    return np.array(xyz)


def random_frames(rng, num_frames, scale=0.6):
    frames = rng.normal(0.0, scale, (num_frames, h36m.H36M_VALUES_PER_FRAME))
    frames[:, 0:3] = rng.normal(0.0, 500.0, (num_frames, 3))
    return frames


def write_frames(path, frames):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('\n'.join(','.join(f'{v:.7f}' for v in row) for row in frames) + '\n')
    return path


def test_zero_angles_give_the_rest_pose_of_the_offsets():
    positions = h36m.h36m_native_positions_mm(np.zeros((1, 99)))[0]
    # Right knee: hip offset then thigh; head top: the spine chain straight up.
    np.testing.assert_allclose(positions[2], [-132.948591, -442.894612, 0.0])
    np.testing.assert_allclose(positions[15], [0.0, 0.1 + 233.383263 + 257.077681
                                               + 121.134938 + 115.002227, 0.0])
    np.testing.assert_allclose(positions[9], [132.948826, -442.894413 - 454.206590, 162.767426])


def test_quarter_turn_of_the_right_hip_swings_its_chain_as_computed_by_hand():
    frames = np.zeros((1, 99))
    frames[0, 6:9] = [0.0, 0.0, np.pi / 2]  # right hip (joint 1), +90 deg about z
    positions = h36m.h36m_native_positions_mm(frames)[0]
    # Row vectors: (0, -a, 0) @ Rz(90) = (-a, 0, 0); the toe offset is along z.
    knee = np.array([-132.948591 - 442.894612, 0.0, 0.0])
    ankle = knee + [-454.206447, 0.0, 0.0]
    np.testing.assert_allclose(positions[2], knee, atol=1e-9)
    np.testing.assert_allclose(positions[3], ankle, atol=1e-9)
    np.testing.assert_allclose(positions[4], ankle + [0.0, 0.0, 162.767078], atol=1e-9)
    np.testing.assert_allclose(positions[7], [132.948826, -442.894413, 0.0], atol=1e-9)


def test_native_fk_matches_the_published_reference_on_random_angles():
    rng = np.random.default_rng(0)
    frames = random_frames(rng, 4)
    ours = h36m.h36m_native_positions_mm(frames)
    for f in range(4):
        expected = reference_fkl(frames[f], h36m.H36M_PARENTS, h36m.H36M_OFFSETS_MM)
        # The reference divides by theta + float32 eps: sub-micrometre differences.
        np.testing.assert_allclose(ours[f], expected, atol=1e-3)


def test_only_the_root_gets_a_position_term():
    rng = np.random.default_rng(1)
    frames = random_frames(rng, 3)
    positions = h36m.h36m_native_positions_mm(frames)
    parents = np.array([max(p, 0) for p in h36m.H36M_PARENTS])
    lengths = np.linalg.norm(positions - positions[:, parents], axis=-1)
    np.testing.assert_allclose(lengths, np.tile(np.linalg.norm(h36m.H36M_OFFSETS_MM, axis=1),
                                                (3, 1)), atol=1e-9)
    moved = frames.copy()
    moved[:, 0:3] += [10.0, -20.0, 30.0]
    np.testing.assert_allclose(h36m.h36m_native_positions_mm(moved),
                               positions + [10.0, -20.0, 30.0], atol=1e-9)


def test_benchmark_keeps_every_second_frame_and_ignores_the_root():
    rng = np.random.default_rng(2)
    frames = random_frames(rng, 5)
    bench = h36m.h36m_benchmark_positions_mm(frames)
    assert bench.shape == (3, 32, 3)
    assert h36m.H36M_BENCHMARK_FPS == 25.0
    zeroed = frames[::2].copy()
    zeroed[:, 0:6] = 0.0
    np.testing.assert_allclose(bench, h36m.h36m_native_positions_mm(zeroed))
    np.testing.assert_allclose(bench[:, 0], 0.0)


def test_read_retargets_the_rest_pose_upright_with_the_left_at_plus_y(tmp_path):
    frames = np.zeros((3, 99))
    frames[:, 1] = 1000.0  # root 1 m up (tree y)
    frames[1, 3 + 3 * 7:3 + 3 * 8] = [0.5, 0.2, -0.1]  # bend the left knee
    path = write_frames(tmp_path / 'S7' / 'walkingdog_2.txt', frames)
    rec = h36m.read_h36m_expmap(path)
    assert (rec.name, rec.subject, rec.action, rec.fps) == ('h36m/S7/walkingdog_2', 'S7',
                                                            'walking', 50.0)
    p = rec.positions_m
    assert p.shape == (3, 24, 3)
    np.testing.assert_allclose(skeleton.bone_lengths_of(p), np.tile(skeleton.BONE_LENGTHS_M,
                                                                    (3, 1)), atol=1e-12)
    np.testing.assert_allclose(p[0, 0], [0.0, 0.0, 1.0])
    names = ('spine1', 'spine2', 'spine3', 'neck', 'head')
    spine = sum(skeleton.BONE_LENGTHS_M[J[n]] for n in names)
    np.testing.assert_allclose(p[0, J['head']] - p[0, 0], [0.0, 0.0, spine], atol=1e-12)
    assert 0.45 < spine < 0.6
    assert p[0, J['left_hip'], 1] > 0.1 and p[0, J['right_hip'], 1] < -0.1
    assert p[0, J['left_ankle'], 2] < p[0, J['left_knee'], 2] < p[0, 0, 2]
    assert p[0, J['left_foot'], 0] > p[0, J['left_ankle'], 0]  # toes forward (+X)


def test_retargeted_segments_follow_the_tree_bones(tmp_path):
    rng = np.random.default_rng(3)
    frames = random_frames(rng, 4)
    path = write_frames(tmp_path / 'S1' / 'eating_1.txt', frames)
    rec = h36m.read_h36m_expmap(path, subject='S1')
    assert rec.action == labels.OTHER
    frames = h36m.read_h36m_expmap_frames(path)  # as written, 7 decimals
    native = h36m.h36m_native_positions_mm(frames)
    q = h36m.Q_H36M_TO_STANDARD
    for std_parent, std_child, tree_parent, tree_child in (
            ('left_knee', 'left_ankle', 7, 8), ('right_elbow', 'right_wrist', 26, 27),
            ('neck', 'head', 14, 15), ('left_shoulder', 'left_elbow', 17, 18)):
        ours = rec.positions_m[:, J[std_child]] - rec.positions_m[:, J[std_parent]]
        theirs = (native[:, tree_child] - native[:, tree_parent]) @ q.T
        np.testing.assert_allclose(ours / np.linalg.norm(ours, axis=1, keepdims=True),
                                   theirs / np.linalg.norm(theirs, axis=1, keepdims=True),
                                   atol=1e-9)
    np.testing.assert_allclose(rec.positions_m[:, 0], frames[:, 0:3] @ q.T / 1000.0)


@pytest.mark.parametrize('name,action', [('walking_1', 'walking'),
                                         ('walkingtogether_2', 'walking'),
                                         ('sittingdown_1', labels.OTHER)])
def test_actions_from_file_names(name, action):
    assert h36m.action_from_h36m_file(f'S5/{name}.txt') == action


def test_wrong_value_count_names_the_line(tmp_path):
    path = tmp_path / 'bad.txt'
    path.write_text(','.join(['0'] * 99) + '\n' + ','.join(['0'] * 98) + '\n')
    with pytest.raises(MotionFileError, match=r'bad\.txt:2: expected 99 .* got 98'):
        h36m.read_h36m_expmap(path)


def test_truncated_last_line_is_an_error(tmp_path):
    path = tmp_path / 'cut.txt'
    line = ','.join(['0.1234567'] * 99)
    path.write_text(line + '\n' + line[:300])
    with pytest.raises(MotionFileError, match=r'cut\.txt:2: expected 99'):
        h36m.read_h36m_expmap(path)


def test_non_numeric_token_names_the_line_and_the_token(tmp_path):
    path = tmp_path / 'word.txt'
    values = ['0'] * 99
    values[40] = 'abc'
    path.write_text(','.join(values) + '\n')
    with pytest.raises(MotionFileError, match=r"word\.txt:1: expected numbers, got 'abc'"):
        h36m.read_h36m_expmap(path)


def test_nan_and_empty_files_are_errors(tmp_path):
    path = tmp_path / 'nan.txt'
    path.write_text(','.join(['nan'] + ['0'] * 98) + '\n')
    with pytest.raises(MotionFileError, match=r'nan\.txt:1: expected finite'):
        h36m.read_h36m_expmap(path)
    empty = tmp_path / 'empty.txt'
    empty.write_text('\n\n')
    with pytest.raises(MotionFileError, match='at least one frame'):
        h36m.read_h36m_expmap(empty)
    with pytest.raises(MotionFileError, match='cannot read'):
        h36m.read_h36m_expmap(tmp_path / 'missing.txt')


def test_one_trailing_comma_a_line_is_tolerated(tmp_path):
    path = tmp_path / 'S9' / 'posing_1.txt'
    path.parent.mkdir()
    path.write_text((','.join(['0'] * 99) + ',\n') * 2)
    rec = h36m.read_h36m_expmap(path)
    assert (rec.num_frames, rec.subject, rec.action) == (2, 'S9', labels.OTHER)
