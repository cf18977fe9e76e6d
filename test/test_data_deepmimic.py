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

"""Tests of the DeepMimic clip reader on the real walk clip and written clips."""

import json
import os
from pathlib import Path

from motionte_ros.body import skeleton
from motionte_ros.data import deepmimic
from motionte_ros.data.recording import MotionFileError
import numpy as np
import pytest
import torch

torch.set_num_threads(1)
J = skeleton.JOINT_INDEX
FIXTURES = Path(__file__).parent / 'fixtures' / 'deepmimic'
WALK = FIXTURES / 'humanoid3d_walk.txt'


def shared_data():
    """Return the shared data folder, or skip the test when it is absent."""
    root = Path(os.environ.get('MOTIONTE_DATA',
                               Path(__file__).resolve().parents[1].parent / 'shared' / 'data'))
    if not (root / 'deepmimic').is_dir():
        pytest.skip(f'no shared data at {root}')
    return root


def identity_frame(duration_s, root=(0.0, 1.0, 0.0)):
    """Return a keyframe with every rotation the identity."""
    frame = [0.0] * 44
    frame[0] = duration_s
    frame[1:4] = root
    for start, size in deepmimic.FRAME_LAYOUT.values():
        if size == 4:
            frame[start] = 1.0
    return frame


def write_clip(path, frames, loop='none'):
    path.write_text(json.dumps({'Loop': loop, 'Frames': frames}))
    return path


def test_walk_parses_and_retargets_with_plausible_heights():
    rec = deepmimic.read_deepmimic(WALK)
    assert (rec.name, rec.action, rec.subject, rec.fps) == ('deepmimic/walk', 'walking',
                                                            'deepmimic', 60.0)
    # 39 keyframes, 38 x 0.033332 s = 1.2666 s -> frames at 0 .. 76/60 s.
    assert rec.num_frames == 76
    p = rec.positions_m
    np.testing.assert_allclose(skeleton.bone_lengths_of(p),
                               np.tile(skeleton.BONE_LENGTHS_M, (76, 1)), atol=1e-12)
    # The humanoid's root (its hip joints' height) is the standard hips' midpoint.
    hips = p[:, [J['left_hip'], J['right_hip']]].mean(axis=1)
    assert np.all((0.8 < hips[:, 2]) & (hips[:, 2] < 0.95))
    feet = p[:, [J['left_ankle'], J['right_ankle'], J['left_foot'], J['right_foot']], 2]
    assert np.all(feet < p[:, :1, 2] - 0.6)
    assert np.all(p[:, J['head'], 2] - p[:, 0, 2] > 0.45)
    assert np.all(p[:, J['left_hip'], 1] > p[:, J['right_hip'], 1])  # walks along +X
    assert p[-1, 0, 0] - p[0, 0, 0] > 0.5
    # Feet swap: each ankle is sometimes ahead of the other.
    ahead = p[:, J['left_ankle'], 0] - p[:, J['right_ankle'], 0]
    assert ahead.min() < -0.2 and ahead.max() > 0.2


def test_urdf_offsets_match_the_built_in_table():
    offsets = deepmimic.read_urdf_offsets(FIXTURES / 'humanoid.urdf')
    assert set(offsets) == set(deepmimic.URDF_OFFSETS)
    for name, xyz in deepmimic.URDF_OFFSETS.items():
        np.testing.assert_allclose(offsets[name], xyz)
    np.testing.assert_allclose(
        deepmimic.read_deepmimic(WALK, urdf_path=FIXTURES / 'humanoid.urdf').positions_m,
        deepmimic.read_deepmimic(WALK).positions_m)


