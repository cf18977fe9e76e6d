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

"""Kinect v2 tracker recordings: the Laban CSV and NTU RGB+D .skeleton readers."""

from pathlib import Path

from motionte_ros import paths
from motionte_ros.body import skeleton
from motionte_ros.data import kinect_v2
from motionte_ros.data.readers import detect_format, read_recording
from motionte_ros.data.recording import MotionFileError
from motionte_ros.tools.replay import source_from_recording
import numpy as np
import pytest

FIXTURE = Path(__file__).resolve().parent / 'fixtures' / 'kinect_v2' / 'laban' / \
    'Ges06_chickenwing_lines11-70.csv'
SHARED = paths.data_root() / 'kinect_v2'
J = skeleton.JOINT_INDEX
K = {name: i for i, name in enumerate(kinect_v2.KINECT_JOINT_NAMES)}


def _raw_csv():
    rows = [line.rstrip(',').split(',') for line in FIXTURE.read_text().splitlines()]
    data = np.array(rows, dtype=np.float64)
    return data[:, 0], data[:, 1:].reshape(-1, 25, 4)


def test_the_csv_fixture_reads_at_its_own_rate_with_gaps_and_inferred_joints():
    ticks, joints = _raw_csv()
    recording = read_recording(FIXTURE)
    assert detect_format(FIXTURE) == 'kinect_csv'
    assert recording.fps == pytest.approx(30.0, abs=0.05)
    assert 'RelativeTime' in recording.fps_source
    # 60 lines; one 66 ms step between lines 31 and 32 leaves one gap frame.
    assert recording.num_frames == 61
    conf = recording.confidence
    gaps = np.flatnonzero((conf == 0).all(axis=1))
    assert gaps.tolist() == [31]
    np.testing.assert_allclose(recording.positions_m[31], (recording.positions_m[30]
                                                           + recording.positions_m[32]) / 2)
    # Frame 0 is line 1: the pelvis is SpineBase through the camera-to-Z-up transform.
    spine_base = joints[0, K['SpineBase'], :3]
    np.testing.assert_allclose(recording.positions_m[0, 0],
                               [spine_base[2], spine_base[0], spine_base[1]])
    # Inferred (state 1) joints get the lower confidence; so does a joint averaged from one.
    states = np.concatenate([joints[:31, :, 3], joints[31:, :, 3]])
    line, kinect_joint = map(int, np.argwhere(joints[:, :, 3] == 1)[0])
    frame = line if line < 31 else line + 1
    assert states.min() >= 1 and (conf[frame] == kinect_v2.INFERRED_CONFIDENCE).any()
    assert set(np.unique(conf[conf > 0])) <= {kinect_v2.INFERRED_CONFIDENCE, 1.0}
    assert np.isfinite(recording.positions_m).all()


def test_the_camera_frame_reaches_z_up_facing_the_sensor():
    recording = read_recording(FIXTURE)
    p = recording.positions_m[0]
    assert p[J['head'], 2] - p[J['pelvis'], 2] > 0.5       # y up became Z up
    left = p[J['left_shoulder']] - p[J['right_shoulder']]
    forward = np.cross(left, [0.0, 0.0, 1.0])
    forward /= np.linalg.norm(forward)
    assert forward[0] < -0.9        # a person facing the sensor faces -X (toward it)
    assert p[J['pelvis'], 0] > 2.0  # about 2.7 m in front of the sensor


@pytest.mark.skipif(not (SHARED / 'laban').is_dir(), reason='needs ../shared/data/kinect_v2')
def test_every_shared_kinect_csv_reads():
    files = sorted((SHARED / 'laban').glob('*.csv'))
    assert len(files) == 7
    for path in files:
        recording = read_recording(path)
        assert recording.fps == pytest.approx(30.0, abs=0.05)
        assert recording.num_frames >= 150 and recording.confidence is not None


def _ntu_body_lines(body_id, positions, states):
    lines = [f'{body_id} 0 1 2 1 2 0 0.01 -0.02 2', '25']
    for (x, y, z), state in zip(positions, states):
        lines.append(f'{x:.6f} {y:.6f} {z:.6f} 250.1 210.2 960.3 540.4 0.9 0.1 0.2 0.3 '
                     f'{int(state)}')
    return lines


def _camera_pose(shift_x=0.0):
    """Return a standing Kinect body in the camera frame, 2.5 m in front of the sensor."""
    rest = skeleton.rest_pose_m()   # standard frame, facing +X
    kinect = np.zeros((25, 3))
    for name, joint in (('SpineBase', 'pelvis'), ('SpineMid', 'spine2'), ('Neck', 'neck'),
                        ('Head', 'head'), ('SpineShoulder', 'neck')):
        kinect[K[name]] = rest[J[joint]]
    for side, kside in (('left', 'Left'), ('right', 'Right')):
        for joint, kname in (('shoulder', 'Shoulder'), ('elbow', 'Elbow'), ('wrist', 'Wrist'),
                             ('hand', 'Hand'), ('hip', 'Hip'), ('knee', 'Knee'),
                             ('ankle', 'Ankle'), ('foot', 'Foot')):
            kinect[K[kname + kside]] = rest[J[f'{side}_{joint}']]
        for kname in ('HandTip', 'Thumb'):
            kinect[K[kname + kside]] = rest[J[f'{side}_hand']]
    # standard (X, Y, Z) -> camera (x, y, z) = (Y, Z, X), then 2.5 m away.
    return kinect[:, [1, 2, 0]] + [shift_x, 0.0, 2.5]


