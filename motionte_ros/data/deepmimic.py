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
DeepMimic humanoid clips (humanoid3d_walk.txt, ...) as shipped in pybullet_data.

A clip is JSON `{"Loop": "wrap" | "none", "Frames": [[44 numbers], ...]}`;
per keyframe: [0] duration to the next keyframe (s, 0 on the last); [1:4]
root position (m); [4:8] root quaternion (w, x, y, z); then chest [8:12],
neck [12:16], right hip [16:20], right knee [20] (one angle, rad), right
ankle [21:25], right shoulder [25:29], right elbow [29], left hip [30:34],
left knee [34], left ankle [35:39], left shoulder [39:43], left elbow [43].
Quaternions are each joint's rotation relative to its parent link; knees
and elbows turn about the URDF joint axis (z).

Frame: x forward, y up, z the character's right (knee flexion is a negative
angle about z and swings the shin to -x).  Body: humanoid.urdf, whose joint
origins are the offsets.  pybullet loads it with globalScaling 0.25 and puts
the root at the clip's root position unscaled, so URDF lengths times 0.25
are metres and root positions are metres already (the walk's pelvis is at
0.85 m, its hip to ankle 0.83 m).  The offsets below are those of the
pybullet 3.2.7 humanoid.urdf; pass `urdf_path` to read another.

Mapping onto the standard body: the root link (between the hip joints)
carries the pelvis and hips with the standard body's shape, placed so the
standard hips' midpoint is on the root; the root ->
chest bone carries spine1 and spine2, chest -> neck joint is spine3 (the
shoulders sit at the neck joint's height), the neck link (the head sphere,
straight up) carries neck and head, collar and shoulder both follow the
chest from the neck joint to the shoulder joint, and the hand, which the
humanoid lacks, continues the forearm.  The foot is the ankle link's box:
the standard foot joint lies towards the middle of the box's front bottom
edge.