def test_native_fk_of_a_bent_knee_matches_hand_computation(tmp_path):
    frame = identity_frame(0.5)
    frame[34] = -np.pi / 2  # left knee flexed 90 deg about z
    clip = write_clip(tmp_path / 'bend.txt', [frame, identity_frame(0.0)])
    positions = deepmimic.deepmimic_native_positions_m(clip)[0]
    index = deepmimic.DEEPMIMIC_JOINT_NAMES.index
    knee = np.array([0.0, 1.0, 0.0]) + 0.25 * np.array([0.0, -1.686184, -0.339548])
    np.testing.assert_allclose(positions[index('left_knee')], knee)
    # Rz(-90) (0, -1, 0) = (-1, 0, 0): the shin swings backwards.
    np.testing.assert_allclose(positions[index('left_ankle')],
                               knee + 0.25 * np.array([-1.639480, 0.0, 0.0]), atol=1e-12)
    rec = deepmimic.read_deepmimic(clip, fps=4.0)
    p = rec.positions_m[0]
    shin = p[J['left_ankle']] - p[J['left_knee']]
    np.testing.assert_allclose(shin, [-skeleton.BONE_LENGTHS_M[J['left_ankle']], 0.0, 0.0],
                               atol=1e-12)
    # y up -> Z up; the root is the standard hips' midpoint, the pelvis above it.
    hips = p[[J['left_hip'], J['right_hip']]].mean(axis=0)
    np.testing.assert_allclose(hips, [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(p[0] - hips, -skeleton.REST_OFFSETS_M[J['left_hip']] * [1, 0, 1],
                               atol=1e-12)
    assert p[J['left_hip'], 1] > 0 and p[J['left_shoulder'], 1] > 0


def test_root_yaw_turns_the_body_about_z(tmp_path):
    frame = identity_frame(0.25)
    frame[4:8] = [np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0]  # +90 deg about y
    rec = deepmimic.read_deepmimic(write_clip(tmp_path / 'turn.txt', [frame, frame]), fps=4.0)
    p = rec.positions_m[0]
    # Facing +X turns to facing +Y: the left hip's offset (x, y, z) becomes (-y, x, z).
    hip = p[J['left_hip']] - p[0]
    x, y, z = skeleton.REST_OFFSETS_M[J['left_hip']]
    np.testing.assert_allclose(hip, [-y, x, z], atol=1e-12)


def test_uneven_keyframes_are_resampled_uniformly(tmp_path):
    frames = [identity_frame(0.1, (0.0, 1.0, 0.0)), identity_frame(0.2, (1.0, 1.0, 0.0)),
              identity_frame(0.0, (2.0, 1.0, 0.0))]
    half = np.pi / 4
    frames[2][8:12] = [np.cos(half), 0.0, 0.0, np.sin(half)]  # chest +90 deg about z
    rec = deepmimic.read_deepmimic(write_clip(tmp_path / 'uneven.txt', frames), fps=10.0)
    assert rec.num_frames == 4  # t = 0, 0.1, 0.2, 0.3 s
    hips_x = rec.positions_m[:, [J['left_hip'], J['right_hip']], 0].mean(axis=1)
    np.testing.assert_allclose(hips_x, [0.0, 1.0, 1.5, 2.0], atol=1e-12)
    p = rec.positions_m[2]
    # Halfway between identity and 90 deg: Rz(45) (0, 1, 0) = (-0.707, 0.707, 0).
    spine3 = p[J['spine3']] - p[J['spine2']]
    np.testing.assert_allclose(spine3 / np.linalg.norm(spine3),
                               [-np.sqrt(0.5), 0.0, np.sqrt(0.5)], atol=1e-12)


@pytest.mark.parametrize('content,match', [
    ('{"Loop": "wrap", "Frames": [[0.1, 0.0', r'bad\.txt:1: expected JSON'),
    ('{"Loop": "wrap"}', 'a "Frames" list'),
    ('[1, 2, 3]', 'a "Frames" list'),
])
def test_bad_json_and_missing_keys(tmp_path, content, match):
    path = tmp_path / 'bad.txt'
    path.write_text(content)
    with pytest.raises(MotionFileError, match=match):
        deepmimic.read_deepmimic(path)


def test_bad_frames_name_the_frame(tmp_path):
    good = identity_frame(0.1)
    cases = [
        ([good, good[:43]], r'frame 1: expected a list of 44 numbers, got 43'),
        ([good, good[:20] + ['x'] + good[21:]], r'frame 1: expected numbers only'),
        ([identity_frame(0.0), good, good], r'frame 0: expected a positive keyframe duration'),
        ([good, [0.0] * 44], r'frame 1: expected a non-zero quaternion for root'),
        ([good], r'at least 2 keyframes'),
    ]
    for frames, match in cases:
        with pytest.raises(MotionFileError, match=match):
            deepmimic.read_deepmimic(write_clip(tmp_path / 'clip.txt', frames))


def test_bad_urdf(tmp_path):
    text = (FIXTURES / 'humanoid.urdf').read_bytes().replace(b'\r', b'').replace(b'\0', b'')
    broken = tmp_path / 'broken.urdf'
    broken.write_bytes(text[:-20])
    with pytest.raises(MotionFileError, match=r'broken\.urdf: expected a URDF XML file'):
        deepmimic.read_urdf_offsets(broken)
    missing = tmp_path / 'missing.urdf'
    missing.write_bytes(text.replace(b'name="left_elbow" type', b'name="elbow_l" type'))
    with pytest.raises(MotionFileError, match=r"expected joints \['left_elbow'\]"):
        deepmimic.read_deepmimic(WALK, urdf_path=missing)


def test_every_shared_clip_reads():
    root = shared_data() / 'deepmimic'
    clips = sorted(root.glob('humanoid3d_*.txt'))
    assert len(clips) == 15
    for clip in clips:
        rec = deepmimic.read_deepmimic(clip, urdf_path=root / 'humanoid.urdf')
        assert rec.num_frames > 40
        np.testing.assert_allclose(skeleton.bone_lengths_of(rec.positions_m),
                                   np.tile(skeleton.BONE_LENGTHS_M, (rec.num_frames, 1)),
                                   atol=1e-12)