def write_ntu(path, frames):
    """Write a .skeleton file; `frames` is a list of [(body_id, positions, states), ...]."""
    lines = [str(len(frames))]
    for bodies in frames:
        lines.append(str(len(bodies)))
        for body in bodies:
            lines += _ntu_body_lines(*body)
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_ntu_skeleton_tracks_bodies_by_id_with_gaps_and_tracking_states(tmp_path):
    tracked = np.full(25, 2)
    inferred = tracked.copy()
    inferred[K['ElbowLeft']] = 1
    lost = tracked.copy()
    lost[K['WristRight']] = 0
    a, b = '72057594037931101', '72057594037931102'
    frames = []
    for k in range(12):
        bodies = [] if k in (4, 5) else [(a, _camera_pose(0.01 * k),
                                          inferred if k == 2 else lost if k == 3 else tracked)]
        if k < 3:
            bodies.insert(0, (b, _camera_pose(1.0), tracked))   # a second person, listed first
        frames.append(bodies)
    path = write_ntu(tmp_path / 'S001C001P003R001A023.skeleton', frames)
    assert detect_format(path) == 'ntu_skeleton'
    recording = read_recording(path)
    assert recording.fps == 30.0 and recording.subject == '003'
    assert recording.name == 'ntu/S001C001P003R001A023/' + a
    assert recording.num_frames == 12 and f'other bodies [{b!r}]' in recording.description
    conf = recording.confidence
    assert (conf[[4, 5]] == 0).all() and (conf[[0, 1, 6, 11]] == 1).all()
    assert conf[2, J['left_elbow']] == kinect_v2.INFERRED_CONFIDENCE
    assert conf[3, J['right_wrist']] == 0 and conf[3, J['right_hand']] == 1
    # Body a moves 10 mm a frame along camera x (standard Y); the gaps are interpolated.
    np.testing.assert_allclose(np.diff(recording.positions_m[:, 0, 1]), 0.01, atol=1e-6)
    pelvis = recording.positions_m[0, 0]
    np.testing.assert_allclose(pelvis, [2.5, 0.0, 0.0], atol=1e-6)
    other = kinect_v2.read_ntu_skeleton(path, body_id=b)
    assert other.num_frames == 3 and other.positions_m[0, 0, 1] == pytest.approx(1.0)
    # The replay publishes the confidences and skips the frames without the body.
    source = source_from_recording(recording, '0', 'camera')
    assert len(source.times_ns) == 10
    assert np.diff(source.times_ns).max() == pytest.approx(3e9 / 30, abs=1)
    assert source.confidence[2, J['left_elbow']] == kinect_v2.INFERRED_CONFIDENCE


@pytest.mark.parametrize('edit, message', [
    (lambda lines: lines[:-3], 'file ends early'),
    (lambda lines: lines[:3] + ['24'] + lines[4:], ':4: the joint count 24'),
    (lambda lines: lines[:4] + ['1 2 3'] + lines[5:], ':5: 3 values; expected 12'),
    (lambda lines: lines[:4] + [lines[4].rsplit(' ', 1)[0] + ' 7'] + lines[5:],
     'tracking state must be 0, 1 or 2'),
    (lambda lines: lines + ['1'], 'lines after the 2 frames'),
    (lambda lines: ['2', '0', '0'], 'no body in any of the 2 frames'),
])
def test_bad_ntu_files_get_a_one_line_error_naming_the_line(tmp_path, edit, message):
    frames = [[('7', _camera_pose(), np.full(25, 2))], [('7', _camera_pose(), np.full(25, 2))]]
    path = write_ntu(tmp_path / 'bad.skeleton', frames)
    path.write_text('\n'.join(edit(path.read_text().splitlines())) + '\n')
    with pytest.raises(MotionFileError, match=message) as e:
        read_recording(path)
    assert '\n' not in str(e.value) and 'bad.skeleton' in str(e.value)


def test_bad_kinect_csv_lines_are_named(tmp_path):
    lines = FIXTURE.read_text().splitlines()
    bad = tmp_path / 'bad.csv'
    bad.write_text('\n'.join(lines[:3] + [lines[3].replace(',2,', ',5,', 1)] + lines[4:]))
    with pytest.raises(MotionFileError, match=r'bad.csv:4: expected finite values and states'):
        read_recording(bad)
    bad.write_text('\n'.join(lines[:2] + [lines[0]] + lines[3:]))
    with pytest.raises(MotionFileError, match=r'bad.csv:3: RelativeTime does not increase'):
        read_recording(bad)
