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
Human3.6M exponential-map text files (S1/walking_1.txt, ...), and exp-map trees.

Format: one frame a line, 99 comma-separated numbers, 50 Hz.  Values 0:3 are
the root position (millimetres), then 32 triples of exponential maps (axis
times angle, radians), one per joint of the 32-joint tree; triple 0 (values
3:6) is the root rotation.

The tree (parents, offsets in millimetres, exp-map layout) is the one
published with the reference code, una-dinosauria/human-motion-prediction,
src/forward_kinematics.py `_some_variables` and `fkl`, copied unchanged as
used by LTD (wei-mao-2019/LearnTrajDep, utils/forward_kinematics.py).  The
reference FK works on row vectors: a joint sits at
`offset[j] @ R_parent + xyz_parent` and its global rotation is
`R_local @ R_parent`, with R_local Rodrigues' matrix of the exp map (equal
to scipy's `from_rotvec`).  In column vectors the local rotation is the
transpose, so kinematics.forward_kinematics with `expmap_to_matrix(r).T`
reproduces it exactly.  Only the root gets a position term (values 0:3): the
original `fkl` added `angles[rotInd[j]]` to every joint's offset, which LTD
removed; the 3D benchmark protocol (LTD `load_data_3d`) takes every 2nd
frame (50 -> 25 Hz), zeroes values 0:6 (root position and rotation) and
runs that FK (`fkl_torch`).  The una-dinosauria `fkl` finally swapped y and
z for plotting; the native positions here keep the tree's own frame.

Tree frame: y up, x the subject's left, z forward (the right leg's offsets
are -x, VideoPose3D's joints_right = 1-5 and 24-31; toes point +z).  With
every exp map zero the legs hang down and the spine, neck and both arms
point straight up: that is the tree's rest pose, and the rest directions of
the retargeting come from it.