Keyframe durations vary, so the clip is resampled to a uniform `fps`
(default 60 Hz, the package's rate): joint rotations by spherical linear
interpolation (scipy Slerp), root positions and hinge angles linearly, then
forward kinematics, so every output frame has exact bone lengths (linear
parts via preprocess.interpolate_at, which cannot interpolate rotations).  One pass
of the clip is returned, from the first keyframe to the last.
"""

import json
from pathlib import Path
from typing import Dict, Optional, Tuple
import xml.etree.ElementTree as ElementTree

from motionte_ros.body import kinematics
from motionte_ros.body import skeleton
from motionte_ros.data import cmu_index
from motionte_ros.data import labels
from motionte_ros.data import preprocess
from motionte_ros.data.recording import MotionFileError, Recording
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

DEEPMIMIC_DEFAULT_FPS = 60.0
DEEPMIMIC_VALUES_PER_FRAME = 44
URDF_SCALE_TO_M = 0.25  # pybullet's globalScaling for the DeepMimic humanoid

# Joints of the humanoid, parents first: (name, parent index).  The wrists are
# fixed joints.
DEEPMIMIC_JOINTS: Tuple[Tuple[str, int], ...] = (
    ('root', -1), ('chest', 0), ('neck', 1),
    ('right_hip', 0), ('right_knee', 3), ('right_ankle', 4),
    ('right_shoulder', 1), ('right_elbow', 6), ('right_wrist', 7),
    ('left_hip', 0), ('left_knee', 9), ('left_ankle', 10),
    ('left_shoulder', 1), ('left_elbow', 12), ('left_wrist', 13),
)
DEEPMIMIC_JOINT_NAMES: Tuple[str, ...] = tuple(name for name, _ in DEEPMIMIC_JOINTS)
DEEPMIMIC_PARENTS: Tuple[int, ...] = tuple(parent for _, parent in DEEPMIMIC_JOINTS)
_INDEX = {name: i for i, name in enumerate(DEEPMIMIC_JOINT_NAMES)}

# Where each joint's local rotation is in a frame: (first value, 4 for a
# quaternion w, x, y, z or 1 for an angle about the hinge axis).
FRAME_LAYOUT: Dict[str, Tuple[int, int]] = {
    'root': (4, 4), 'chest': (8, 4), 'neck': (12, 4),
    'right_hip': (16, 4), 'right_knee': (20, 1), 'right_ankle': (21, 4),
    'right_shoulder': (25, 4), 'right_elbow': (29, 1),
    'left_hip': (30, 4), 'left_knee': (34, 1), 'left_ankle': (35, 4),
    'left_shoulder': (39, 4), 'left_elbow': (43, 1),
}
HINGE_AXIS = np.array([0.0, 0.0, 1.0])  # URDF <axis> of knees and elbows

# Joint origins of pybullet_data humanoid.urdf, URDF units (x 0.25 = metres).
URDF_OFFSETS: Dict[str, Tuple[float, float, float]] = {
    'root': (0.0, 0.0, 0.0),
    'chest': (0.0, 0.944604, 0.0),
    'neck': (0.0, 0.895576, 0.0),
    'right_hip': (0.0, 0.0, 0.339548),
    'right_knee': (0.0, -1.686184, 0.0),
    'right_ankle': (0.0, -1.639480, 0.0),
    'right_shoulder': (-0.0962, 0.974, 0.73244),
    'right_elbow': (0.0, -1.099152, 0.0),
    'right_wrist': (0.0, -1.035788, 0.0),
    'left_hip': (0.0, 0.0, -0.339548),
    'left_knee': (0.0, -1.686184, 0.0),
    'left_ankle': (0.0, -1.639480, 0.0),
    'left_shoulder': (-0.0962, 0.974, -0.73244),
    'left_elbow': (0.0, -1.099152, 0.0),
    'left_wrist': (0.0, -1.035788, 0.0),
}
# The ankle link's box (centre (0.18, -0.09, 0), size 0.708 x 0.22 x 0.36):
# the middle of its front bottom edge, from the ankle joint.
FOOT_TIP = (0.18 + 0.708 / 2, -0.09 - 0.22 / 2, 0.0)
HEAD_UP = (0.0, 1.0, 0.0)  # the neck link (head sphere) points up

# DeepMimic frame (x forward, y up, z right) -> standard (X forward, Y left, Z up).
Q_DEEPMIMIC_TO_STANDARD = np.array([[1.0, 0.0, 0.0],
                                    [0.0, 0.0, -1.0],
                                    [0.0, 1.0, 0.0]])
Q_DEEPMIMIC_TO_STANDARD.setflags(write=False)


def _segments(offsets: Dict[str, np.ndarray]) -> Tuple[Optional[Tuple[str, np.ndarray]], ...]:
    """Map each standard joint to (humanoid joint whose rotation moves it, rest direction)."""
    def side(s):
        shoulder_from_neck = offsets[f'{s}_shoulder'] - offsets['neck']
        return {
            f'{s}_hip': ('root', offsets[f'{s}_hip']),
            f'{s}_knee': (f'{s}_hip', offsets[f'{s}_knee']),
            f'{s}_ankle': (f'{s}_knee', offsets[f'{s}_ankle']),
            f'{s}_foot': (f'{s}_ankle', np.array(FOOT_TIP)),
            f'{s}_collar': ('chest', shoulder_from_neck),
            f'{s}_shoulder': ('chest', shoulder_from_neck),
            f'{s}_elbow': (f'{s}_shoulder', offsets[f'{s}_elbow']),
            f'{s}_wrist': (f'{s}_elbow', offsets[f'{s}_wrist']),
            f'{s}_hand': (f'{s}_elbow', offsets[f'{s}_wrist']),
        }
    table = {
        'spine1': ('root', offsets['chest']), 'spine2': ('root', offsets['chest']),
        'spine3': ('chest', offsets['neck']),
        'neck': ('neck', np.array(HEAD_UP)), 'head': ('neck', np.array(HEAD_UP)),
        **side('left'), **side('right'),
    }
    return (None,) + tuple(table[name] for name in skeleton.JOINT_NAMES[1:])


def read_urdf_offsets(urdf_path) -> Dict[str, np.ndarray]:
    """Read the humanoid's joint origins (URDF units) from a humanoid.urdf."""
    urdf_path = Path(urdf_path)
    try:
        # pybullet's file has CRLF line endings and a trailing NUL byte.
        text = urdf_path.read_bytes().replace(b'\r', b'').replace(b'\0', b'').decode()
        root = ElementTree.fromstring(text)
    except (OSError, UnicodeDecodeError, ElementTree.ParseError) as e:
        raise MotionFileError(urdf_path, None, f'expected a URDF XML file ({e})') from e
    found = {}
    for joint in root.iter('joint'):
        origin = joint.find('origin')
        name = joint.get('name')
        if name in URDF_OFFSETS and origin is not None:
            try:
                found[name] = np.array([float(v) for v in origin.get('xyz', '').split()])
            except ValueError:
                raise MotionFileError(urdf_path, None, f'joint {name}: expected numbers in '
                                                       f'origin xyz') from None
            if found[name].shape != (3,):
                raise MotionFileError(urdf_path, None, f'joint {name}: expected 3 numbers '
                                                       f'in origin xyz')
    missing = [name for name in URDF_OFFSETS if name not in found]
    if missing:
        raise MotionFileError(urdf_path, None, f'expected joints {missing} with an origin')
    return found


def load_deepmimic_keyframes(path) -> Tuple[np.ndarray, str]:
    """Read a clip's keyframes (K, 44) and its Loop mode; MotionFileError on bad input."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except OSError as e:
        raise MotionFileError(path, None, f'cannot read DeepMimic clip ({e})') from e
    except json.JSONDecodeError as e:
        raise MotionFileError(path, e.lineno, f'expected JSON ({e.msg})') from None
    if not isinstance(data, dict) or not isinstance(data.get('Frames'), list):
        raise MotionFileError(path, None, 'expected a JSON object with a "Frames" list')
    frames = data['Frames']
    if len(frames) < 2:
        raise MotionFileError(path, None, f'expected at least 2 keyframes, got {len(frames)}')
    for k, frame in enumerate(frames):
        if not isinstance(frame, list) or len(frame) != DEEPMIMIC_VALUES_PER_FRAME:
            got = len(frame) if isinstance(frame, list) else type(frame).__name__
            raise MotionFileError(path, f'frame {k}', f'expected a list of '
                                                      f'{DEEPMIMIC_VALUES_PER_FRAME} numbers, '
                                                      f'got {got}')
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in frame):
            raise MotionFileError(path, f'frame {k}', 'expected numbers only')
    keyframes = np.array(frames, dtype=np.float64)  # (K, 44)
    bad = np.flatnonzero(~np.all(np.isfinite(keyframes), axis=1))
    if bad.size:
        raise MotionFileError(path, f'frame {bad[0]}', 'expected finite numbers')
    bad = np.flatnonzero(keyframes[:-1, 0] <= 0)
    if bad.size:
        raise MotionFileError(path, f'frame {bad[0]}', f'expected a positive keyframe '
                                                       f'duration, got {keyframes[bad[0], 0]}')
    for name, (start, size) in FRAME_LAYOUT.items():
        if size == 4:
            norms = np.linalg.norm(keyframes[:, start:start + 4], axis=1)
            bad = np.flatnonzero(norms < 1e-6)
            if bad.size:
                raise MotionFileError(path, f'frame {bad[0]}', f'expected a non-zero '
                                                               f'quaternion for {name}')
    return keyframes, str(data.get('Loop', 'none'))


def _local_rotations(keyframes: np.ndarray, times_s: np.ndarray,
                     sample_times_s: np.ndarray) -> np.ndarray:
    """Interpolate the joints' local rotations to `sample_times_s`, (T, 15, 3, 3)."""
    local = np.tile(np.eye(3), (len(sample_times_s), len(DEEPMIMIC_JOINTS), 1, 1))
    for name, (start, size) in FRAME_LAYOUT.items():
        j = _INDEX[name]
        if size == 4:
            quat_wxyz = keyframes[:, start:start + 4]
            rotations = Rotation.from_quat(quat_wxyz[:, [1, 2, 3, 0]])  # normalises
            local[:, j] = Slerp(times_s, rotations)(sample_times_s).as_matrix()
        else:
            angle = preprocess.interpolate_at(times_s, keyframes[:, start], sample_times_s)
            local[:, j] = kinematics.expmap_to_matrix(angle[:, None] * HINGE_AXIS)
    return local


def read_deepmimic(path, urdf_path=None, fps: Optional[float] = None) -> Recording:
    """
    Read a DeepMimic clip, resample it to `fps` and retarget it onto the standard body.

    `fps` defaults to DEEPMIMIC_DEFAULT_FPS (60); `urdf_path` to the
    offsets of pybullet's humanoid.urdf.
    """
    path = Path(path)
    fps = DEEPMIMIC_DEFAULT_FPS if fps is None else float(fps)
    if not fps > 0:
        raise ValueError(f'{path}: frame rate must be positive, got {fps}')
    offsets = URDF_OFFSETS if urdf_path is None else read_urdf_offsets(urdf_path)
    offsets = {name: np.asarray(v, dtype=np.float64) for name, v in offsets.items()}
    keyframes, loop = load_deepmimic_keyframes(path)
    times_s = np.concatenate([[0.0], np.cumsum(keyframes[:-1, 0])])  # (K,)
    count = int(np.floor(times_s[-1] * fps + 1e-9)) + 1
    sample_times_s = np.minimum(np.arange(count) / fps, times_s[-1])  # (T,)
    root_positions_m = preprocess.interpolate_at(times_s, keyframes[:, 1:4],
                                                 sample_times_s)  # (T, 3)
    local = _local_rotations(keyframes, times_s, sample_times_s)
    global_rotations = kinematics.local_to_global(DEEPMIMIC_PARENTS, local)  # (T, 15, 3, 3)
    segments = np.tile(np.eye(3), (len(sample_times_s), skeleton.NUM_JOINTS, 1, 1))
    directions = np.zeros((skeleton.NUM_JOINTS, 3))
    for j, (joint, direction) in enumerate(_segments(offsets)[1:], start=1):
        segments[:, j] = kinematics.conjugate_rotations(Q_DEEPMIMIC_TO_STANDARD,
                                                        global_rotations[:, _INDEX[joint]])
        directions[j] = kinematics.change_frame(Q_DEEPMIMIC_TO_STANDARD, direction)
    # The humanoid's root sits between its hip joints, the standard pelvis above and
    # behind its hips: the hips keep the standard body's shape, turned by the root,
    # and the pelvis goes where the standard hips' midpoint lands on the root.
    hips = [skeleton.JOINT_INDEX['left_hip'], skeleton.JOINT_INDEX['right_hip']]
    directions[hips] = skeleton.REST_OFFSETS_M[hips]
    pelvis_m = kinematics.change_frame(Q_DEEPMIMIC_TO_STANDARD, root_positions_m) \
        - segments[:, hips[0]] @ skeleton.REST_OFFSETS_M[hips].mean(axis=0)
    positions_m = kinematics.retarget_to_standard(segments, pelvis_m, directions)
    clip = path.stem.removeprefix('humanoid3d_')
    entry = cmu_index.lookup(path)
    if entry is not None and entry.subject:
        # A CMU trial retargeted onto the humanoid (cmu/deepmimic/SS/SS_TT.txt).
        return Recording(
            name=f'cmu/{entry.subject}_{entry.trial}', positions_m=positions_m, fps=fps,
            subject=entry.subject, action=labels.action_from_cmu_description(entry.description),
            source=str(path), description=entry.description,
            notes='DeepMimic humanoid retargeting' + (
                ' (cross-check copy of a trial in asfamc/ or bvh/)' if entry.cross_check
                else ''))
    return Recording(
        name=f'deepmimic/{clip}',
        positions_m=positions_m,
        fps=fps,
        subject='deepmimic',
        action=labels.action_from_deepmimic_clip(clip),
        source=str(path),
        description=f'DeepMimic {clip} (loop {loop}), resampled to {fps:g} Hz',
    )


def deepmimic_native_positions_m(path, urdf_path=None) -> np.ndarray:
    """Return the humanoid's joint positions at the keyframes, (K, 15, 3) metres, y up."""
    offsets = URDF_OFFSETS if urdf_path is None else read_urdf_offsets(urdf_path)
    offsets_m = np.array([offsets[name] for name in DEEPMIMIC_JOINT_NAMES]) * URDF_SCALE_TO_M
    keyframes, _ = load_deepmimic_keyframes(path)
    times_s = np.concatenate([[0.0], np.cumsum(keyframes[:-1, 0])])
    local = _local_rotations(keyframes, times_s, times_s)
    positions, _ = kinematics.forward_kinematics(DEEPMIMIC_PARENTS, offsets_m, local,
                                                 keyframes[:, 1:4])
    return positions