This module also holds what the CMU exp-map benchmark reader shares with it:
the CSV parser, the exp-map tree FK and the retargeting of such a tree onto
the standard body.
"""

from pathlib import Path
from typing import Optional, Sequence, Tuple

from motionte_ros.body import kinematics
from motionte_ros.body import skeleton
from motionte_ros.data import labels
from motionte_ros.data.recording import MotionFileError, Recording
import numpy as np

H36M_FPS = 50.0
H36M_VALUES_PER_FRAME = 99
H36M_NUM_JOINTS = 32
# The benchmark protocol keeps every 2nd frame: 25 Hz.
H36M_BENCHMARK_STEP = 2
H36M_BENCHMARK_FPS = H36M_FPS / H36M_BENCHMARK_STEP
MM_TO_M = 1e-3

# Parents of the 32 joints (published 1-based list minus one).
H36M_PARENTS: Tuple[int, ...] = tuple(np.array([
    0, 1, 2, 3, 4, 5, 1, 7, 8, 9, 10, 1, 12, 13, 14, 15, 13,
    17, 18, 19, 20, 21, 20, 23, 13, 25, 26, 27, 28, 29, 28, 31]) - 1)

# Offsets of each joint from its parent, millimetres, tree frame (32, 3).
H36M_OFFSETS_MM = np.array([
    0.000000, 0.000000, 0.000000, -132.948591, 0.000000, 0.000000,
    0.000000, -442.894612, 0.000000, 0.000000, -454.206447, 0.000000,
    0.000000, 0.000000, 162.767078, 0.000000, 0.000000, 74.999437,
    132.948826, 0.000000, 0.000000, 0.000000, -442.894413, 0.000000,
    0.000000, -454.206590, 0.000000, 0.000000, 0.000000, 162.767426,
    0.000000, 0.000000, 74.999948, 0.000000, 0.100000, 0.000000,
    0.000000, 233.383263, 0.000000, 0.000000, 257.077681, 0.000000,
    0.000000, 121.134938, 0.000000, 0.000000, 115.002227, 0.000000,
    0.000000, 257.077681, 0.000000, 0.000000, 151.034226, 0.000000,
    0.000000, 278.882773, 0.000000, 0.000000, 251.733451, 0.000000,
    0.000000, 0.000000, 0.000000, 0.000000, 0.000000, 99.999627,
    0.000000, 100.000188, 0.000000, 0.000000, 0.000000, 0.000000,
    0.000000, 257.077681, 0.000000, 0.000000, 151.031437, 0.000000,
    0.000000, 278.892924, 0.000000, 0.000000, 251.728680, 0.000000,
    0.000000, 0.000000, 0.000000, 0.000000, 0.000000, 99.999888,
    0.000000, 137.499922, 0.000000, 0.000000, 0.000000, 0.000000,
]).reshape(H36M_NUM_JOINTS, 3)
H36M_OFFSETS_MM.setflags(write=False)

# Tree frame (x left, y up, z forward) -> standard (X forward, Y left, Z up).
Q_H36M_TO_STANDARD = np.array([[0.0, 0.0, 1.0],
                               [1.0, 0.0, 0.0],
                               [0.0, 1.0, 0.0]])
Q_H36M_TO_STANDARD.setflags(write=False)

# Standard joint -> (tree joint whose global rotation moves the segment, tree
# joint whose offset is the segment's rest direction).  The segment is the
# tree bone that ends at the second joint, so the first is its parent; the
# one bone hip->thorax (11->12) carries spine1 and spine2, the collar bone
# (16->17) collar and shoulder, and the wrist end (19->22) is the hand.
H36M_SEGMENTS: Tuple[Optional[Tuple[int, int]], ...] = (
    None,                  # pelvis <- 0 (root)
    (0, 6), (0, 1),        # left_hip, right_hip
    (11, 12),              # spine1: lower half of the hip->thorax bone
    (6, 7), (1, 2),        # left_knee, right_knee
    (11, 12),              # spine2: upper half of the hip->thorax bone
    (7, 8), (2, 3),        # left_ankle, right_ankle
    (12, 13),              # spine3: thorax -> neck base
    (8, 9), (3, 4),        # left_foot, right_foot (toe base)
    (13, 14),              # neck: neck base -> head
    (16, 17), (24, 25),    # left_collar, right_collar
    (14, 15),              # head: head -> head top
    (16, 17), (24, 25),    # left_shoulder, right_shoulder
    (17, 18), (25, 26),    # left_elbow, right_elbow
    (18, 19), (26, 27),    # left_wrist, right_wrist
    (19, 22), (27, 30),    # left_hand, right_hand (wrist end)
)


def read_expmap_csv(path, values_per_frame: int) -> np.ndarray:
    """
    Read a comma-separated exp-map file into (F, values_per_frame) floats.

    Blank lines and one trailing comma a line are tolerated; a line with
    another count of values, a token that is not a finite number, or a file
    without frames raises MotionFileError naming the file and the line.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise MotionFileError(path, None, f'cannot read exp-map file ({e})') from e
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line:
            continue
        tokens = line.removesuffix(',').split(',')  # tolerate one trailing comma
        if len(tokens) != values_per_frame:
            raise MotionFileError(path, number, f'expected {values_per_frame} comma-separated '
                                                f'values a frame, got {len(tokens)}')
        try:
            row = [float(t) for t in tokens]
        except ValueError:
            bad = next(t for t in tokens if not _is_float(t))
            raise MotionFileError(path, number, f'expected numbers, got {bad.strip()!r}') from None
        if not all(np.isfinite(row)):
            raise MotionFileError(path, number, 'expected finite numbers, got NaN or infinity')
        rows.append(row)
    if not rows:
        raise MotionFileError(path, None, f'expected at least one frame of '
                                          f'{values_per_frame} values, got none')
    return np.array(rows)


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def expmap_tree_fk(parents: Sequence[int], offsets: np.ndarray,
                   frames: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """
    Run the reference exp-map FK: positions (F, J, 3) and global rotations (F, J, 3, 3).

    `frames` (F, 3 + 3 J) holds the root position (units of `offsets`) and one
    exp map per joint; only the root gets a position term.  Rotations are
    column-vector matrices in the tree's frame.
    """
    frames = np.asarray(frames, dtype=np.float64)
    num_joints = len(parents)
    assert frames.ndim == 2 and frames.shape[1] == 3 + 3 * num_joints, \
        f'expected (F, {3 + 3 * num_joints}) frames, got {frames.shape}'
    rotvecs = frames[:, 3:].reshape(-1, num_joints, 3)  # (F, J, 3)
    # The reference multiplies row vectors by R; column vectors need R^T.
    local = np.swapaxes(kinematics.expmap_to_matrix(rotvecs), -1, -2)  # (F, J, 3, 3)
    return kinematics.forward_kinematics(parents, offsets, local, frames[:, :3])


def expmap_tree_to_standard(global_rotations: np.ndarray, root_positions_m: np.ndarray,
                            offsets: np.ndarray,
                            segments: Sequence[Optional[Tuple[int, int]]],
                            frame_change: np.ndarray) -> np.ndarray:
    """
    Retarget an exp-map tree's pose onto the standard body, (F, 24, 3) metres.

    `global_rotations` (F, J, 3, 3) and `root_positions_m` (F, 3) are in the
    tree's frame; `segments[j]` = (rotation joint, direction joint) gives
    standard joint j's segment (see H36M_SEGMENTS); `frame_change` (3, 3)
    maps the tree's frame to the standard one.
    """
    num_frames = global_rotations.shape[0]
    assert len(segments) == skeleton.NUM_JOINTS, \
        f'expected {skeleton.NUM_JOINTS} segments, got {len(segments)}'
    rotations = np.tile(np.eye(3), (num_frames, skeleton.NUM_JOINTS, 1, 1))  # (F, 24, 3, 3)
    directions = np.zeros((skeleton.NUM_JOINTS, 3))
    for j, segment in enumerate(segments[1:], start=1):
        rotation_joint, direction_joint = segment
        rotations[:, j] = kinematics.conjugate_rotations(frame_change,
                                                         global_rotations[:, rotation_joint])
        directions[j] = kinematics.change_frame(frame_change, offsets[direction_joint])
    root_std_m = kinematics.change_frame(frame_change, root_positions_m)
    return kinematics.retarget_to_standard(rotations, root_std_m, directions)


def h36m_native_positions_mm(expmap_frames: np.ndarray) -> np.ndarray:
    """Return the reference FK's 32 joint positions (F, 32, 3), mm, tree frame, of (F, 99)."""
    expmap_frames = np.asarray(expmap_frames, dtype=np.float64)
    assert expmap_frames.ndim == 2 and expmap_frames.shape[1] == H36M_VALUES_PER_FRAME, \
        f'expected (F, {H36M_VALUES_PER_FRAME}) exp-map frames, got {expmap_frames.shape}'
    positions, _ = expmap_tree_fk(H36M_PARENTS, H36M_OFFSETS_MM, expmap_frames)
    return positions


def h36m_benchmark_positions_mm(expmap_frames: np.ndarray) -> np.ndarray:
    """
    Return the 3D benchmark's poses (ceil(F / 2), 32, 3), mm, at 25 Hz.

    As LTD `load_data_3d`: every 2nd frame from the first, root position and
    rotation (values 0:6) zeroed, then the reference FK.
    """
    frames = np.array(expmap_frames, dtype=np.float64)[::H36M_BENCHMARK_STEP]
    frames[:, 0:6] = 0.0
    return h36m_native_positions_mm(frames)


def read_h36m_expmap_frames(path) -> np.ndarray:
    """Read a Human3.6M exp-map file into (F, 99) values (mm and radians)."""
    return read_expmap_csv(path, H36M_VALUES_PER_FRAME)


def action_from_h36m_file(path) -> str:
    """Map a Human3.6M file name ('walkingdog_1.txt') to a class name or labels.OTHER."""
    stem = Path(path).stem
    name = stem.rsplit('_', 1)[0] if '_' in stem else stem
    return labels.action_from_h36m_action(name)


def read_h36m_expmap(path, subject: Optional[str] = None, action: Optional[str] = None,
                     fps: float = H36M_FPS) -> Recording:
    """
    Read a Human3.6M exp-map file and retarget it onto the standard body.

    `subject` defaults to the folder name (S1, ...); `action`, a class name,
    defaults to the one of the file's action (walking* -> 'walking', others
    labels.OTHER).  Root translation and rotation are kept.
    """
    path = Path(path)
    frames = read_h36m_expmap_frames(path)
    _, global_rotations = expmap_tree_fk(H36M_PARENTS, H36M_OFFSETS_MM, frames)
    positions_m = expmap_tree_to_standard(global_rotations, frames[:, :3] * MM_TO_M,
                                          H36M_OFFSETS_MM, H36M_SEGMENTS, Q_H36M_TO_STANDARD)
    subject = subject if subject is not None else path.parent.name
    return Recording(
        name=f'h36m/{subject}/{path.stem}',
        positions_m=positions_m,
        fps=float(fps),
        subject=subject,
        action=action if action is not None else action_from_h36m_file(path),
        source=str(path),
        description=f'Human3.6M {path.stem}',
    )


def check_segments(parents: Sequence[int], offsets: np.ndarray,
                   segments: Sequence[Optional[Tuple[int, int]]], source: str) -> None:
    """Assert that each standard segment is one tree bone with a non-zero rest direction."""
    for j, segment in enumerate(segments[1:], start=1):
        rotation_joint, direction_joint = segment
        assert np.linalg.norm(offsets[direction_joint]) > 0, \
            f'{source}: the segment of {skeleton.JOINT_NAMES[j]} has a zero rest direction'
        assert rotation_joint in (direction_joint, parents[direction_joint]), \
            f'{source}: the segment of {skeleton.JOINT_NAMES[j]} is not one tree bone'


check_segments(H36M_PARENTS, H36M_OFFSETS_MM, H36M_SEGMENTS, 'H3.6M')
